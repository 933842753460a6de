#include "CliSupport.h"

#include <vdbseg/AtomicFile.h>
#include <vdbseg/Error.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <new>
#include <optional>
#include <sstream>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace vdbseg::cli {

namespace {
std::atomic<bool> gStopRequested{false};

extern "C" void onStopSignal(int) { gStopRequested.store(true); }
} // namespace

void addRunOptions(CLI::App& command, RunOptions& options)
{
    command.add_option("--threads", options.threads,
                       "Worker threads (0: all cores); results do not depend on it")
        ->check(CLI::Range(0, 1024));
    command.add_flag("--quiet,-q", options.quiet, "Print no progress on stderr");
}

void addReadOptions(CLI::App& command, ReadOptions& options)
{
    const CLI::Validator formatName(
        [](const std::string& name) {
            return pointCloudFormatFromName(name) ? std::string()
                                                  : "'" + name + "' is none of auto, ply, off, obj, xyz, pcd";
        },
        "");
    command
        .add_option_function<std::string>(
            "--format", [&options](const std::string& name) { options.format = *pointCloudFormatFromName(name); },
            "Input format: auto (from the extension, else from the content), ply, off, obj, xyz "
            "(text columns: .xyz .txt .pts .csv .asc) or pcd")
        ->check(formatName)
        ->type_name("FORMAT")
        ->default_str("auto");
    command.add_option("--columns", options.textColumns,
                       "Text files only: comma-separated names of the columns, e.g. "
                       "x,y,z,red,green,blue or x,y,z,_,label ('_' skips a column); default: the "
                       "file's header line, else by count (3: x y z, 4: + intensity, 6: + nx ny nz, "
                       "7: x y z intensity red green blue)")
        ->delimiter(',')
        ->type_name("NAMES");
    command.add_flag("--skip-non-finite", options.skipNonFinitePoints,
                     "Drop points with a NaN or infinite coordinate (e.g. the missing pixels of "
                     "an organized PCD scan) instead of failing");
}

namespace {

CLI::Validator numberCheck(bool allowZero)
{
    return CLI::Validator(
        [allowZero](const std::string& text) {
            double value = 0.0;
            const bool number = CLI::detail::lexical_cast(text, value) && std::isfinite(value);
            if (number && (value > 0.0 || (allowZero && value == 0.0))) return std::string();
            return std::string(allowZero ? "must be a number >= 0" : "must be a positive number") +
                   ", got '" + text + "'";
        },
        allowZero ? "NONNEGATIVE" : "POSITIVE");
}

} // namespace

CLI::Validator unsignedInteger()
{
    return CLI::Validator(
        [](const std::string& text) {
            const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
            errno = 0;
            if (digits && (std::strtoull(text.c_str(), nullptr, 10), errno == 0)) return std::string();
            return "must be a whole number from 0 to 18446744073709551615, got '" + text + "'";
        },
        "UINT");
}

CLI::Validator nonEmptyPath()
{
    return CLI::Validator(
        [](const std::string& text) { return text.empty() ? std::string("an empty file name") : std::string(); },
        "");
}

namespace {

/// @a path absolute, with its links followed (a dangling one too) and its
/// `.` and `..` resolved: what a write to it creates.
std::filesystem::path resolvedPath(const std::filesystem::path& path)
{
    std::error_code error;
    const std::filesystem::path resolved =
        std::filesystem::weakly_canonical(std::filesystem::absolute(linkTarget(path)), error);
    return error ? std::filesystem::absolute(path).lexically_normal() : resolved;
}

bool sameFile(const std::filesystem::path& a, const std::filesystem::path& b)
{
    // stat() rather than fs::equivalent, which libstdc++ refuses for two
    // devices or pipes (/dev/stdout twice).
    struct stat statusA {}, statusB {};
    if (::stat(a.c_str(), &statusA) == 0 && ::stat(b.c_str(), &statusB) == 0) {
        return statusA.st_dev == statusB.st_dev && statusA.st_ino == statusB.st_ino;
    }
    return resolvedPath(a) == resolvedPath(b);
}

} // namespace

void checkWritableFolder(const std::filesystem::path& folder, const std::filesystem::path& output)
{
    std::error_code error;
    if (!std::filesystem::is_directory(folder, error)) {
        throw Error(output.string() + ": " + folder.string() + " is not a folder");
    }
    if (::access(folder.c_str(), W_OK) != 0) {
        throw Error(output.string() + ": cannot write in " + folder.string() + " (" +
                    std::strerror(errno) + ")");
    }
}

