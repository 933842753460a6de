/// @file CliSupport.h
/// @brief What every vdb_segment subcommand shares: exit codes, error
///        reporting, Ctrl-C handling, progress on stderr and thread limits.
#pragma once

#include <vdbseg/Interrupter.h>
#include <vdbseg/ReadPointCloud.h>

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vdbseg::cli {

/// @brief Exit codes of vdb_segment.
enum ExitCode : int {
    kExitSuccess = 0,
    kExitFailure = 1,     ///< bad input, I/O error, failed computation
    kExitUsage = 2,       ///< bad command line or parameter out of range
    kExitInterrupted = 130 ///< SIGINT, SIGTERM or SIGHUP
};

/// @brief A subcommand: its CLI11 parser and the body to run once it parsed.
struct Command
{
    CLI::App* parser = nullptr;
    std::function<void()> run;
};

/// @brief The subcommands of vdb_segment, in the order `--help` lists them.
using CommandList = std::vector<Command>;

/// @brief Options shared by the subcommands that compute something.
struct RunOptions
{
    int threads = 0;    ///< 0: all cores
    bool quiet = false; ///< no progress on stderr
};

/// @brief Adds `--threads N` and `--quiet` to @a command, bound to @a options.
void addRunOptions(CLI::App& command, RunOptions& options);

/// @brief Adds `--format`, `--columns` and `--skip-non-finite` (how an
///        input point cloud is read) to @a command, bound to @a options.
void addReadOptions(CLI::App& command, ReadOptions& options);

/// @brief CLI11 check for a positive, finite number whose message says so
///        (CLI::PositiveNumber prints a range up to DBL_MAX in full).
CLI::Validator positiveNumber();

/// @brief As positiveNumber(), for a number >= 0.
CLI::Validator nonNegativeNumber();

/// @brief CLI11 check for a finite number in [@a low, @a high]: unlike
///        CLI::Range, it refuses NaN (which compares false with both ends).
CLI::Validator numberIn(double low, double high);

/// @brief CLI11 check for a whole number from 0 to 2^64 - 1 written in
///        digits (CLI11 alone takes "-1" for 2^64 - 1).
CLI::Validator unsignedInteger();

/// @brief CLI11 check for a file or folder name that is not empty.
CLI::Validator nonEmptyPath();

/// @brief A file a command reads or writes, with the option that names it
///        ("-o", "--report", "input").
struct NamedPath
{
    std::string option;
    std::filesystem::path path;
};

/// @brief Fails unless @a folder is a folder the run may write in.
/// @param output  the output being checked, named in the message
/// @throw Error
void checkWritableFolder(const std::filesystem::path& folder, const std::filesystem::path& output);

/// @brief Fails before any work when the output file @a path could not be
///        written: a folder, a missing or unwritable folder (through links),
///        an unwritable device or pipe.
/// @throw Error naming @a path
void checkWritableOutput(const std::filesystem::path& path);

/// @brief Fails before any work when an output names the same file as an
///        input or as another output (through links, `..` or hard links
///        alike): the run would destroy its own input or one output would
///        replace another.
/// @throw ParameterError naming both options
void checkDistinctPaths(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs);

/// @brief Fails when one of @a paths lies directly in the output folder
///        @a folder under a name that @a isFolderOutput says the run writes
///        there (such as front_3.obj).
/// @throw ParameterError naming both options
void checkOutsideFolder(const std::vector<NamedPath>& paths, const NamedPath& folder,
                        const std::function<bool(const std::string& name)>& isFolderOutput);

/// @brief CLI11's message for a bad command line on ONE line, like every
///        other error: "vdb_segment segment: error: ... (see --help)".
std::string commandLineFailureMessage(const CLI::App* tool, const CLI::Error& error);

/// @brief Limits TBB to @a threads worker threads while the result lives
///        (0 keeps every core).
std::shared_ptr<tbb::global_control> limitThreads(int threads);

/// @brief Makes SIGINT, SIGTERM and SIGHUP request a clean stop: the running stage
///        sees it through ConsoleInterrupter::wasInterrupted(), and a call
///        blocked on a pipe or FIFO returns EINTR. One ignored when the
///        process started (nohup) stays ignored.
void installSignalHandlers();

/// @brief @a text with every control character (a NUL, the escape that
///        starts a terminal sequence) as '?', for a message on a terminal.
std::string printable(std::string text);

/// @brief Flushes the standard output and says why it failed, if it did:
///        what a command printed there (info's, eval's JSON, --help) must
///        have arrived, or a full device would pass unnoticed.
std::optional<std::string> standardOutputFailure();

/// @brief True once SIGINT, SIGTERM or SIGHUP arrived.
bool stopRequested();

/// @brief Interrupter of the CLI: prints each stage's name and its wall time
///        on stderr (unless quiet) and reports a pending Ctrl-C.
class ConsoleInterrupter : public Interrupter
{
public:
    explicit ConsoleInterrupter(bool quiet) : mQuiet(quiet) {}
    void start(const char* name = nullptr) override;
    void end() override;
    bool wasInterrupted(int percent = -1) override;

private:
    struct Stage
    {
        std::string name;
        std::chrono::steady_clock::time_point begin;
    };
    bool mQuiet;
    std::vector<Stage> mStages;
    std::atomic<int> mLastDecile{-1};
};

/// @brief Runs @a body, turning exceptions into a one-line message on stderr
///        ("vdb_segment <command>: error: ...", printable()) and an exit
///        code; a failure once a stop was requested is an interruption (130).
int runReportingErrors(const std::string& command, const std::function<void()>& body);

} // namespace vdbseg::cli
