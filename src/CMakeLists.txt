# The vdbseg library. OpenVDB-heavy code is split over several translation
# units on purpose: one unit using many OpenVDB tools takes minutes and
# gigabytes to compile, several small ones build in parallel.
add_library(vdbseg
  AtomicFile.cpp
  CurvatureField.cpp
  EikonalOracle.cpp
  FrontPropagation.cpp
  FrontSurfaces.cpp
  levelset/BandDilation.cpp
  levelset/BandLeaves.cpp
  Curvature.cpp
  CurvatureSmoothing.cpp
  BinaryEnergy.cpp
  BoundaryCut.cpp
  FeatureNormals.cpp
  GraphSearch.cpp
  Interrupter.cpp
  NeighborIndex.cpp
  Neighborhoods.cpp
  Normals.cpp
  PointCloud.cpp
  Shell.cpp
  SpeedField.cpp
  VdbExport.cpp
  Shapes.cpp
  shapes/AccuracyShapes.cpp
  shapes/PartShapes.cpp
  shapes/Primitives.cpp
  SurfaceGeometry.cpp
  ReadPointCloud.cpp
  WritePointCloud.cpp
  io/Lzf.cpp
  io/ObjReader.cpp
  io/OffReader.cpp
  io/PcdReader.cpp
  io/PlyReader.cpp
  io/ReaderSupport.cpp
  io/XyzReader.cpp
  Seeds.cpp
  Segmentation.cpp
  Subsample.cpp
  Render.cpp
  RenderColors.cpp
  SegmentationMetrics.cpp
  WritePng.cpp
)
add_library(vdbseg::vdbseg ALIAS vdbseg)

configure_file("${PROJECT_SOURCE_DIR}/cmake/templates/Version.h.in"
               "${PROJECT_BINARY_DIR}/include/vdbseg/Version.h" @ONLY)

target_include_directories(vdbseg PUBLIC
  "$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>"
  "$<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>"
  "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
target_link_libraries(vdbseg
  PUBLIC Eigen3::Eigen OpenVDB::openvdb
  PRIVATE TBB::tbb nanoflann::nanoflann Boost::headers PNG::PNG)
set_target_properties(vdbseg PROPERTIES
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
vdbseg_set_warnings(vdbseg)