void checkWritableOutput(const std::filesystem::path& path)
{
    std::error_code error;
    if (std::filesystem::is_directory(path, error)) throw Error(path.string() + ": is a folder");
    // A descriptor is written as it is open: whether the file it leads to
    // may be written says nothing (/dev/fd/0 open for reading).
    if (const std::optional<int> descriptor = namedDescriptor(path)) {
        const int flags = ::fcntl(*descriptor, F_GETFL);
        if (flags < 0) throw Error(path.string() + ": cannot write (" + std::strerror(errno) + ")");
        if ((flags & O_ACCMODE) == O_RDONLY) throw Error(path.string() + ": cannot write (open for reading only)");
        return;
    }
    // A device or a pipe is written by a copy into it (StagedFile), not in
    // its folder.
    if (isDeviceOrPipe(path)) {
        if (::access(path.c_str(), W_OK) != 0) {
            throw Error(path.string() + ": cannot write (" + std::strerror(errno) + ")");
        }
        return;
    }
    const std::filesystem::path target = linkTarget(path);
    const std::filesystem::path folder = target.parent_path().empty() ? "." : target.parent_path();
    if (!std::filesystem::exists(folder, error)) {
        // A loop of links above it, say, is not a missing folder.
        if (error && error != std::errc::no_such_file_or_directory) {
            throw Error(path.string() + ": cannot reach the folder " + folder.string() + " (" +
                        error.message() + ")");
        }
        throw Error(path.string() + ": the folder " + folder.string() + " does not exist");
    }
    checkWritableFolder(folder, path);
}

void checkDistinctPaths(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs)
{
    for (std::size_t i = 0; i < outputs.size(); ++i) {
        const NamedPath& output = outputs[i];
        for (const NamedPath& input : inputs) {
            if (sameFile(output.path, input.path)) {
                throw ParameterError(output.option + " " + output.path.string() + ": is the " +
                                     input.option + " file; write the output to another file");
            }
        }
        for (std::size_t j = 0; j < i; ++j) {
            if (sameFile(output.path, outputs[j].path)) {
                throw ParameterError(output.option + " " + output.path.string() +
                                     ": is also the " + outputs[j].option +
                                     " output; give each output its own file");
            }
        }
    }
}

CLI::Validator numberIn(double low, double high)
{
    return CLI::Validator(
        [low, high](const std::string& text) {
            double value = 0.0;
            if (CLI::detail::lexical_cast(text, value) && value >= low && value <= high) {
                return std::string();
            }
            std::ostringstream message;
            message << "must be a number from " << low << " to " << high << ", got '" << text << "'";
            return message.str();
        },
        "NUMBER");
}

void checkOutsideFolder(const std::vector<NamedPath>& paths, const NamedPath& folder,
                        const std::function<bool(const std::string& name)>& isFolderOutput)
{
    const std::filesystem::path resolvedFolder = resolvedPath(folder.path);
    for (const NamedPath& named : paths) {
        const std::filesystem::path resolved = resolvedPath(named.path);
        if (resolved.parent_path() == resolvedFolder && isFolderOutput(resolved.filename().string())) {
            throw ParameterError(named.option + " " + named.path.string() + ": is where " +
                                 folder.option + " writes " + resolved.filename().string() +
                                 "; choose another file or folder");
        }
    }
}

CLI::Validator positiveNumber() { return numberCheck(false); }

CLI::Validator nonNegativeNumber() { return numberCheck(true); }

std::string commandLineFailureMessage(const CLI::App* tool, const CLI::Error& error)
{
    std::string command = tool->get_name();
    for (const CLI::App* subcommand : tool->get_subcommands()) command += " " + subcommand->get_name();
    return printable(command + ": error: " + error.what() + " (see " + command + " --help)") + "\n";
}

std::shared_ptr<tbb::global_control> limitThreads(int threads)
{
    if (threads <= 0) return nullptr;
    return std::make_shared<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                 static_cast<std::size_t>(threads));
}

