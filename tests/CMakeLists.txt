include(GoogleTest)

# Helpers every test program shares (temporary folders, shared scans, CLI runs).
add_library(vdbseg_test_support STATIC support/TestSupport.cpp)
target_include_directories(vdbseg_test_support PUBLIC support)
target_link_libraries(vdbseg_test_support PUBLIC vdbseg::vdbseg GTest::gtest)
target_compile_definitions(vdbseg_test_support PRIVATE
  VDBSEG_CLI_PATH="$<TARGET_FILE:vdb_segment>"
  VDBSEG_DEFAULT_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
add_dependencies(vdbseg_test_support vdb_segment)
vdbseg_set_warnings(vdbseg_test_support)

# vdbseg_add_test(name source...): one GoogleTest program, each test of it
# registered with CTest on its own.
function(vdbseg_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE vdbseg_test_support GTest::gtest_main TBB::tbb)
  vdbseg_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

vdbseg_add_test(test_ReadPointCloud test_ReadPointCloud.cpp)
vdbseg_add_test(test_WritePointCloud test_WritePointCloud.cpp)
vdbseg_add_test(test_AtomicFile test_AtomicFile.cpp)
vdbseg_add_test(test_CommandInfo test_CommandInfo.cpp)
vdbseg_add_test(test_CommandOutputs test_CommandOutputs.cpp)
target_link_libraries(test_CommandInfo PRIVATE nlohmann_json::nlohmann_json)
vdbseg_add_test(test_BoundaryCut test_BoundaryCut.cpp)
vdbseg_add_test(test_Seeds test_Seeds.cpp)

# The installed package works for a consumer: install into a temporary
# prefix, then configure, build and run tests/install/consumer against it.
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install/CheckInstall.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 900)

vdbseg_add_test(test_FrontPropagation test_FrontPropagation.cpp)
vdbseg_add_test(test_Shapes test_Shapes.cpp)
target_link_libraries(test_Shapes PRIVATE Boost::headers) # chi-square quantiles
# The differential-geometry stage (docs/geometry.md).
vdbseg_add_test(test_Neighborhoods test_Neighborhoods.cpp)
vdbseg_add_test(test_Normals test_Normals.cpp)
vdbseg_add_test(test_Curvature test_Curvature.cpp)
vdbseg_add_test(test_CurvatureSmoothing test_CurvatureSmoothing.cpp)
vdbseg_add_test(test_SurfaceGeometry test_SurfaceGeometry.cpp)
vdbseg_add_test(test_CommandCurvature test_CommandCurvature.cpp)
vdbseg_add_test(test_SegmentationMetrics test_SegmentationMetrics.cpp)
target_link_libraries(test_SegmentationMetrics PRIVATE nlohmann_json::nlohmann_json)
vdbseg_add_test(test_Render test_Render.cpp)
target_link_libraries(test_Render PRIVATE PNG::PNG)
vdbseg_add_test(test_FrontSurfaces test_FrontSurfaces.cpp)
vdbseg_add_test(test_SpeedField test_SpeedField.cpp)
# The whole pipeline against the generated shapes' ground truth.
vdbseg_add_test(test_Segmentation test_Segmentation.cpp)
vdbseg_add_test(test_Subsample test_Subsample.cpp)
# The segment and demo commands end to end (outputs, seeds, errors, Ctrl-C).
vdbseg_add_test(test_CommandSegment test_CommandSegment.cpp)
target_link_libraries(test_CommandSegment PRIVATE nlohmann_json::nlohmann_json)
vdbseg_add_test(test_CommandDemo test_CommandDemo.cpp)
