/// @file TestSupport.h
/// @brief Helpers shared by the test programs: temporary folders, generated
///        shapes, the real scans in ../shared/data (tests skip when they are
///        absent) and running the vdb_segment CLI as a child process.
#pragma once

#include <vdbseg/PointCloud.h>

#include <csignal>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <sys/resource.h>

namespace vdbseg::test {

/// @brief A fresh folder under the system's temporary directory, removed
///        with everything in it when the object goes away.
class TempDir
{
public:
    TempDir();
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    const std::filesystem::path& path() const { return mPath; }
    /// @brief path() / @a name.
    std::filesystem::path file(const std::string& name) const { return mPath / name; }

private:
    std::filesystem::path mPath;
};

/// @brief generateShape(@a name) (Shapes.h) with @a points points, normal
///        noise @a noise (a fraction of the bounds' diagonal) and density
///        ratio @a densityRatio; every other option at its default.
PointCloud shape(const std::string& name, std::size_t points, double noise = 0.0,
                 double densityRatio = 1.0);

/// @brief shape(@a name, @a points) that also carries its exact normals as
///        PointCloud::normals, as a file with normals would.
PointCloud shapeWithNormals(const std::string& name, std::size_t points);

/// @brief The real scan @a name (e.g. "bun_zipper.ply") when present: looked
///        up in $VDBSEG_DATA_DIR, else in ../shared/data beside the checkout.
std::optional<std::filesystem::path> sharedDataFile(const std::string& name);

/// @brief What a child process did.
struct ProcessResult
{
    int exitCode = -1; ///< exit status, or 128 + signal number when killed
    std::string out;   ///< everything it wrote to stdout
    std::string err;   ///< everything it wrote to stderr
};

/// @brief The vdb_segment executable of this build running as a child
///        process, its stdout and stderr captured (e.g. to interrupt it once
///        it has reached a stage).
class CliProcess
{
public:
    /// @brief Starts vdb_segment with @a args.
    explicit CliProcess(const std::vector<std::string>& args);
    /// @brief Kills the child if it is still running.
    ~CliProcess();
    CliProcess(const CliProcess&) = delete;
    CliProcess& operator=(const CliProcess&) = delete;

    /// @brief What the child wrote to stderr so far.
    std::string errorOutputSoFar() const;
    /// @brief Sends @a signalNumber (e.g. SIGINT) to the child.
    void sendSignal(int signalNumber);
    /// @brief The child's process id (it names the tool's temporaries).
    int pid() const { return mPid; }
    /// @brief Waits for the child to end (at most @a timeoutSeconds, then
    ///        kills it: the exit code is then 128 + SIGKILL).
    ProcessResult wait(int timeoutSeconds = 600);

private:
    TempDir mCaptures;
    int mPid = -1;
    bool mEnded = false;
};

/// @brief Path of the vdb_segment executable of this build, for a test that
///        needs a shell around it (a redirection runCli() cannot express).
std::string cliPath();

/// @brief Runs the vdb_segment executable of this build with @a args and
///        waits for it (at most @a timeoutSeconds, then kills it).
ProcessResult runCli(const std::vector<std::string>& args, int timeoutSeconds = 600);

/// @brief Whole content of a file as bytes.
std::string readFileBytes(const std::filesystem::path& path);

/// @brief Writes @a bytes to @a path, replacing it.
void writeFileBytes(const std::filesystem::path& path, const std::string& bytes);

/// @brief While alive, files of this process may not grow past @a bytes and
///        SIGXFSZ is ignored, so a write past the limit fails with EFBIG (as
///        on a full disk) instead of killing the process.
class FileSizeLimit
{
public:
    explicit FileSizeLimit(rlim_t bytes)
    {
        getrlimit(RLIMIT_FSIZE, &mBefore);
        rlimit limited = mBefore;
        limited.rlim_cur = bytes;
        setrlimit(RLIMIT_FSIZE, &limited);
        mHandler = std::signal(SIGXFSZ, SIG_IGN);
    }
    ~FileSizeLimit()
    {
        setrlimit(RLIMIT_FSIZE, &mBefore);
        std::signal(SIGXFSZ, mHandler);
    }
    FileSizeLimit(const FileSizeLimit&) = delete;
    FileSizeLimit& operator=(const FileSizeLimit&) = delete;

private:
    rlimit mBefore{};
    void (*mHandler)(int) = nullptr;
};

} // namespace vdbseg::test

/// Skips the current test cleanly when the scan @a name is not present;
/// otherwise declares `const std::filesystem::path var` pointing at it.
#define VDBSEG_REQUIRE_SHARED_DATA(var, name)                                        \
    const auto var##Optional = ::vdbseg::test::sharedDataFile(name);                 \
    if (!var##Optional) GTEST_SKIP() << "shared scan " << (name) << " not present"; \
    const std::filesystem::path var = *var##Optional
