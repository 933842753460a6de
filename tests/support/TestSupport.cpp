#include "TestSupport.h"

#include <vdbseg/Shapes.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <csignal>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

namespace vdbseg::test {

namespace fs = std::filesystem;

TempDir::TempDir()
{
    std::random_device device;
    for (int attempt = 0; attempt < 100; ++attempt) {
        const fs::path candidate =
            fs::temp_directory_path() / ("vdbseg-test-" + std::to_string(device()));
        if (fs::create_directory(candidate)) {
            mPath = candidate;
            return;
        }
    }
    throw std::runtime_error("cannot create a temporary directory");
}

TempDir::~TempDir()
{
    std::error_code ignored;
    fs::remove_all(mPath, ignored);
}

PointCloud shape(const std::string& name, std::size_t points, double noise, double densityRatio)
{
    ShapeOptions options;
    options.pointCount = points;
    options.noise = noise;
    options.densityRatio = densityRatio;
    return generateShape(name, options);
}

PointCloud shapeWithNormals(const std::string& name, std::size_t points)
{
    ShapeOptions options;
    options.pointCount = points;
    options.withNormals = true;
    return generateShape(name, options);
}

std::optional<fs::path> sharedDataFile(const std::string& name)
{
    std::vector<fs::path> folders;
    if (const char* dir = std::getenv("VDBSEG_DATA_DIR")) folders.emplace_back(dir);
    folders.emplace_back(VDBSEG_DEFAULT_SHARED_DATA_DIR);
    for (const fs::path& folder : folders) {
        const fs::path candidate = folder / name;
        std::error_code error;
        if (fs::is_regular_file(candidate, error)) return candidate;
    }
    return std::nullopt;
}

std::string readFileBytes(const fs::path& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot read " + path.string());
    std::ostringstream bytes;
    bytes << in.rdbuf();
    return bytes.str();
}

void writeFileBytes(const fs::path& path, const std::string& bytes)
{
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::runtime_error("cannot write " + path.string());
}

CliProcess::CliProcess(const std::vector<std::string>& args)
{
    const fs::path outPath = mCaptures.file("stdout"), errPath = mCaptures.file("stderr");
    std::vector<std::string> argvStrings{VDBSEG_CLI_PATH};
    argvStrings.insert(argvStrings.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& arg : argvStrings) argv.push_back(arg.data());
    argv.push_back(nullptr);

    mPid = fork();
    if (mPid < 0) throw std::runtime_error("fork failed");
    if (mPid == 0) {
        const int out = open(outPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int err = open(errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (out < 0 || err < 0) _exit(127);
        dup2(out, STDOUT_FILENO);
        dup2(err, STDERR_FILENO);
        // As a user at a terminal runs it: the tool keeps a stop signal
        // ignored at its start (nohup), and a test run in the background
        // (a CI script's `&`) would otherwise hand it SIGINT ignored.
        for (const int stop : {SIGINT, SIGTERM, SIGHUP}) std::signal(stop, SIG_DFL);
        execv(argv[0], argv.data());
        _exit(127);
    }
}

CliProcess::~CliProcess()
{
    if (mEnded) return;
    kill(mPid, SIGKILL);
    waitpid(mPid, nullptr, 0);
}

std::string CliProcess::errorOutputSoFar() const
{
    std::ifstream in(mCaptures.file("stderr"), std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    return bytes.str();
}

void CliProcess::sendSignal(int signalNumber)
{
    if (!mEnded) kill(mPid, signalNumber);
}

ProcessResult CliProcess::wait(int timeoutSeconds)
{
    int status = 0;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeoutSeconds);
    while (waitpid(mPid, &status, WNOHANG) == 0) {
        if (std::chrono::steady_clock::now() > deadline) {
            kill(mPid, SIGKILL);
            waitpid(mPid, &status, 0);
            break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    mEnded = true;
    ProcessResult result;
    result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    result.out = readFileBytes(mCaptures.file("stdout"));
    result.err = readFileBytes(mCaptures.file("stderr"));
    return result;
}

std::string cliPath() { return VDBSEG_CLI_PATH; }

ProcessResult runCli(const std::vector<std::string>& args, int timeoutSeconds)
{
    return CliProcess(args).wait(timeoutSeconds);
}

} // namespace vdbseg::test
