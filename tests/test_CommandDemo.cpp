// vdb_segment demo, end to end on a small cube: every output, and Rand index
// errors that are the ones of the written labels.
#include "TestSupport.h"

#include <vdbseg/ReadPointCloud.h>
#include <vdbseg/SegmentationMetrics.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <set>
#include <sstream>
#include <thread>

namespace vdbseg {
namespace {

namespace fs = std::filesystem;

/// The demo's line for one segmentation, as printed.
struct DemoLine
{
    std::size_t seeds = 0, segments = 0;
    double randIndexError = -1.0;
};

DemoLine findLine(const std::string& out, const std::string& name)
{
    std::istringstream lines(out);
    std::string line;
    while (std::getline(lines, line)) {
        if (line.rfind(name + " ", 0) != 0) continue;
        DemoLine found;
        const std::string format = name + " %zu seeds %zu segments Rand index error %lf";
        if (std::sscanf(line.c_str(), format.c_str(), &found.seeds, &found.segments,
                        &found.randIndexError) == 3) {
            return found;
        }
    }
    ADD_FAILURE() << "no line for " << name << " in\n" << out;
    return {};
}

TEST(CommandDemo, WritesEveryOutputAndTheTrueRandIndexErrors)
{
    const test::TempDir dir;
    const fs::path folder = dir.file("demo");
    const auto run = test::runCli({"demo", "--output-dir", folder.string(), "--shape", "cube",
                                   "--points", "5000", "--quiet"});
    ASSERT_EQ(run.exitCode, 0) << run.err;
    EXPECT_TRUE(run.err.empty()) << run.err;
    // The last line names the folder.
    ASSERT_FALSE(run.out.empty());
    const std::string lastLine = run.out.substr(run.out.rfind('\n', run.out.size() - 2) + 1);
    EXPECT_EQ(fs::path(lastLine.substr(0, lastLine.size() - 1)), fs::absolute(folder).lexically_normal());

    const PointCloud shape = readPointCloud(folder / "shape.ply");
    ASSERT_EQ(shape.size(), 5000u);
    const std::vector<std::int32_t>& truth = shape.intAttributes.at("label");
    for (const std::string name : {"true_part_seeds", "automatic_seeds"}) {
        SCOPED_TRACE(name);
        const DemoLine line = findLine(run.out, name);
        // The cube's six faces: one seed each, by construction or found.
        EXPECT_EQ(line.seeds, 6u);
        EXPECT_EQ(line.segments, 6u);
        // Measured 0.0409 for both on this cube.
        EXPECT_LT(line.randIndexError, 0.1);

        for (const char* extension : {".ply", ".vdb", ".json", ".png"}) {
            EXPECT_GT(fs::file_size(folder / (name + extension)), 0u) << extension;
        }
        std::set<std::string> meshes;
        for (const auto& entry : fs::directory_iterator(folder / (name + "_fronts"))) {
            meshes.insert(entry.path().filename().string());
        }
        EXPECT_EQ(meshes, (std::set<std::string>{"front_0.obj", "front_1.obj", "front_2.obj",
                                                 "front_3.obj", "front_4.obj", "front_5.obj"}));

        // The printed error is that of the labels written (4 decimals).
        const PointCloud parts = readPointCloud(folder / (name + ".ply"));
        ASSERT_EQ(parts.positions, shape.positions);
        const RegionMeasures measures = compareRegions(truth, parts.intAttributes.at("label"));
        EXPECT_NEAR(line.randIndexError, measures.randIndexError, 5e-5);
        EXPECT_EQ(measures.resultSegmentCount, line.segments);
    }
    // Written into a staging folder and moved out of it: nothing else is left.
    std::set<std::string> entries;
    for (const auto& entry : fs::directory_iterator(folder)) entries.insert(entry.path().filename().string());
    std::set<std::string> expected = {"shape.ply"};
    for (const std::string name : {"true_part_seeds", "automatic_seeds"}) {
        for (const char* suffix : {".ply", ".vdb", ".json", ".png", "_fronts"}) expected.insert(name + suffix);
    }
    EXPECT_EQ(entries, expected);
}

TEST(CommandDemo, BadOptionsAreUsageErrors)
{
    const test::TempDir dir;
    for (const std::vector<std::string>& args :
         {std::vector<std::string>{"--shape", "teapot"}, {"--points", "10"}, {"--noise", "-1"}}) {
        std::vector<std::string> command = {"demo", "--output-dir", dir.file("demo").string(), "--quiet"};
        command.insert(command.end(), args.begin(), args.end());
        const auto run = test::runCli(command, 60);
        EXPECT_EQ(run.exitCode, 2) << args[0] << "\n" << run.err;
        EXPECT_NE(run.err.find(args[1]), std::string::npos) << run.err;
        EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
        EXPECT_FALSE(fs::exists(dir.file("demo"))) << args[0];
    }
}

// A demo that fails after it began writing, or is interrupted, leaves no
// file of its own: not the output folder it would have created, nor, in a
// folder that exists, anything beside what was there.
TEST(CommandDemo, FailureOrInterruptLeavesNoFileOfItsOwn)
{
    const test::TempDir dir;
    const auto demo = [&dir](const fs::path& folder, std::vector<std::string> args) {
        args.insert(args.begin(), {"demo", "--points", "2000", "--quiet", "--output-dir", folder.string()});
        return test::runCli(args, 120);
    };
    // The voxel size is refused only once the shape is generated and written.
    auto run = demo(dir.file("new") / "demo", {"--voxel-size", "1e-9"});
    EXPECT_EQ(run.exitCode, 2) << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    EXPECT_FALSE(fs::exists(dir.file("new")));

    const fs::path existing = dir.file("existing");
    fs::create_directory(existing);
    test::writeFileBytes(existing / "notes.txt", "mine");
    test::writeFileBytes(existing / "shape.ply", "an earlier demo's");
    run = demo(existing, {"--max-memory", "1"});
    EXPECT_EQ(run.exitCode, 2) << run.err;
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(existing)) names.insert(entry.path().filename().string());
    EXPECT_EQ(names, (std::set<std::string>{"notes.txt", "shape.ply"}));
    EXPECT_EQ(test::readFileBytes(existing / "shape.ply"), "an earlier demo's");

