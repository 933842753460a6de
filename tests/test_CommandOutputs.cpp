// How the commands treat the paths of their outputs: one that cannot be
// written is refused before any work (reading, estimating, rendering), as
// `segment` does, rather than after it; /dev/stdout is written where the
// shell pointed it.
#include <vdbseg/WritePointCloud.h>

#include "TestSupport.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <sys/stat.h>
#include <sys/wait.h>

namespace {

namespace fs = std::filesystem;
using vdbseg::test::runCli;
using vdbseg::test::TempDir;

TEST(CommandOutputs, AnUnwritableOutputIsRefusedBeforeAnyWork)
{
    const TempDir dir;
    const fs::path cloud = dir.file("sphere.ply");
    vdbseg::writePly(vdbseg::test::shape("sphere", 500), cloud);
    const std::string missing = (dir.path() / "missing").string();
    fs::create_symlink(dir.file("loop_b"), dir.file("loop_a"));
    fs::create_symlink(dir.file("loop_a"), dir.file("loop_b"));
    const std::string loop = dir.file("loop_a").string();
    struct Case
    {
        std::vector<std::string> args;
        std::string message;
    };
    const std::vector<Case> cases = {
        {{"curvature", cloud.string(), "-o", missing + "/c.ply"}, "the folder " + missing + " does not exist"},
        {{"render", cloud.string(), "-o", missing + "/r.png"}, "the folder " + missing + " does not exist"},
        {{"render", cloud.string(), "-o", dir.path().string()}, ": is a folder"},
        {{"generate", "cube", "-o", missing + "/g.ply"}, "the folder " + missing + " does not exist"},
        {{"eval", "--truth", cloud.string(), "--result", cloud.string(), "-o", missing + "/e.json"},
         "the folder " + missing + " does not exist"},
        {{"curvature", cloud.string(), "-o", loop + "/c.ply"},
         "cannot reach the folder " + loop + " (Too many levels of symbolic links)"},
    };
    for (const Case& c : cases) {
        const auto run = runCli(c.args);
        EXPECT_EQ(run.exitCode, 1) << c.args[0] << "\n" << run.err;
        EXPECT_NE(run.err.find(c.message), std::string::npos) << c.args[0] << "\n" << run.err;
        // Every command prints its first stage's time once it is done: a
        // refusal before any work comes without one.
        EXPECT_EQ(run.err.find(" s\n"), std::string::npos) << c.args[0] << "\n" << run.err;
        EXPECT_FALSE(fs::exists(missing));
    }
}

TEST(CommandOutputs, ANamedDescriptorIsCheckedByItsOpenMode)
{
    // /dev/fd/0 on a writable file, opened for reading: the file's own
    // permissions said "writable", and the run failed after its work.
    const TempDir dir;
    const fs::path input = dir.file("input.txt"), err = dir.file("err.txt");
    vdbseg::test::writeFileBytes(input, "x\n");
    const std::string command = vdbseg::test::cliPath() + " generate cube -o /dev/fd/0 < '" +
                                input.string() + "' 2> '" + err.string() + "'";
    const int status = std::system(command.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 1);
    const std::string message = vdbseg::test::readFileBytes(err);
    EXPECT_NE(message.find("/dev/fd/0: cannot write (open for reading only)"), std::string::npos) << message;
    EXPECT_EQ(message.find(" s\n"), std::string::npos) << message; // before any work
    EXPECT_EQ(vdbseg::test::readFileBytes(input), "x\n");
}

TEST(CommandOutputs, DevStdoutIntoAFileKeepsTheShellsRedirection)
{
    // /dev/stdout is a link to the file the shell opened: followed and
    // renamed over, it replaced that file (what `>>` appended to was lost)
    // or, once the file was deleted, made a new one named "... (deleted)".
    const TempDir dir;
    const fs::path cloud = dir.file("cube.ply"), labels = dir.file("labels.ply");
    vdbseg::writePly(vdbseg::test::shape("cube", 600), cloud);
    ASSERT_EQ(runCli({"segment", cloud.string(), "--seeds", "0", "-q", "-o", labels.string()}).exitCode, 0);
    const std::string eval = vdbseg::test::cliPath() + " eval -q --truth '" + cloud.string() +
                             "' --result '" + labels.string() + "' -o /dev/stdout";
    const fs::path log = dir.file("log.json");
    vdbseg::test::writeFileBytes(log, "earlier\n");
    struct stat before {};
    ASSERT_EQ(::stat(log.c_str(), &before), 0);
    ASSERT_EQ(std::system((eval + " >> '" + log.string() + "'").c_str()), 0);
    struct stat after {};
    ASSERT_EQ(::stat(log.c_str(), &after), 0);
    EXPECT_EQ(after.st_ino, before.st_ino);
    const std::string appended = vdbseg::test::readFileBytes(log);
    EXPECT_EQ(appended.rfind("earlier\n{", 0), 0u) << appended;
    // eval prints its JSON and writes it to -o: twice, one after the other.
    EXPECT_NE(appended.find("rand_index_error", appended.find("rand_index_error") + 1), std::string::npos);

    const fs::path gone = dir.file("gone.json");
    const std::string deleted = "exec > '" + gone.string() + "'; rm '" + gone.string() + "'; " + eval;
    ASSERT_EQ(std::system(("bash -c \"" + deleted + "\"").c_str()), 0);
    for (const auto& entry : fs::directory_iterator(dir.path())) {
        EXPECT_EQ(entry.path().filename().string().find("gone"), std::string::npos) << entry.path();
    }
}

TEST(CommandOutputs, AReaderThatLeavesEarlyIsAnErrorNotTheEndOfTheRun)
{
    // With SIGPIPE at its default a `| head` killed the tool (exit 141): a
    // segmentation whose progress went into the pipe ended without outputs.
    const TempDir dir;
    const fs::path cloud = dir.file("cube.ply"), labels = dir.file("labels.ply");
    vdbseg::writePly(vdbseg::test::shape("cube", 600), cloud);
    const std::string cli = vdbseg::test::cliPath();
    const fs::path status = dir.file("status.txt"), err = dir.file("err.txt");
    const auto exitOfFirst = [&](const std::string& pipeline) {
        const std::string script = pipeline + "; echo \\${PIPESTATUS[0]} > '" + status.string() + "'";
        EXPECT_EQ(std::system(("bash -c \"" + script + "\"").c_str()), 0) << pipeline;
        return std::stoi(vdbseg::test::readFileBytes(status));
    };
    // The reader has left before the tool writes: `true` ends at once, the
    // tool starts a second later.
    EXPECT_EQ(exitOfFirst("(sleep 1; " + cli + " info '" + cloud.string() + "' 2> '" + err.string() +
                          "') | true"),
              1);
    const std::string message = vdbseg::test::readFileBytes(err);
    EXPECT_NE(message.find("cannot write to the standard output (Broken pipe)"), std::string::npos) << message;
    EXPECT_EQ(exitOfFirst(cli + " segment '" + cloud.string() + "' --seeds 0 -o '" + labels.string() +
                          "' 2>&1 | head -c 1 > /dev/null"),
              0);
    EXPECT_TRUE(fs::exists(labels));
}

} // namespace
