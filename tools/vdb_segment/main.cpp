// vdb_segment: segments point-sampled surfaces with level sets on sparse
// OpenVDB grids. Each subcommand lives in its own Command*.cpp file; this file
// only dispatches and maps the outcome to an exit code.
#include "CliSupport.h"
#include "Commands.h"
#include "HeapSettings.h"

#include <vdbseg/Version.h>

#include <openvdb/openvdb.h>

#include <iostream>
#include <optional>
#include <string>

int main(int argc, char** argv)
{
    using namespace vdbseg::cli;
    // First, so that a stop during the option checks and OpenVDB's set-up is
    // heard too (the dynamic loader's time before main cannot be covered).
    installSignalHandlers();
    configureHeap();

    CLI::App tool{"vdb_segment: level-set segmentation of point-sampled surfaces on sparse "
                  "OpenVDB grids",
                  "vdb_segment"};
    tool.set_version_flag("--version", std::string("vdb_segment ") + vdbseg::versionString());
    tool.require_subcommand(1);
    tool.failure_message(commandLineFailureMessage);

    const CommandList commands = {
        addGenerateCommand(tool),
        addInfoCommand(tool),
        addCurvatureCommand(tool),
        addSegmentCommand(tool),
        addEvalCommand(tool),
        addRenderCommand(tool),
        addDemoCommand(tool),
    };

    try {
        tool.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help and --version are "errors" with exit code 0 in CLI11.
        const int code = tool.exit(e);
        if (code != 0) return kExitUsage;
        if (const std::optional<std::string> failure = standardOutputFailure()) {
            std::cerr << "vdb_segment: " << *failure << '\n';
            return kExitFailure;
        }
        return kExitSuccess;
    }

    openvdb::initialize();
    for (const Command& command : commands) {
        if (command.parser->parsed()) {
            return runReportingErrors(command.parser->get_name(), command.run);
        }
    }
    std::cerr << "vdb_segment: no subcommand given (see --help)\n";
    return kExitUsage;
}