    run = demo(existing / "notes.txt", {});
    EXPECT_EQ(run.exitCode, 1) << run.err;
    EXPECT_NE(run.err.find("is a file, not a folder"), std::string::npos) << run.err;

    // A link that names nothing is said so and left in place.
    const fs::path dangling = dir.file("dangling");
    fs::create_symlink(dir.file("nowhere"), dangling);
    run = demo(dangling, {});
    EXPECT_EQ(run.exitCode, 1) << run.err;
    EXPECT_NE(run.err.find("a link to " + dir.file("nowhere").string() + ", which does not exist"),
              std::string::npos) << run.err;
    EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dangling)));
    EXPECT_FALSE(fs::exists(dir.file("nowhere")));

    // Interrupted in the first segmentation, when shape.ply is written.
    const fs::path interrupted = dir.file("interrupted");
    test::CliProcess process({"demo", "--points", "50000", "--output-dir", interrupted.string()});
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (process.errorOutputSoFar().find("spatial sort:") == std::string::npos &&
           std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_NE(process.errorOutputSoFar().find("spatial sort:"), std::string::npos);
    process.sendSignal(SIGINT);
    run = process.wait(30);
    EXPECT_EQ(run.exitCode, 130) << run.err;
    EXPECT_NE(run.err.find("interrupted, no output written"), std::string::npos) << run.err;
    EXPECT_FALSE(fs::exists(interrupted));
}

} // namespace
} // namespace vdbseg
