// vdb_segment curvature: output properties, options, exit codes.
#include "TestSupport.h"

#include <vdbseg/ReadPointCloud.h>
#include <vdbseg/WritePointCloud.h>

#include <gtest/gtest.h>

namespace vdbseg {
namespace {

using test::runCli;

std::filesystem::path writeShape(const test::TempDir& dir, const std::string& name, std::size_t points)
{
    const std::filesystem::path path = dir.file(name + ".ply");
    writePly(test::shape(name, points), path);
    return path;
}

TEST(CommandCurvature, WritesNormalsAndCurvaturesUnderTheirNames)
{
    const test::TempDir dir;
    const auto input = writeShape(dir, "sphere", 8000);
    const auto output = dir.file("out.ply");
    const auto result = runCli({"curvature", input.string(), "-o", output.string(), "--quiet"});
    ASSERT_EQ(result.exitCode, 0) << result.err;
    EXPECT_TRUE(result.err.empty()) << result.err;
    const PointCloud cloud = readPointCloud(output);
    ASSERT_EQ(cloud.size(), 8000u);
    ASSERT_TRUE(cloud.hasNormals());
    for (const char* name : {"k1", "k2", "gaussian_curvature", "mean_curvature", "k1_true"}) {
        ASSERT_TRUE(cloud.floatAttributes.count(name)) << name;
    }
    EXPECT_TRUE(cloud.intAttributes.count("degenerate"));
    EXPECT_FALSE(cloud.floatAttributes.count("d1x"));
    // A unit sphere with outward normals: k1 = k2 = H = K = 1.
    const auto& mean = cloud.floatAttributes.at("mean_curvature");
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        ASSERT_NEAR(mean[i], 1.f, 0.02f) << i;
        ASSERT_GT(cloud.normals[i].dot(cloud.positions[i]), 0.99f) << i;
    }
}

TEST(CommandCurvature, OptionsReachTheStage)
{
    const test::TempDir dir;
    const auto input = writeShape(dir, "torus", 10000);
    const auto output = dir.file("out.ply");
    const auto result = runCli({"curvature", input.string(), "-o", output.string(), "--method",
                                "paper", "--k", "30", "--neighborhood", "fixed", "--smooth", "0",
                                "--principal-directions", "--ascii", "--threads", "1"});
    ASSERT_EQ(result.exitCode, 0) << result.err;
    EXPECT_NE(result.err.find("wrote"), std::string::npos) << result.err;
    const PointCloud cloud = readPointCloud(output);
    for (const char* name : {"d1x", "d1y", "d1z", "d2x", "d2y", "d2z"}) {
        ASSERT_TRUE(cloud.floatAttributes.count(name)) << name;
    }
    // The paper's values are revised-PCA ratios in [0, 1/2], not 1/length.
    for (float k1 : cloud.floatAttributes.at("k1")) ASSERT_LE(k1, 0.5f);
    EXPECT_NE(test::readFileBytes(output).find("method paper"), std::string::npos);
}

TEST(CommandCurvature, ReportsBadUsageAndBadInput)
{
    const test::TempDir dir;
    const auto input = writeShape(dir, "sphere", 30);
    const auto output = dir.file("out.ply");
    // --k 40 on 30 points: a parameter error, exit 2, and no output file.
    auto result = runCli({"curvature", input.string(), "-o", output.string()});
    EXPECT_EQ(result.exitCode, 2);
    EXPECT_NE(result.err.find("k = 40"), std::string::npos) << result.err;
    EXPECT_FALSE(std::filesystem::exists(output));

    result = runCli({"curvature", input.string(), "-o", output.string(), "--method", "jet"});
    EXPECT_EQ(result.exitCode, 2);
    result = runCli({"curvature", input.string()});
    EXPECT_EQ(result.exitCode, 2);
    result = runCli({"curvature", dir.file("missing.ply").string(), "-o", output.string()});
    EXPECT_EQ(result.exitCode, 1);
    EXPECT_NE(result.err.find("missing.ply"), std::string::npos) << result.err;

    test::writeFileBytes(dir.file("line.xyz"), "0 0 0\n1 1 1\n2 2 2\n3 3 3\n4 4 4\n5 5 5\n6 6 6\n"
                                               "7 7 7\n8 8 8\n9 9 9\n10 10 10\n11 11 11\n");
    result = runCli({"curvature", dir.file("line.xyz").string(), "-o", output.string(), "--k", "6"});
    EXPECT_EQ(result.exitCode, 1);
    EXPECT_NE(result.err.find("one line"), std::string::npos) << result.err;

    // The output may not be the input, and NaN is no number in range.
    const std::string before = test::readFileBytes(input);
    result = runCli({"curvature", input.string(), "-o", input.string(), "--k", "6"});
    EXPECT_EQ(result.exitCode, 2);
    EXPECT_NE(result.err.find("is the input file"), std::string::npos) << result.err;
    EXPECT_EQ(test::readFileBytes(input), before);
    result = runCli({"curvature", input.string(), "-o", output.string(), "--k", "6", "--smooth", "nan"});
    EXPECT_EQ(result.exitCode, 2);
    EXPECT_NE(result.err.find("--smooth"), std::string::npos) << result.err;
    EXPECT_FALSE(std::filesystem::exists(output));
}

TEST(CommandCurvature, HelpDescribesEveryOption)
{
    const auto result = runCli({"curvature", "--help"});
    ASSERT_EQ(result.exitCode, 0);
    for (const char* option : {"--output", "--k", "--neighborhood", "--method", "--directions",
                               "--smooth", "--principal-directions", "--ignore-normals",
                               "--keep-normal-signs", "--ascii", "--threads", "--quiet", "--format"}) {
        EXPECT_NE(result.out.find(option), std::string::npos) << option;
    }
}

} // namespace
} // namespace vdbseg
