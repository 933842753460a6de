# Benchmark programs: they print figures (time, points/s, peak memory) and
# never assert them. See docs/benchmarks.md for the commands.

# bench_geometry: the differential-geometry stage (docs/geometry.md), and
# CGAL's and PCL's estimators on the same points when CMake finds them.
add_executable(bench_geometry bench_geometry.cpp)
target_include_directories(bench_geometry PRIVATE "${PROJECT_SOURCE_DIR}/tests/support")
target_link_libraries(bench_geometry PRIVATE vdbseg::vdbseg TBB::tbb)
target_compile_definitions(bench_geometry PRIVATE
  VDBSEG_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
vdbseg_set_warnings(bench_geometry)

option(VDBSEG_BENCH_PEERS
  "Compare with CGAL and PCL (bench_geometry, bench_pcl_region_growing) when they are installed" ON)
if(VDBSEG_BENCH_PEERS)
  find_package(CGAL QUIET)
  if(CGAL_FOUND)
    include(CGAL_Eigen3_support)
  endif()
  if(TARGET CGAL::Eigen3_support)
    message(STATUS "bench_geometry: comparing with CGAL ${CGAL_VERSION}")
    target_sources(bench_geometry PRIVATE GeometryPeerCgal.cpp)
    target_link_libraries(bench_geometry PRIVATE CGAL::CGAL CGAL::Eigen3_support)
    target_compile_definitions(bench_geometry PRIVATE VDBSEG_BENCH_WITH_CGAL)
  endif()
  # PCL's optional VTK dependency redefines TBB's imported targets (an
  # error); the features used here do not need VTK.
  set(CMAKE_DISABLE_FIND_PACKAGE_VTK TRUE)
  find_package(PCL 1.10 QUIET COMPONENTS common search kdtree features segmentation)
  if(PCL_FOUND)
    message(STATUS "bench_geometry: comparing with PCL ${PCL_VERSION}")
    target_sources(bench_geometry PRIVATE GeometryPeerPcl.cpp)
    target_include_directories(bench_geometry SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    target_compile_definitions(bench_geometry PRIVATE VDBSEG_BENCH_WITH_PCL ${PCL_DEFINITIONS})
    target_link_libraries(bench_geometry PRIVATE ${PCL_LIBRARIES})

    # bench_pcl_region_growing: PCL's region-growing segmentation on the
    # points of bench_quality and bench_segmentation (docs/benchmarks.md).
    add_executable(bench_pcl_region_growing bench_pcl_region_growing.cpp)
    target_include_directories(bench_pcl_region_growing SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    target_compile_definitions(bench_pcl_region_growing PRIVATE ${PCL_DEFINITIONS}
      VDBSEG_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
      VDBSEG_BENCH_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    target_link_libraries(bench_pcl_region_growing PRIVATE
      vdbseg::vdbseg CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb ${PCL_LIBRARIES})
    vdbseg_set_warnings(bench_pcl_region_growing)
  endif()
endif()

# bench_PointCloudIO: read and write speeds of every format on 1 M points
# (see docs/io.md for the figures). It uses the test helpers for its
# temporary files, so it needs the test suite.
if(TARGET vdbseg_test_support)
  add_executable(bench_PointCloudIO bench_PointCloudIO.cpp)
  target_link_libraries(bench_PointCloudIO PRIVATE vdbseg::vdbseg vdbseg_test_support benchmark::benchmark)
  vdbseg_set_warnings(bench_PointCloudIO)
endif()

# bench_BoundaryCut: the min-cut completion on big zones, and seed placement
# (see docs/boundary-cut.md and docs/seeds.md for the figures).
add_executable(bench_BoundaryCut bench_BoundaryCut.cpp)
target_include_directories(bench_BoundaryCut PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(bench_BoundaryCut PRIVATE vdbseg::vdbseg benchmark::benchmark TBB::tbb)
vdbseg_set_warnings(bench_BoundaryCut)

# bench_evaluation: segmentation metrics and rendering (docs/evaluation.md).
add_executable(bench_evaluation bench_evaluation.cpp)
target_include_directories(bench_evaluation PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(bench_evaluation PRIVATE vdbseg::vdbseg benchmark::benchmark TBB::tbb)
vdbseg_set_warnings(bench_evaluation)

# bench_segmentation: the whole segment pipeline stage by stage, and the
# level-set evolution against the fast-marching oracle (docs/benchmarks.md).
add_executable(bench_segmentation bench_segmentation.cpp)
target_link_libraries(bench_segmentation PRIVATE vdbseg::vdbseg CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb)
target_compile_definitions(bench_segmentation PRIVATE
  VDBSEG_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
  VDBSEG_BENCH_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
vdbseg_set_warnings(bench_segmentation)

# bench_quality: segmentation quality on the generated shapes against their
# ground truth, per speed measure and law (docs/segmentation.md).
add_executable(bench_quality bench_quality.cpp)
target_link_libraries(bench_quality PRIVATE vdbseg::vdbseg CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb)
vdbseg_set_warnings(bench_quality)

# bench_report: the suite's bookkeeping (`make bench`, docs/benchmarks.md):
# times a command, gathers every program's JSON lines into one results file
# and writes the Markdown tables of the docs from it.
add_executable(bench_report bench_report.cpp)
target_link_libraries(bench_report PRIVATE vdbseg::vdbseg nlohmann_json::nlohmann_json)
set(bench_pcl_version "")
if(TARGET bench_pcl_region_growing)
  set(bench_pcl_version "PCL ${PCL_VERSION}")
endif()
target_compile_definitions(bench_report PRIVATE
  VDBSEG_BENCH_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
  VDBSEG_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  VDBSEG_BENCH_PCL_VERSION="${bench_pcl_version}")
vdbseg_set_warnings(bench_report)

if(VDBSEG_BUILD_TESTS)
  add_test(NAME bench_report_tables
    COMMAND ${CMAKE_COMMAND} -DBENCH_REPORT=$<TARGET_FILE:bench_report>
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/bench_report_tables
      -P ${CMAKE_CURRENT_SOURCE_DIR}/CheckBenchReport.cmake)
endif()

# Everything `make bench` runs (bench_pcl_region_growing only when PCL was
# found).
add_custom_target(bench_suite_programs)
add_dependencies(bench_suite_programs vdb_segment bench_segmentation bench_quality bench_report)
if(TARGET bench_pcl_region_growing)
  add_dependencies(bench_suite_programs bench_pcl_region_growing)
endif()
