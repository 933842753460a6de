// What every command that writes a file does with an output it cannot
// write: it says so before any work (reading, estimating, rendering), as
// `segment` does, rather than after it.
#include <vdbseg/WritePointCloud.h>

#include "TestSupport.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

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

} // namespace
