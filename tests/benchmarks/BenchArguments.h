// Command lines of the benchmark programs, parsed by CLI11 like vdb_segment's.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>

namespace vdbseg::bench {

/// Parses @a argc / @a argv into @a app. Returns the exit code when the
/// program should stop here: 0 after --help, 2 (with CLI11's one-line
/// message on stderr) for a bad command line; nothing when it should run.
inline std::optional<int> parseArguments(CLI::App& app, int argc, char** argv)
{
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }
    return std::nullopt;
}

} // namespace vdbseg::bench
