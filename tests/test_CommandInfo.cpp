// `vdb_segment info`: text and JSON output on clouds whose figures are known,
// and the exit codes and messages for bad input and bad usage.
#include <vdbseg/WritePointCloud.h>

#include "TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>

#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>

namespace {

using vdbseg::test::runCli;
using vdbseg::test::TempDir;

/// A 10 x 8 grid in the plane z = 2 with spacing 0.5, labelled by column
/// band: 0 (x < 2), 1 (2 <= x < 4), 7 (x >= 4).
vdbseg::PointCloud labelledGrid()
{
    vdbseg::PointCloud cloud;
    for (int i = 0; i < 10; ++i) {
        for (int j = 0; j < 8; ++j) {
            const float x = 0.5f * static_cast<float>(i);
            cloud.positions.emplace_back(x, 0.5f * static_cast<float>(j), 2.f);
            cloud.intAttributes["label"].push_back(x < 2.f ? 0 : x < 4.f ? 1 : 7);
            cloud.floatAttributes["curvature"].push_back(0.f);
        }
    }
    return cloud;
}

TEST(CommandInfo, JsonReportsCountsBoundsSpacingAndSegments)
{
    const TempDir dir;
    const auto path = dir.file("grid.ply");
    vdbseg::writePly(labelledGrid(), path);
    const auto result = runCli({"info", path.string(), "--json", "--quiet"});
    ASSERT_EQ(result.exitCode, 0) << result.err;
    EXPECT_EQ(result.err, "");
    const nlohmann::json info = nlohmann::json::parse(result.out);
    EXPECT_EQ(info["points"], 80);
    EXPECT_EQ(info["format"], "ply");
    EXPECT_EQ(info["encoding"], "binary_little_endian");
    EXPECT_EQ(info["bounds"]["min"], nlohmann::json::array({0.0, 0.0, 2.0}));
    EXPECT_EQ(info["bounds"]["max"], nlohmann::json::array({4.5, 3.5, 2.0}));
    EXPECT_NEAR(info["bounds"]["diagonal"].get<double>(), std::hypot(4.5, 3.5), 1e-6);
    // Every grid point's nearest neighbour is 0.5 away.
    EXPECT_EQ(info["mean_spacing"], 0.5);
    EXPECT_EQ(info["normals"], false);
    EXPECT_EQ(info["colors"], false);
    EXPECT_EQ(info["int_attributes"], nlohmann::json::array({"label"}));
    EXPECT_EQ(info["float_attributes"], nlohmann::json::array({"curvature"}));
    EXPECT_EQ(info["labels"]["segments"], 3);
    EXPECT_EQ(info["labels"]["counts"],
              nlohmann::json::parse(R"([{"label":0,"points":32},{"label":1,"points":32},{"label":7,"points":16}])"));
    ASSERT_EQ(info["properties"].size(), 5u);
    EXPECT_EQ(info["properties"][3]["name"], "curvature");
    EXPECT_EQ(info["properties"][3]["role"], "float attribute");
    EXPECT_EQ(info["properties"][4]["role"], "label (int attribute)");
}

TEST(CommandInfo, TextListsEverything)
{
    const TempDir dir;
    const auto path = dir.file("grid.xyz");
    vdbseg::test::writeFileBytes(path, "0 0 0 0 0 1\n1 0 0 0 0 1\n0 3 0 0 0 1\n");
    const auto result = runCli({"info", path.string(), "-q"});
    ASSERT_EQ(result.exitCode, 0) << result.err;
    for (const std::string expected :
         {"points        3\n", "format        xyz (ascii)\n", "diagonal      3.1622777\n",
          "mean spacing  1.6666666 ", "normals       yes\n", "colours       no\n",
          "  nx            float32   normal x\n", "note          no header line: columns read as 'x y z nx ny nz'\n"}) {
        EXPECT_NE(result.out.find(expected), std::string::npos) << "missing '" << expected << "' in\n" << result.out;
    }
    EXPECT_EQ(result.out.find("labels"), std::string::npos);
}

TEST(CommandInfo, ReadOptionsReachTheReader)
{
    const TempDir dir;
    const auto path = dir.file("cloud.dat");
    vdbseg::test::writeFileBytes(path, "1 2 3 4\n5 6 7 8\nnan 0 0 1\n");
    auto result = runCli({"info", path.string(), "-q", "--format", "XYZ", "--columns", "x,y,z,label",
                          "--skip-non-finite", "--json"});
    ASSERT_EQ(result.exitCode, 0) << result.err;
    const nlohmann::json info = nlohmann::json::parse(result.out);
    EXPECT_EQ(info["points"], 2);
    EXPECT_EQ(info["labels"]["segments"], 2);
    EXPECT_EQ(info["notes"].back(), "dropped 1 point with a non-finite coordinate");

    result = runCli({"info", path.string(), "-q", "--format", "xyz"});
    EXPECT_EQ(result.exitCode, 1);
    EXPECT_NE(result.err.find("non-finite coordinate"), std::string::npos) << result.err;
}

TEST(CommandInfo, BadInputExitsOneWithOneLine)
{
    const TempDir dir;
    const auto missing = dir.file("missing.ply");
    auto result = runCli({"info", missing.string(), "--quiet"});
    EXPECT_EQ(result.exitCode, 1);
    EXPECT_EQ(result.err, "vdb_segment info: error: " + missing.string() + ": cannot open (No such file or directory)\n");
    EXPECT_EQ(result.out, "");
    // Without --quiet, stage timings come first; the error is still the last line.
    result = runCli({"info", missing.string()});
    EXPECT_EQ(result.exitCode, 1);
    EXPECT_NE(result.err.find("\nvdb_segment info: error: " + missing.string() + ": cannot open"), std::string::npos)
        << result.err;

    const auto broken = dir.file("broken.ply");
    vdbseg::test::writeFileBytes(broken, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                         "property float y\nproperty float z\nend_header\n1 2 3\n");
    result = runCli({"info", broken.string(), "-q"});
    EXPECT_EQ(result.exitCode, 1);
    EXPECT_EQ(result.err, "vdb_segment info: error: " + broken.string() +
                              ": truncated data: the file ends after 1 of 3 vertices\n");
}

// Output that cannot reach stdout (a full device) is an error, not a success.
TEST(CommandInfo, AFullStandardOutputIsAnError)
{
    const TempDir dir;
    const auto cloud = dir.file("sphere.ply");
    vdbseg::writePly(vdbseg::test::shape("sphere", 200), cloud);
    // A device of its own (creating one takes root), so that no device of the
    // machine's is at stake.
    const auto full = dir.file("full");
    if (::mknod(full.c_str(), S_IFCHR | 0666, makedev(1, 7)) != 0) GTEST_SKIP() << "mknod needs root";
    const std::string command = vdbseg::test::cliPath() + " info --json -q '" + cloud.string() +
                                "' > '" + full.string() + "' 2> '" + dir.file("err.txt").string() + "'";
    const int status = std::system(command.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 1);
    const std::string err = vdbseg::test::readFileBytes(dir.file("err.txt"));
    EXPECT_NE(err.find("cannot write to the standard output (No space left on device)"), std::string::npos) << err;
}

// An error message quotes names as given, but a control character in one
// (here the escape that clears a terminal) is printed as '?'.
TEST(CommandInfo, ControlCharactersInAMessageArePrintedAsQuestionMarks)
{
    const TempDir dir;
    const auto path = dir.file("odd\x1b[2Jname.ply");
    vdbseg::test::writeFileBytes(path, "not a ply");
    const auto result = runCli({"info", path.string(), "-q"});
    EXPECT_EQ(result.exitCode, 1) << result.err;
    EXPECT_NE(result.err.find("odd?[2Jname.ply"), std::string::npos) << result.err;
    EXPECT_EQ(result.err.find('\x1b'), std::string::npos) << result.err;

    // So in a usage error of the command line.
    const auto usage = runCli({"info", path.string(), "--bad\x1b[2J"});
    EXPECT_EQ(usage.exitCode, 2) << usage.err;
    EXPECT_NE(usage.err.find("--bad?[2J"), std::string::npos) << usage.err;
    EXPECT_EQ(usage.err.find('\x1b'), std::string::npos) << usage.err;

    // So in the text summary, for a property named in the file's header.
    const auto header = dir.file("header.ply");
    vdbseg::test::writeFileBytes(header, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                         "property float y\nproperty float z\nproperty int \x1b[31mred\n"
                                         "end_header\n0 0 0 1\n");
    const auto summary = runCli({"info", header.string(), "-q"});
    EXPECT_EQ(summary.exitCode, 0) << summary.err;
    EXPECT_NE(summary.out.find("?[31mred"), std::string::npos) << summary.out;
    EXPECT_EQ(summary.out.find('\x1b'), std::string::npos) << summary.out;
}

TEST(CommandInfo, BadUsageExitsTwo)
{
    const TempDir dir;
    const auto path = dir.file("grid.ply");
    vdbseg::writePly(labelledGrid(), path);
    EXPECT_EQ(runCli({"info"}).exitCode, 2);
    EXPECT_EQ(runCli({"info", path.string(), "--no-such-option"}).exitCode, 2);
    const auto format = runCli({"info", path.string(), "--format", "las"});
    EXPECT_EQ(format.exitCode, 2);
    EXPECT_NE(format.err.find("--format: 'las' is none of auto, ply, off, obj, xyz, pcd"), std::string::npos) << format.err;
    const auto columns = runCli({"info", path.string(), "--columns", "x,y,z"});
    EXPECT_EQ(columns.exitCode, 2);
    EXPECT_NE(columns.err.find("textColumns: only XYZ text files have columns"), std::string::npos) << columns.err;
}

TEST(CommandInfo, HelpDescribesEveryOption)
{
    const auto result = runCli({"info", "--help"});
    EXPECT_EQ(result.exitCode, 0);
    for (const std::string option : {"--json", "--format", "--columns", "--skip-non-finite", "--threads", "--quiet"}) {
        EXPECT_NE(result.out.find(option), std::string::npos) << option << " missing from\n" << result.out;
    }
}

} // namespace