void installSignalHandlers()
{
    // A reader that leaves early (`| head`) then makes a write fail with
    // EPIPE, which is reported in one line, instead of killing the run by
    // signal; a run whose progress went into that pipe still writes its
    // outputs.
    std::signal(SIGPIPE, SIG_IGN);
    // SIGHUP: the terminal closed.
    for (const int signal : {SIGINT, SIGTERM, SIGHUP}) {
        struct sigaction action {};
        // A signal ignored from the start stays ignored: nohup, and the
        // shell's background jobs, which ignore SIGINT.
        if (sigaction(signal, nullptr, &action) == 0 && action.sa_handler == SIG_IGN) continue;
        action = {};
        action.sa_handler = onStopSignal;
        sigemptyset(&action.sa_mask);
        // No SA_RESTART: a call that blocks on a pipe or a FIFO (an output
        // no reader has opened yet) returns EINTR, so the stop is heard.
        action.sa_flags = 0;
        sigaction(signal, &action, nullptr);
    }
}

bool stopRequested() { return gStopRequested.load(); }

void ConsoleInterrupter::start(const char* name)
{
    mStages.push_back({name ? name : "", std::chrono::steady_clock::now()});
    mLastDecile = -1;
}

void ConsoleInterrupter::end()
{
    if (mStages.empty()) return;
    const Stage stage = mStages.back();
    mStages.pop_back();
    if (mQuiet || stage.name.empty()) return;
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - stage.begin).count();
    std::fprintf(stderr, "%*s%s: %.3f s\n", static_cast<int>(2 * mStages.size()), "",
                 stage.name.c_str(), seconds);
}

bool ConsoleInterrupter::wasInterrupted(int percent)
{
    // Worker threads call this too: the decile exchange lets exactly one of
    // them print each 10% step; the stage stack only changes on the caller's
    // thread between parallel sections. Short stages print only their time.
    if (!mQuiet && percent >= 0 && !mStages.empty() &&
        std::chrono::steady_clock::now() - mStages.back().begin > std::chrono::seconds(2)) {
        int last = mLastDecile.load();
        const int decile = percent / 10;
        if (decile > last && mLastDecile.compare_exchange_strong(last, decile)) {
            std::fprintf(stderr, "%*s%s: %d%%\n", static_cast<int>(2 * (mStages.size() - 1)),
                         "", mStages.back().name.c_str(), decile * 10);
        }
    }
    return stopRequested();
}

std::optional<std::string> standardOutputFailure()
{
    std::cout.flush();
    if (std::fflush(stdout) == 0 && !std::ferror(stdout) && std::cout) return std::nullopt;
    return std::string("cannot write to the standard output (") + std::strerror(errno) + ")";
}

std::string printable(std::string text)
{
    for (char& c : text) {
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
    }
    return text;
}

int runReportingErrors(const std::string& command, const std::function<void()>& body)
{
    const std::string prefix = "vdb_segment " + command + ": error: ";
    // Any message may quote a file or property name, which may hold escape
    // sequences; and a failure a stop caused (a write into a pipe that
    // returned EINTR) is an interruption.
    const auto report = [&](const std::string& message, int exitCode) -> int {
        if (stopRequested()) {
            std::cerr << "vdb_segment " << command << ": interrupted (" << printable(message) << ")\n";
            return kExitInterrupted;
        }
        std::cerr << prefix << printable(message) << '\n';
        return exitCode;
    };
    try {
        body();
        if (const std::optional<std::string> failure = standardOutputFailure()) {
            std::cerr << prefix << *failure << '\n';
            return kExitFailure;
        }
        if (stopRequested()) {
            // The stop came while the outputs were being written, which is
            // not interrupted (all or nothing): they are complete.
            std::cerr << "vdb_segment " << command
                      << ": interrupted after the run had finished; its outputs are complete\n";
            return kExitInterrupted;
        }
        return kExitSuccess;
    } catch (const InterruptedError&) {
        std::cerr << "vdb_segment " << command << ": interrupted, no output written\n";
        return kExitInterrupted;
    } catch (const ParameterError& e) {
        return report(e.what(), kExitUsage);
    } catch (const std::filesystem::filesystem_error& e) {
        // what() reads "filesystem error: cannot create directories: ... [path]".
        return report(e.path1().string() + ": " + e.code().message(), kExitFailure);
    } catch (const std::bad_alloc&) {
        return report("out of memory", kExitFailure);
    } catch (const std::exception& e) {
        return report(e.what(), kExitFailure);
    }
}

} // namespace vdbseg::cli
