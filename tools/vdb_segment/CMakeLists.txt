# The vdb_segment command-line tool: a thin layer over the library, one file
# per subcommand.
add_executable(vdb_segment
  main.cpp
  CliSupport.cpp
  CommandGenerate.cpp
  CommandCurvature.cpp
  CommandInfo.cpp
  CommandEval.cpp
  CommandRender.cpp
  CommandSegment.cpp
  CommandDemo.cpp
  GeometryArguments.cpp
  HeapSettings.cpp
  SegmentationArguments.cpp
  SegmentationReport.cpp
)
target_link_libraries(vdb_segment PRIVATE vdbseg::vdbseg CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb)
vdbseg_set_warnings(vdb_segment)
