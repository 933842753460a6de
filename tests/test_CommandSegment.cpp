// vdb_segment segment, end to end: the labelled PLY, the seeds in every
// form, the JSON report, the .vdb grids, the front meshes, thread-count
// independence, Ctrl-C, and one-line errors that leave no file behind.
#include "TestSupport.h"

#include <vdbseg/ReadPointCloud.h>
#include <vdbseg/Seeds.h>
#include <vdbseg/SegmentationMetrics.h>
#include <vdbseg/Shapes.h>
#include <vdbseg/WritePointCloud.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <openvdb/io/File.h>
#include <openvdb/points/PointCount.h>
#include <openvdb/points/PointDataGrid.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <future>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

namespace vdbseg {
namespace {

namespace fs = std::filesystem;
using test::runCli;

/// A generated shape with its ground truth, written as a PLY file.
struct Shape
{
    PointCloud cloud;
    fs::path path;
};

Shape writeShape(const test::TempDir& dir, const std::string& name, std::size_t points)
{
    ShapeOptions options;
    options.pointCount = points;
    Shape shape{generateShape(name, options), dir.file(name + ".ply")};
    writePly(shape.cloud, shape.path);
    return shape;
}

/// One seed per true part (seedsFromLabels()), as point indices.
std::vector<std::uint32_t> truePartSeeds(const PointCloud& cloud)
{
    std::vector<std::uint32_t> seeds;
    for (const SeedRequest& request : seedsFromLabels(cloud.positions, cloud.intAttributes.at("label"))) {
        seeds.push_back(static_cast<std::uint32_t>(request.index));
    }
    return seeds;
}

std::string joined(const std::vector<std::uint32_t>& indices)
{
    std::string text;
    for (std::uint32_t i : indices) text += (text.empty() ? "" : ",") + std::to_string(i);
    return text;
}

/// `segment` of a generated cube with one seed per true part, writing
/// parts.ply and the report parts.json into the test's folder.
struct CubeRun
{
    Shape cube;
    std::vector<std::uint32_t> seeds;
    fs::path ply, report;
    test::ProcessResult run;
};

CubeRun segmentCube(const test::TempDir& dir, std::size_t points,
                    const std::vector<std::string>& options)
{
    CubeRun c{writeShape(dir, "cube", points), {}, dir.file("parts.ply"), dir.file("parts.json"), {}};
    c.seeds = truePartSeeds(c.cube.cloud);
    std::vector<std::string> args{"segment",   c.cube.path.string(), "-o",    c.ply.string(),
                                  "--seeds",   joined(c.seeds),      "--report", c.report.string(),
                                  "--quiet"};
    args.insert(args.end(), options.begin(), options.end());
    c.run = runCli(args);
    return c;
}

nlohmann::json readJson(const fs::path& path)
{
    return nlohmann::json::parse(test::readFileBytes(path));
}

/// Every entry under @a dir, recursively, as paths relative to it.
std::set<std::string> entriesIn(const fs::path& dir)
{
    std::set<std::string> names;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
        names.insert(fs::relative(entry.path(), dir).string());
    }
    return names;
}

std::size_t lineCount(const std::string& text)
{
    return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

/// The vertices ("v" lines) and triangles ("f" lines, 1-based) of an OBJ file.
struct ObjMesh
{
    std::vector<Eigen::Vector3f> vertices;
    std::vector<std::array<long, 3>> faces;
};

ObjMesh readObj(const fs::path& path)
{
    ObjMesh mesh;
    std::istringstream in(test::readFileBytes(path));
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream fields(line);
        std::string kind;
        fields >> kind;
        if (kind == "v") {
            Eigen::Vector3f v;
            fields >> v.x() >> v.y() >> v.z();
            mesh.vertices.push_back(v);
        } else if (kind == "f") {
            std::array<long, 3> f{};
            fields >> f[0] >> f[1] >> f[2];
            mesh.faces.push_back(f);
        }
    }
    return mesh;
}

/// "x y z" of @a p, exact as a float.
std::string pointText(const Eigen::Vector3f& p)
{
    char text[128];
    std::snprintf(text, sizeof text, "%.9g %.9g %.9g", double(p.x()), double(p.y()), double(p.z()));
    return text;
}

openvdb::Vec3d toVdb(const Eigen::Vector3f& p) { return openvdb::Vec3d(p.x(), p.y(), p.z()); }

// The labelled PLY: the input points in input order, each with a label
// 0..n-1 (segment k grown from the k-th seed), its segment's colour and the
// curvature measure the fronts used.
TEST(CommandSegment, WritesTheInputPointsWithLabelsColoursAndCurvature)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 8000);
    const std::vector<std::uint32_t> seeds = truePartSeeds(cube.cloud);
    ASSERT_EQ(seeds.size(), 6u);
    const fs::path output = dir.file("parts.ply");
    const auto run = runCli({"segment", cube.path.string(), "-o", output.string(), "--seeds", joined(seeds)});
    ASSERT_EQ(run.exitCode, 0) << run.err;
    // Progress: every stage's time, then the summary.
    for (const char* stage : {"surface geometry:", "voxel shell:", "front propagation:",
                              "boundary cut:", "write:", "6 segments (6 seeds)"}) {
        EXPECT_NE(run.err.find(stage), std::string::npos) << stage << "\n" << run.err;
    }

    const PointCloud parts = readPointCloud(output);
    ASSERT_EQ(parts.size(), cube.cloud.size());
    for (std::size_t i = 0; i < parts.size(); ++i) {
        ASSERT_EQ(parts.positions[i], cube.cloud.positions[i]) << i;
    }
    ASSERT_TRUE(parts.hasNormals());
    ASSERT_TRUE(parts.hasColors());
    ASSERT_TRUE(parts.intAttributes.count("label"));
    ASSERT_TRUE(parts.floatAttributes.count("curvature"));
    const std::vector<std::int32_t>& labels = parts.intAttributes.at("label");
    const std::vector<std::int32_t>& truth = cube.cloud.intAttributes.at("label");
    const std::vector<float>& curvature = parts.floatAttributes.at("curvature");

    for (std::size_t k = 0; k < seeds.size(); ++k) EXPECT_EQ(labels[seeds[k]], std::int32_t(k)) << k;
    std::map<std::int32_t, std::array<std::uint8_t, 3>> colorOf;
    for (std::size_t i = 0; i < parts.size(); ++i) {
        ASSERT_GE(labels[i], 0) << i;
        ASSERT_LT(labels[i], 6) << i;
        ASSERT_TRUE(std::isfinite(curvature[i]) && curvature[i] >= 0.f) << i;
        const auto [known, inserted] = colorOf.emplace(labels[i], parts.colors[i]);
        ASSERT_EQ(known->second, parts.colors[i]) << "point " << i << " label " << labels[i];
    }
    ASSERT_EQ(colorOf.size(), 6u);
    std::set<std::array<std::uint8_t, 3>> distinct;
    for (const auto& [label, color] : colorOf) distinct.insert(color);
    EXPECT_EQ(distinct.size(), colorOf.size());

    // Seeded on the faces of a cube, each segment is its face: it holds 93.8%
    // to 96.6% of its face's points (measured, 8000 points).
    for (std::int32_t part = 0; part < 6; ++part) {
        const std::int32_t label = labels[seeds[static_cast<std::size_t>(part)]];
        std::size_t inPart = 0, agreeing = 0;
        for (std::size_t i = 0; i < parts.size(); ++i) {
            if (truth[i] != part) continue;
            ++inPart;
            agreeing += labels[i] == label;
        }
        EXPECT_GT(double(agreeing) / double(inPart), 0.9) << "part " << part;
    }
    // The measure slows the fronts at the edges: it is high there and about
    // zero at the face centres (measured means: edges 1.07, centres < 1e-4).
    double edgeSum = 0, centreSum = 0;
    std::size_t edgeCount = 0, centreCount = 0;
    for (std::size_t i = 0; i < parts.size(); ++i) {
        Eigen::Vector3f a = parts.positions[i].cwiseAbs();
        std::sort(a.data(), a.data() + 3);
        if (a[1] > 0.95f) {
            edgeSum += curvature[i];
            ++edgeCount;
        } else if (a[1] < 0.5f) {
            centreSum += curvature[i];
            ++centreCount;
        }
    }
    ASSERT_GT(edgeCount, 0u);
    ASSERT_GT(centreCount, 0u);
    EXPECT_GT(edgeSum / edgeCount, 0.3);
    EXPECT_LT(centreSum / centreCount, 0.05);
}

TEST(CommandSegment, ResultDoesNotDependOnTheThreadCount)
{
    const test::TempDir dir;
    const Shape dumbbell = writeShape(dir, "dumbbell", 5000);
    std::vector<std::string> plys, reports;
    for (const char* threads : {"1", "2"}) {
        const fs::path ply = dir.file(std::string("threads") + threads + ".ply");
        const fs::path report = dir.file(std::string("threads") + threads + ".json");
        const auto run = runCli({"segment", dumbbell.path.string(), "-o", ply.string(), "--auto-seeds",
                                 "auto", "--report", report.string(), "--threads", threads, "--quiet"});
        ASSERT_EQ(run.exitCode, 0) << run.err;
        EXPECT_TRUE(run.err.empty()) << run.err;
        plys.push_back(test::readFileBytes(ply));
        nlohmann::json json = readJson(report);
        for (const char* measured : {"seconds", "peak_memory_bytes"}) json.erase(measured);
        for (const char* measured : {"advected_voxels_per_second", "pass_seconds"}) json["evolution"].erase(measured);
        reports.push_back(json.dump());
    }
    EXPECT_TRUE(plys[0] == plys[1]) << "the PLY files differ";
    EXPECT_EQ(reports[0], reports[1]);
}

// --seeds, --seed-points and --seeds-file name the same points; the seeds
// are taken in that order, and automatic ones come after them.
TEST(CommandSegment, EveryFormOfSeedNamesTheSamePoints)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 5000);
    const std::vector<std::uint32_t> seeds = truePartSeeds(cube.cloud);
    const auto byIndex = dir.file("by_index.ply");
    auto run = runCli({"segment", cube.path.string(), "-o", byIndex.string(), "--seeds", joined(seeds), "-q"});
    ASSERT_EQ(run.exitCode, 0) << run.err;

    // Seeds 0-1 by index, 2-3 by position 0.01 off the face along its normal
    // (the face point below stays the nearest sample), 4-5 from a file: one
    // index, one position.
    const auto offFace = [&](std::uint32_t i) {
        const auto& n = cube.cloud.floatAttributes;
        const Eigen::Vector3f normal(n.at("nx_true")[i], n.at("ny_true")[i], n.at("nz_true")[i]);
        return pointText(cube.cloud.positions[i] + 0.01f * normal);
    };
    const auto seedsFile = dir.file("seeds.txt");
    test::writeFileBytes(seedsFile, "# seeds of the last two faces\n\n" + std::to_string(seeds[4]) +
                                        "\r\n  " + offFace(seeds[5]) + "   # by position\n");
    const auto mixed = dir.file("mixed.ply");
    const auto report = dir.file("mixed.json");
    run = runCli({"segment", cube.path.string(), "-o", mixed.string(), "--seeds",
                  std::to_string(seeds[0]) + ", " + std::to_string(seeds[1]), "--seed-points",
                  offFace(seeds[2]) + "; " + offFace(seeds[3]), "--seeds-file", seedsFile.string(),
                  "--report", report.string(), "-q"});
    ASSERT_EQ(run.exitCode, 0) << run.err;
    EXPECT_TRUE(test::readFileBytes(byIndex) == test::readFileBytes(mixed)) << "the PLY files differ";

    const nlohmann::json json = readJson(report);
    ASSERT_EQ(json["segments"].size(), 6u);
    const std::vector<std::string> origins = {"--seeds item 1", "--seeds item 2", "--seed-points item 1",
                                              "--seed-points item 2", "seeds.txt:3", "seeds.txt:4"};
    for (std::size_t k = 0; k < 6; ++k) {
        const nlohmann::json& seed = json["segments"][k]["seed"];
        EXPECT_EQ(seed["index"], seeds[k]) << k;
        EXPECT_NE(seed["origin"].get<std::string>().find(origins[k]), std::string::npos)
            << k << ": " << seed["origin"];
        const bool byPosition = k == 2 || k == 3 || k == 5;
        EXPECT_NEAR(seed["snap_distance"].get<double>(), byPosition ? 0.01 : 0.0, 1e-6) << k;
    }

    // Two explicit seeds and two automatic ones: labels 0-1 are the explicit
    // seeds, 2-3 automatic seeds on other points.
    const auto withAuto = dir.file("with_auto.json");
    run = runCli({"segment", cube.path.string(), "-o", dir.file("with_auto.ply").string(), "--seeds",
                  joined({seeds[0], seeds[1]}), "--auto-seeds", "2", "--report", withAuto.string(), "-q"});
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const nlohmann::json autoJson = readJson(withAuto);
    ASSERT_GE(autoJson["segments"].size(), 4u);
    std::set<std::uint32_t> points;
    for (std::size_t k = 0; k < 4; ++k) {
        const nlohmann::json& seed = autoJson["segments"][k]["seed"];
        EXPECT_EQ(seed["origin"] == "automatic", k >= 2) << k << ": " << seed["origin"];
        if (k < 2) {
            EXPECT_EQ(seed["index"], seeds[k]);
        }
        points.insert(seed["index"].get<std::uint32_t>());
    }
    EXPECT_EQ(points.size(), 4u);
}

TEST(CommandSegment, WarnsOfASeedWhoseFrontNeverLeftItsStart)
{
    // A seed on a corner of the cube, with front starts off: its front is
    // in the corner's crease zone from the first step and stalls there.
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 8000);
    Eigen::Vector3f corner = cube.cloud.positions[0];
    for (const Eigen::Vector3f& p : cube.cloud.positions) corner = corner.cwiseMax(p);
    std::uint32_t cornerPoint = 0;
    for (std::uint32_t i = 0; i < cube.cloud.size(); ++i) {
        if ((cube.cloud.positions[i] - corner).norm() < (cube.cloud.positions[cornerPoint] - corner).norm()) {
            cornerPoint = i;
        }
    }
    std::vector<std::uint32_t> seeds = truePartSeeds(cube.cloud);
    const std::string faces = joined(seeds);
    seeds[0] = cornerPoint;
    const std::string list = joined(seeds);
    const auto report = dir.file("parts.json");
    const auto run = runCli({"segment", cube.path.string(), "-o", dir.file("parts.ply").string(), "--seeds",
                             list, "--seed-start-reach", "0", "--report", report.string()});
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const nlohmann::json json = readJson(report);
    ASSERT_EQ(json["segments"][0]["stop_reason"], "stalled");
    EXPECT_FALSE(json["segments"][0]["front_moved"].get<bool>());
    for (std::size_t k = 1; k < seeds.size(); ++k) {
        EXPECT_TRUE(json["segments"][k]["front_moved"].get<bool>()) << k;
    }
    const nlohmann::json& warnings = json["warnings"];
    ASSERT_EQ(warnings.size(), 1u) << warnings.dump();
    const std::string warning = warnings[0];
    EXPECT_EQ(warning.rfind("segment 0 (seed --seeds", 0), 0u) << warning;
    EXPECT_NE(warning.find("point " + std::to_string(cornerPoint) + " "), std::string::npos) << warning;
    EXPECT_NE(warning.find("front starts are off (--seed-start-reach 0)"), std::string::npos) << warning;
    EXPECT_NE(run.err.find("vdb_segment segment: warning: " + warning + "\n"), std::string::npos) << run.err;

    // Seeded on the faces, no front stalls at its start: no warning.
    const auto quietReport = dir.file("faces.json");
    const auto clean = runCli({"segment", cube.path.string(), "-o", dir.file("faces.ply").string(), "--seeds",
                               faces, "--report", quietReport.string()});
    ASSERT_EQ(clean.exitCode, 0) << clean.err;
    EXPECT_TRUE(readJson(quietReport)["warnings"].empty());
    EXPECT_EQ(clean.err.find("warning"), std::string::npos) << clean.err;
}

TEST(CommandSegment, ReportIsConsistentWithThePly)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 8000);
    const auto output = dir.file("parts.ply");
    const auto report = dir.file("parts.json");
    const auto run = runCli({"segment", cube.path.string(), "-o", output.string(), "--auto-seeds", "auto",
                             "--report", report.string(), "--cfl", "0.4", "--max-memory", "4G",
                             "--quiet"});
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const std::vector<std::int32_t> labels = readPointCloud(output).intAttributes.at("label");
    const nlohmann::json json = readJson(report);

    EXPECT_EQ(json["input"], cube.path.string());
    EXPECT_EQ(json["points"], cube.cloud.size());
    EXPECT_EQ(json["working_points"], cube.cloud.size());
    EXPECT_GT(json["voxel_size"].get<double>(), 0.0);
    EXPECT_GT(json["shell_voxels"].get<std::size_t>(), 0u);
    // Automatic seeds find the six faces of the cube.
    ASSERT_EQ(json["segments"].size(), 6u);
    const int totalSteps = json["evolution"]["steps"];
    std::size_t sum = 0, reached = 0;
    for (std::size_t k = 0; k < json["segments"].size(); ++k) {
        const nlohmann::json& segment = json["segments"][k];
        EXPECT_EQ(segment["label"], k);
        const auto points = segment["points"].get<std::size_t>();
        EXPECT_EQ(points, std::size_t(std::count(labels.begin(), labels.end(), std::int32_t(k)))) << k;
        sum += points;
        reached += segment["points_reached_by_front"].get<std::size_t>();
        EXPECT_LE(segment["points_reached_by_front"].get<std::size_t>(), points) << k;

        const nlohmann::json& seed = segment["seed"];
        EXPECT_EQ(seed["origin"], "automatic");
        const auto index = seed["index"].get<std::size_t>();
        ASSERT_LT(index, labels.size());
        EXPECT_EQ(labels[index], std::int32_t(k)) << k;
        for (int axis = 0; axis < 3; ++axis) {
            EXPECT_FLOAT_EQ(seed["position"][axis].get<float>(), cube.cloud.positions[index][axis]) << k;
        }
        // Automatic seeds sit on flats: their fronts start at them.
        const nlohmann::json& start = segment["front_start"];
        EXPECT_EQ(start["index"].get<std::size_t>(), index) << k;
        EXPECT_EQ(start["distance"].get<double>(), 0.0) << k;
        for (int axis = 0; axis < 3; ++axis) {
            EXPECT_FLOAT_EQ(start["position"][axis].get<float>(), cube.cloud.positions[index][axis]) << k;
        }
        EXPECT_GT(segment["steps"].get<int>(), 0) << k;
        EXPECT_LE(segment["steps"].get<int>(), totalSteps) << k;
        const std::string reason = segment["stop_reason"];
        EXPECT_TRUE(reason == "stalled" || reason == "blocked" || reason == "exhausted" ||
                    reason == "no_growth" || reason == "step_limit")
            << reason;
        EXPECT_GT(segment["owned_voxels"].get<std::size_t>(), 0u) << k;
    }
    EXPECT_EQ(sum, cube.cloud.size());
    EXPECT_EQ(json["unlabeled_before_cut"].get<std::size_t>(), cube.cloud.size() - reached);
    EXPECT_EQ(json["unlabeled_after_cut"], 0);
    EXPECT_EQ(json["cut"]["new_segments"], 0);
    // One entry a zone; together they hold every point the fronts left,
    // and the cut gave each zone's first point one of its rim's segments.
    const nlohmann::json& zones = json["cut"]["zone_details"];
    ASSERT_EQ(zones.size(), json["cut"]["zones"].get<std::size_t>());
    std::size_t zonePoints = 0;
    for (const nlohmann::json& zone : zones) {
        zonePoints += zone["points"].get<std::size_t>();
        const std::string resolution = zone["resolution"];
        EXPECT_TRUE(resolution == "single-segment" || resolution == "min-cut" || resolution == "alpha-expansion")
            << resolution;
        EXPECT_EQ(zone["max_flows"].get<int>() > 0, resolution != "single-segment") << resolution;
        EXPECT_TRUE(zone["converged"].get<bool>());
        EXPECT_FALSE(zone["touching_segments"].empty());
        EXPECT_GE(zone["cost"].get<double>(), 0.0);
        const auto first = zone["first_point"].get<std::size_t>();
        ASSERT_LT(first, cube.cloud.size());
        const std::vector<std::int32_t> rim = zone["touching_segments"];
        EXPECT_NE(std::find(rim.begin(), rim.end(), labels[first]), rim.end()) << first;
    }
    EXPECT_EQ(zonePoints, json["unlabeled_before_cut"].get<std::size_t>());
    double stages = 0.0;
    for (const char* stage : {"geometry", "seeds", "grid", "evolution", "cut"}) {
        EXPECT_GE(json["seconds"][stage].get<double>(), 0.0) << stage;
        stages += json["seconds"][stage].get<double>();
    }
    // The command's own clock spans the library's stages, one after the
    // other, between its reading and its writing.
    const double read = json["seconds"]["read"], write = json["seconds"]["write"];
    EXPECT_GT(read, 0.0);
    EXPECT_GT(write, 0.0);
    EXPECT_GE(json["seconds"]["read_to_write"].get<double>(), read + stages + write);
    // The passes of the evolution, and where its band lay.
    const nlohmann::json& evolution = json["evolution"];
    for (const char* pass : {"advection", "band_rebuild", "trim", "claims"}) {
        EXPECT_GT(evolution["pass_seconds"][pass].get<double>(), 0.0) << pass;
    }
    const auto advected = evolution["advected_voxels"].get<std::size_t>();
    const auto outside = evolution["advected_outside"].get<std::size_t>();
    const auto deepInside = evolution["advected_deep_inside"].get<std::size_t>();
    EXPECT_GT(outside, 0u);
    EXPECT_GT(deepInside, 0u);
    EXPECT_LE(outside + deepInside, advected); // Phi > 0 and Phi < -1.5 h are disjoint
    EXPECT_LE(evolution["advected_on_other_fronts"].get<std::size_t>(), advected);
    EXPECT_GT(json["peak_memory_bytes"].get<std::size_t>(), 10u << 20);
    // Every parameter, with the values given.
    const nlohmann::json& parameters = json["parameters"];
    EXPECT_EQ(parameters["vdbseg_cfl"], "0.4");
    EXPECT_EQ(parameters["vdbseg_keep_unlabeled"], "false");
    for (const char* name : {"vdbseg_geometry", "vdbseg_speed_law", "vdbseg_crease_concave_offset",
                             "vdbseg_crease_convex_offset", "vdbseg_measure_dilation",
                             "vdbseg_shell_thickness", "vdbseg_band_half_width", "vdbseg_seed_radius",
                             "vdbseg_reinit_iterations", "vdbseg_stop_speed", "vdbseg_stop_window",
                             "vdbseg_max_steps", "vdbseg_isolated_zones", "vdbseg_working_points",
                             "vdbseg_seed_start_reach", "vdbseg_voxel_rule",
                             "vdbseg_max_memory_bytes", "vdbseg_cut_neighbors"}) {
        EXPECT_TRUE(parameters.contains(name)) << name;
    }
    EXPECT_EQ(parameters["vdbseg_voxel_rule"], "1.5 mean spacings");
    EXPECT_EQ(parameters["vdbseg_max_memory_bytes"], "4294967296");
    const std::string geometry = parameters["vdbseg_geometry"];
    for (const char* part : {"method fit", "8 directions", "adaptive k 40",
                             "input normals kept", "normal signs outward"}) {
        EXPECT_NE(geometry.find(part), std::string::npos) << geometry;
    }
}

TEST(CommandSegment, WorkingPointsSegmentADenseCloudOnASubsetAndLabelEveryPoint)
{
    const test::TempDir dir;
    const auto [cube, seeds, output, report, run] = segmentCube(dir, 12000, {"--working-points", "3000"});
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const PointCloud labelled = readPointCloud(output);
    ASSERT_EQ(labelled.size(), cube.cloud.size());
    const std::vector<std::int32_t>& labels = labelled.intAttributes.at("label");
    for (std::int32_t label : labels) ASSERT_GE(label, 0);
    ASSERT_EQ(labelled.normals.size(), cube.cloud.size());
    const nlohmann::json json = readJson(report);
    EXPECT_EQ(json["points"], cube.cloud.size());
    // The subset's 3000 and the seeds it did not hold already.
    EXPECT_GE(json["working_points"].get<std::size_t>(), 3000u);
    EXPECT_LE(json["working_points"].get<std::size_t>(), 3000u + seeds.size());
    EXPECT_EQ(json["parameters"]["vdbseg_working_points"], "3000");
    EXPECT_GT(json["seconds"]["working_set"].get<double>(), 0.0);
    std::size_t sum = 0;
    ASSERT_EQ(json["segments"].size(), seeds.size());
    for (std::size_t k = 0; k < seeds.size(); ++k) {
        const nlohmann::json& segment = json["segments"][k];
        sum += segment["points"].get<std::size_t>();
        EXPECT_EQ(segment["seed"]["index"].get<std::uint32_t>(), seeds[k]) << k;
    }
    EXPECT_EQ(sum, cube.cloud.size());
    // The cut's zones are of the worked-on points; each names an input
    // point, which the cut gave one of the zone's rim segments.
    std::size_t zonePoints = 0;
    for (const nlohmann::json& zone : json["cut"]["zone_details"]) {
        zonePoints += zone["points"].get<std::size_t>();
        const auto first = zone["first_point"].get<std::size_t>();
        ASSERT_LT(first, cube.cloud.size());
        const std::vector<std::int32_t> rim = zone["touching_segments"];
        EXPECT_NE(std::find(rim.begin(), rim.end(), labels[first]), rim.end()) << first;
    }
    EXPECT_GT(zonePoints, 0u);
    EXPECT_LT(zonePoints, json["working_points"].get<std::size_t>());

    // Left unlabeled, each zone's first point is one the fronts missed.
    const test::TempDir keptDir;
    const auto [kept, keptSeeds, keptOutput, keptReport, keptRun] =
        segmentCube(keptDir, 12000, {"--working-points", "3000", "--keep-unlabeled"});
    ASSERT_EQ(keptRun.exitCode, 0) << keptRun.err;
    const std::vector<std::int32_t> keptLabels = readPointCloud(keptOutput).intAttributes.at("label");
    const nlohmann::json keptZones = readJson(keptReport)["cut"]["zone_details"];
    ASSERT_FALSE(keptZones.empty());
    for (const nlohmann::json& zone : keptZones) {
        EXPECT_EQ(keptLabels[zone["first_point"].get<std::size_t>()], -1) << zone.dump();
    }
    // 0.030 measured: a 3000-point cube segmented directly scores 0.017, and
    // the nearest-member labels place each boundary to within the subset's
    // spacing (twice the cloud's here).
    EXPECT_LE(compareRegions(cube.cloud.intAttributes.at("label"), labels).randIndexError, 0.04);
}

TEST(CommandSegment, KeepUnlabeledLeavesWhatTheFrontsMissed)
{
    const test::TempDir dir;
    const auto [cube, seeds, output, report, run] = segmentCube(dir, 8000, {"--keep-unlabeled"});
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const std::vector<std::int32_t> labels = readPointCloud(output).intAttributes.at("label");
    const nlohmann::json json = readJson(report);
    const auto unlabeled = std::size_t(std::count(labels.begin(), labels.end(), -1));
    // The fronts stop before the cube's edges (half the points on 8000).
    EXPECT_GT(unlabeled, cube.cloud.size() / 10);
    EXPECT_EQ(json["unlabeled_before_cut"], unlabeled);
    EXPECT_EQ(json["unlabeled_after_cut"], unlabeled);
    EXPECT_EQ(json["parameters"]["vdbseg_keep_unlabeled"], "true");
    for (const nlohmann::json& segment : json["segments"]) {
        EXPECT_EQ(segment["points"], segment["points_reached_by_front"]) << segment["label"];
    }
}

TEST(CommandSegment, VdbHoldsTheNamedGridsWithTheirMetadata)
{
    const test::TempDir dir;
    const auto vdb = dir.file("parts.vdb");
    constexpr int kInterval = 20;
    const auto [cube, seeds, output, report, run] =
        segmentCube(dir, 8000, {"--vdb", vdb.string(), "--snapshots", std::to_string(kInterval)});
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const std::vector<std::int32_t> labels = readPointCloud(output).intAttributes.at("label");
    const std::vector<float> curvature = readPointCloud(output).floatAttributes.at("curvature");
    const nlohmann::json json = readJson(report);
    const auto voxelSize = json["voxel_size"].get<float>();
    const int steps = json["evolution"]["steps"];

    openvdb::initialize();
    openvdb::io::File file(vdb.string());
    file.open();
    std::set<std::string> names, snapshotNames;
    for (auto name = file.beginName(); name != file.endName(); ++name) {
        (name.gridName().find("_step") != std::string::npos ? snapshotNames : names).insert(name.gridName());
    }
    std::set<std::string> expected = {"curvature", "speed", "labels", "points"};
    std::set<std::string> expectedSnapshots;
    for (std::size_t k = 0; k < seeds.size(); ++k) {
        expected.insert("phi_" + std::to_string(k));
        expected.insert("front_band_" + std::to_string(k));
        for (int step = kInterval; step <= steps; step += kInterval) {
            char name[64];
            std::snprintf(name, sizeof name, "phi_%zu_step%05d", k, step);
            expectedSnapshots.insert(name);
        }
    }
    EXPECT_EQ(names, expected);
    ASSERT_FALSE(expectedSnapshots.empty()) << steps << " steps";
    EXPECT_EQ(snapshotNames, expectedSnapshots);

    // Every grid: the voxel size, the parameters, the transform.
    const openvdb::MetaMap::Ptr fileMetadata = file.getMetadata();
    EXPECT_EQ(fileMetadata->metaValue<std::string>("vdbseg_speed_law"),
              json["parameters"]["vdbseg_speed_law"].get<std::string>());
    for (const std::string& name : names) {
        const openvdb::GridBase::ConstPtr grid = file.readGridMetadata(name);
        EXPECT_FLOAT_EQ(grid->metaValue<float>("voxel_size"), voxelSize) << name;
        EXPECT_NEAR(grid->voxelSize()[0], voxelSize, 1e-6 * voxelSize) << name;
        EXPECT_EQ(grid->metaValue<std::string>("vdbseg_shell_thickness"), "1") << name;
    }

    const auto curvatureGrid = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("curvature"));
    ASSERT_TRUE(curvatureGrid);
    const auto labelGrid = openvdb::gridPtrCast<openvdb::Int32Grid>(file.readGrid("labels"));
    ASSERT_TRUE(labelGrid);
    const auto labelAccessor = labelGrid->getConstAccessor();
    for (std::size_t k = 0; k < seeds.size(); ++k) {
        // Front k's region holds its seed; no other region does.
        const openvdb::Vec3d seed = toVdb(cube.cloud.positions[seeds[k]]);
        const openvdb::Coord voxel = labelGrid->transform().worldToIndexNodeCentered(seed);
        EXPECT_EQ(labelAccessor.getValue(voxel), std::int32_t(k)) << k;
        for (std::size_t j = 0; j < seeds.size(); ++j) {
            const auto phi =
                openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("phi_" + std::to_string(j)));
            ASSERT_TRUE(phi) << j;
            EXPECT_EQ(phi->getGridClass(), openvdb::GRID_LEVEL_SET) << j;
            const float inside = phi->getConstAccessor().getValue(phi->transform().worldToIndexNodeCentered(seed));
            EXPECT_EQ(inside < 0.f, j == k) << "phi_" << j << " at seed " << k << ": " << inside;
        }
    }

    // The points, with the PLY's labels and curvature (same multisets: the
    // grid orders points by voxel).
    const auto points = openvdb::gridPtrCast<openvdb::points::PointDataGrid>(file.readGrid("points"));
    ASSERT_TRUE(points);
    ASSERT_EQ(openvdb::points::pointCount(points->tree()), cube.cloud.size());
    std::vector<std::int32_t> gridLabels;
    std::vector<float> gridCurvature;
    for (auto leaf = points->tree().cbeginLeaf(); leaf; ++leaf) {
        const openvdb::points::AttributeHandle<std::int32_t> label(leaf->constAttributeArray("label"));
        const openvdb::points::AttributeHandle<float> value(leaf->constAttributeArray("curvature"));
        for (auto index = leaf->beginIndexOn(); index; ++index) {
            gridLabels.push_back(label.get(*index));
            gridCurvature.push_back(value.get(*index));
        }
    }
    std::vector<std::int32_t> plyLabels = labels;
    std::vector<float> plyCurvature = curvature;
    for (auto* values : {&gridLabels, &plyLabels}) std::sort(values->begin(), values->end());
    for (auto* values : {&gridCurvature, &plyCurvature}) std::sort(values->begin(), values->end());
    EXPECT_EQ(gridLabels, plyLabels);
    EXPECT_EQ(gridCurvature, plyCurvature);
    file.close();

    // vdb_print (Debian's libopenvdb-tools) lists the grids by name.
    if (std::system("command -v vdb_print > /dev/null 2>&1") == 0) {
        const std::string listing = dir.file("listing.txt").string();
        ASSERT_EQ(std::system(("vdb_print " + vdb.string() + " > " + listing).c_str()), 0);
        const std::string text = test::readFileBytes(listing);
        for (const std::string& name : expected) {
            EXPECT_NE(text.find(name + " "), std::string::npos) << name << "\n" << text;
        }
        EXPECT_NE(text.find(*expectedSnapshots.begin()), std::string::npos) << text;
    }
}

TEST(CommandSegment, FrontMeshesSurroundTheirSeeds)
{
    const test::TempDir dir;
    const auto meshes = dir.file("fronts");
    const auto [cube, seeds, output, report, run] = segmentCube(dir, 8000, {"--fronts-mesh", meshes.string()});
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const auto voxelSize = readJson(report)["voxel_size"].get<float>();

    std::set<std::string> expected;
    for (std::size_t k = 0; k < seeds.size(); ++k) expected.insert("front_" + std::to_string(k) + ".obj");
    ASSERT_EQ(entriesIn(meshes), expected);
    for (std::size_t k = 0; k < seeds.size(); ++k) {
        const ObjMesh mesh = readObj(meshes / ("front_" + std::to_string(k) + ".obj"));
        ASSERT_GT(mesh.faces.size(), 100u) << k;
        for (const auto& face : mesh.faces) {
            for (long v : face) ASSERT_TRUE(v >= 1 && v <= long(mesh.vertices.size())) << k;
        }
        // The region is a slab of the shell along face k: its surface stays
        // within a few voxels of the cube (edge 2) and passes by the seed.
        float nearest = std::numeric_limits<float>::max();
        for (const Eigen::Vector3f& v : mesh.vertices) {
            ASSERT_LT(v.cwiseAbs().maxCoeff(), 1.f + 6.f * voxelSize) << k;
            nearest = std::min(nearest, (v - cube.cloud.positions[seeds[k]]).norm());
        }
        EXPECT_LT(nearest, 3.f * voxelSize) << k;
    }

    // A second run with fewer fronts into the same folder leaves the
    // meshes of its own fronts only; files not named as ours stay.
    test::writeFileBytes(meshes / "notes.txt", "mine");
    test::writeFileBytes(meshes / "front_007.obj", "mine too");
    const auto again = runCli({"segment", cube.path.string(), "-o", output.string(), "-q", "--seeds",
                               std::to_string(seeds[0]) + "," + std::to_string(seeds[1]), "--fronts-mesh",
                               meshes.string()});
    ASSERT_EQ(again.exitCode, 0) << again.err;
    EXPECT_EQ(entriesIn(meshes), (std::set<std::string>{"front_0.obj", "front_1.obj", "notes.txt", "front_007.obj"}));
}

/// A run expected to fail: its arguments, exit code and a piece of its message.
struct FailingRun
{
    std::vector<std::string> args;
    int exitCode;
    std::string message;
};

/// Runs `segment INPUT` with the arguments of each case and every output
/// the case does not name (PLY, VDB, report, front meshes) into an empty
/// folder OUT: each must fail with its exit code and a one-line message,
/// and leave OUT empty.
void expectFailuresLeaveNoFile(const fs::path& input, const std::vector<FailingRun>& cases)
{
    for (const FailingRun& failing : cases) {
        const test::TempDir out;
        std::vector<std::string> args = {"segment", input.string(), "--quiet"};
        args.insert(args.end(), failing.args.begin(), failing.args.end());
        for (const auto& [option, name] : std::map<std::string, std::string>{
                 {"-o", "parts.ply"}, {"--vdb", "parts.vdb"}, {"--report", "parts.json"},
                 {"--fronts-mesh", "fronts"}}) {
            if (std::find(failing.args.begin(), failing.args.end(), option) != failing.args.end()) continue;
            // --snapshots without --vdb is a case of its own.
            if (option == "--vdb" && failing.message == "--vdb") continue;
            args.insert(args.end(), {option, out.file(name).string()});
        }
        std::string command;
        for (const std::string& arg : failing.args) command += " '" + arg + "'";
        const auto run = runCli(args, 60);
        EXPECT_EQ(run.exitCode, failing.exitCode) << command << "\n" << run.err;
        EXPECT_EQ(lineCount(run.err), 1u) << command << "\n" << run.err;
        EXPECT_NE(run.err.find(failing.message), std::string::npos) << command << "\n" << run.err;
        EXPECT_TRUE(run.out.empty()) << command << "\n" << run.out;
        EXPECT_TRUE(entriesIn(out.path()).empty()) << command;
    }
}

TEST(CommandSegment, InvalidSeedsAreClearErrors)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 2000);
    const auto badFile = dir.file("bad.txt");
    test::writeFileBytes(badFile, "12\n1 2\n");
    const auto nanFile = dir.file("nan.txt");
    test::writeFileBytes(nanFile, "nan 0 1\n");
    const auto emptyFile = dir.file("empty.txt");
    test::writeFileBytes(emptyFile, "# nothing\n\n");
    const auto crFile = dir.file("cr.txt");
    test::writeFileBytes(crFile, "0\r5\r9\r");
    const auto fifo = dir.file("fifo.txt");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    expectFailuresLeaveNoFile(cube.path, {
        {{}, 2, "no seeds"},
        {{"--seeds", "2000"}, 1, "out of range"},
        {{"--seeds", "5,7,5"}, 1, "same point"},
        {{"--seeds", "1,-3"}, 2, "--seeds"},
        {{"--seeds", "1,,2"}, 2, "--seeds"},
        {{"--seeds", "99999999999999999999999"}, 2, "--seeds"},
        {{"--seed-points", "nan 0 0"}, 2, "not finite"},
        {{"--seed-points", "1 0"}, 2, "3 coordinates"},
        {{"--seed-points", "1 0 0; 1 0 0"}, 1, "same point"},
        {{"--seeds", "0", "--seed-points", pointText(cube.cloud.positions[0])}, 1, "same point"},
        {{"--seeds-file", dir.file("missing.txt").string()}, 1, "missing.txt"},
        {{"--seeds-file", badFile.string()}, 1, "bad.txt:2"},
        {{"--seeds-file", nanFile.string()}, 1, "nan.txt:1"},
        {{"--seeds-file", emptyFile.string()}, 1, "empty.txt"},
        {{"--seeds-file", crFile.string()}, 1, "carriage return"},
        {{"--seeds-file", fifo.string()}, 1, "not a regular file"},
        {{"--auto-seeds", "0"}, 2, "--auto-seeds"},
        {{"--auto-seeds", "many"}, 2, "--auto-seeds"},
        {{"--auto-seeds", "100000"}, 2, "automatic seeds"},
    });
}

TEST(CommandSegment, BadInputIsAOneLineErrorAndLeavesNoFile)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 2000);
    const std::string bytes = test::readFileBytes(cube.path);
    const std::string asciiHeader =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n";
    std::string grid, line, nanCloud;
    for (int i = 0; i < 2000; ++i) {
        grid += std::to_string(i % 50) + " " + std::to_string(i / 50) + " 0\n";
        line += std::to_string(0.001 * i) + " 0 0\n";
        nanCloud += i == 100 ? "nan 0 0\n" : std::to_string(i % 50) + " " + std::to_string(i / 50) + " 0\n";
    }
    std::string same;
    for (int i = 0; i < 2000; ++i) same += "1 2 3\n";
    const std::map<std::string, std::string> files = {
        {"truncated.ply", bytes.substr(0, bytes.size() / 2)},
        {"short.ply", asciiHeader + "0 0 0\n1 0\n"},
        {"no_vertices.ply", "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n"
                            "property float y\nproperty float z\nend_header\n"},
        {"zero_bytes.ply", ""},
        {"junk.ply", std::string("garbage\0\1\2", 10)},
        {"huge_count.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n"
                           "property float x\nproperty float y\nproperty float z\nend_header\nabc"},
        {"nan.xyz", nanCloud},
        {"same.xyz", same},
        {"line.xyz", line},
        {"two.xyz", "0 0 0\n1 1 1\n"},
    };
    for (const auto& [name, content] : files) test::writeFileBytes(dir.file(name), content);
    // A cube of edge 2e-5: its voxels would be below what OpenVDB accepts.
    PointCloud tiny = cube.cloud;
    for (Eigen::Vector3f& p : tiny.positions) p *= 1e-5f;
    writePly(tiny, dir.file("tiny.ply"));
    // Squared distances would underflow (1e-30) or overflow (a point at 1e20).
    PointCloud minute = cube.cloud;
    for (Eigen::Vector3f& p : minute.positions) p *= 1e-30f;
    writePly(minute, dir.file("minute.ply"));
    PointCloud outlier = cube.cloud;
    outlier.positions.back() = {1e20f, 0.f, 0.f};
    writePly(outlier, dir.file("outlier.ply"));
    fs::create_directory(dir.file("folder.ply"));

    const std::vector<std::pair<std::string, FailingRun>> cases = {
        {"truncated.ply", {{"--seeds", "0"}, 1, "truncated"}},
        {"short.ply", {{"--seeds", "0"}, 1, "truncated"}},
        {"no_vertices.ply", {{"--seeds", "0"}, 1, "empty"}},
        {"zero_bytes.ply", {{"--seeds", "0"}, 1, "empty"}},
        {"junk.ply", {{"--seeds", "0"}, 1, "junk.ply"}},
        {"huge_count.ply", {{"--seeds", "0"}, 1, "4000000000"}},
        {"nan.xyz", {{"--seeds", "0"}, 1, "point 100"}},
        {"same.xyz", {{"--seeds", "0"}, 1, "duplicates"}},
        {"line.xyz", {{"--seeds", "0"}, 1, "one line"}},
        {"two.xyz", {{"--seeds", "0"}, 2, "k = 40"}},
        {"tiny.ply", {{"--seeds", "0"}, 2, "OpenVDB's smallest"}},
        {"minute.ply", {{"--seeds", "0"}, 1, "span only"}},
        {"outlier.ply", {{"--seeds", "0"}, 1, "point 1999 has a coordinate of magnitude 1e+20"}},
        {"missing.ply", {{"--seeds", "0"}, 1, "missing.ply"}},
        {"folder.ply", {{"--seeds", "0"}, 1, "folder.ply"}},
    };
    for (const auto& [name, failing] : cases) {
        SCOPED_TRACE(name);
        expectFailuresLeaveNoFile(dir.file(name), {failing});
    }
}

TEST(CommandSegment, AbsurdParametersAreUsageErrors)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 2000);
    const std::vector<std::string> seed = {"--seeds", "0"};
    const auto with = [&seed](std::vector<std::string> args) {
        args.insert(args.begin(), seed.begin(), seed.end());
        return args;
    };
    expectFailuresLeaveNoFile(cube.path, {
        {with({"--voxel-size", "-1"}), 2, "--voxel-size"},
        {with({"--voxel-size", "0"}), 2, "--voxel-size"},
        {with({"--voxel-size", "nan"}), 2, "--voxel-size"},
        {with({"--voxel-size", "100"}), 2, "fewer than 8 voxels"},
        // Far below the point spacing (0.05): one island of voxels per point.
        {with({"--voxel-size", "0.001"}), 2, "voxel size"},
        {with({"--voxel-size", "1e-6"}), 2, "voxel size"},
        {with({"--resolution", "3"}), 2, "--resolution"},
        {with({"--working-points", "10"}), 2, "--working-points"},
        {with({"--working-points", "-5"}), 2, "--working-points"},
        {with({"--working-points", "lots"}), 2, "--working-points"},
        {with({"--seed-start-reach", "-1"}), 2, "--seed-start-reach"},
        {with({"--seed-start-reach", "100"}), 2, "--seed-start-reach"},
        {with({"--max-memory", "1K"}), 2, "--max-memory"},
        {with({"--max-memory", "-5"}), 2, "--max-memory"},
        {with({"--max-memory", "4Q"}), 2, "--max-memory"},
        {with({"--threads", "-1"}), 2, "--threads"},
        {with({"--snapshots", "0"}), 2, "--snapshots"},
        {with({"--snapshots", "5"}), 2, "--vdb"},
        {with({"--cfl", "5"}), 2, "--cfl"},
        // Fronts would never stop by speed: every run would go to the step cap.
        {with({"--stop-speed", "0"}), 2, "--stop-speed"},
        {with({"--speed-range", "0.3,0.1"}), 2, "speed"},
        {with({"--speed-curvature", "wiggly"}), 2, "--speed-curvature"},
        {with({"--crease-offsets", "3,0.5"}), 2, "--crease-offsets"},
        {with({"--crease-offsets", "0.1"}), 2, "--crease-offsets"},
        {with({"--bogus"}), 2, "--bogus"},
        {with({"--smooth", "nan"}), 2, "--smooth"},
        {with({"--voxel-size", "0.05", "--resolution", "100"}), 2, "excludes"},
        {with({"--voxel-size", "0.05", "--voxel-factor", "2"}), 2, "excludes"},
        {with({"--max-memory", ""}), 2, "--max-memory"},
        {with({"--max-memory", "0.5"}), 2, "--max-memory"},
        {with({"--vdb", ""}), 2, "empty"},
        // Below float's range it would round to 0, "the default".
        {with({"--voxel-size", "1e-300"}), 2, "--voxel-size"},
    });
}

// An output that cannot be written fails the run before it computes
// anything and leaves none of the other outputs behind.
TEST(CommandSegment, UnwritableOutputLeavesNoOtherFile)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 2000);
    const fs::path missing = dir.file("missing") / "sub";
    test::writeFileBytes(dir.file("a_file"), "");
    expectFailuresLeaveNoFile(cube.path, {
        {{"--seeds", "0", "--vdb", (missing / "parts.vdb").string()}, 1, "parts.vdb"},
        {{"--seeds", "0", "--report", (missing / "report.json").string()}, 1, "report.json"},
        {{"--seeds", "0", "--fronts-mesh", (dir.file("a_file") / "fronts").string()}, 1, "fronts"},
        {{"--seeds", "0", "--fronts-mesh", dir.file("a_file").string()}, 1, "a_file"},
    });
    // A link that names nothing, as the meshes' folder or above it: said so,
    // and the link stays (an undo of the folders made took it away before).
    fs::create_symlink(dir.file("nowhere"), dir.file("dangling"));
    for (const fs::path& meshes : {dir.file("dangling"), dir.file("dangling") / "sub"}) {
        const auto run = runCli({"segment", cube.path.string(), "-o", dir.file("out.ply").string(),
                                 "--seeds", "0", "-q", "--fronts-mesh", meshes.string()});
        EXPECT_EQ(run.exitCode, 1) << run.err;
        EXPECT_NE(run.err.find("dangling: a link to " + dir.file("nowhere").string() + ", which does not exist"),
                  std::string::npos) << run.err;
        EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir.file("dangling"))));
        EXPECT_FALSE(fs::exists(dir.file("out.ply")));
    }
    // An output inside a loop of links: the loop is named, not a missing folder.
    fs::create_symlink(dir.file("loop_b"), dir.file("loop_a"));
    fs::create_symlink(dir.file("loop_a"), dir.file("loop_b"));
    {
        const auto run = runCli({"segment", cube.path.string(), "--seeds", "0", "-q", "-o",
                                 (dir.file("loop_a") / "parts.ply").string()});
        EXPECT_EQ(run.exitCode, 1) << run.err;
        EXPECT_NE(run.err.find("cannot reach the folder " + dir.file("loop_a").string() +
                               " (Too many levels of symbolic links)"),
                  std::string::npos)
            << run.err;
    }
    fs::remove(dir.file("loop_a"));
    fs::remove(dir.file("loop_b"));
    const test::TempDir out;
    auto run = runCli({"segment", cube.path.string(), "-o", (missing / "parts.ply").string(),
                       "--vdb", out.file("parts.vdb").string(), "--seeds", "0", "-q"});
    EXPECT_EQ(run.exitCode, 1) << run.err;
    EXPECT_EQ(lineCount(run.err), 1u) << run.err;
    EXPECT_NE(run.err.find("parts.ply"), std::string::npos) << run.err;
    run = runCli({"segment", cube.path.string(), "-o", out.path().string(), "--seeds", "0", "-q"});
    EXPECT_EQ(run.exitCode, 1) << run.err;
    EXPECT_EQ(lineCount(run.err), 1u) << run.err;
    EXPECT_TRUE(entriesIn(out.path()).empty());
    EXPECT_FALSE(fs::exists(dir.file("missing")));

    // A failure past the checks (a folder where the fourth mesh goes) takes
    // back the outputs written before it.
    fs::create_directories(out.file("fronts") / "front_3.obj");
    run = runCli({"segment", cube.path.string(), "-o", out.file("parts.ply").string(), "--vdb",
                  out.file("parts.vdb").string(), "--fronts-mesh", out.file("fronts").string(),
                  "--seeds", joined(truePartSeeds(cube.cloud)), "-q"});
    EXPECT_EQ(run.exitCode, 1) << run.err;
    EXPECT_EQ(lineCount(run.err), 1u) << run.err;
    EXPECT_NE(run.err.find("front_3.obj"), std::string::npos) << run.err;
    EXPECT_EQ(entriesIn(out.path()), (std::set<std::string>{"fronts", "fronts/front_3.obj"}));
}

// An output that names the input, or another output, through any spelling
// of the path, fails before any work and leaves every file as it was.
TEST(CommandSegment, OutputsMayNotNameAnInputOrEachOther)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 2000);
    const std::string before = test::readFileBytes(cube.path);
    fs::create_symlink(cube.path, dir.file("link.ply"));
    const fs::path seeds = dir.file("seeds.txt");
    test::writeFileBytes(seeds, "0\n");
    const std::string out = dir.file("out.ply").string();
    const std::string dotted = (dir.path() / "." / "out.ply").string();
    const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
        {{"-o", cube.path.string()}, "is the input file"},
        {{"-o", dir.file("link.ply").string()}, "is the input file"},
        {{"-o", (dir.path() / "." / "cube.ply").string()}, "is the input file"},
        {{"-o", seeds.string(), "--seeds-file", seeds.string()}, "is the --seeds-file file"},
        {{"-o", out, "--report", dotted}, "--report"},
        {{"-o", out, "--vdb", dotted}, "--vdb"},
        {{"-o", out, "--fronts-mesh", out}, "--fronts-mesh"},
        {{"-o", out, "--vdb", dir.file("r.json").string(), "--report", dir.file("r.json").string()},
         "is also the --vdb output"},
        // A link to an output not written yet.
        {{"-o", out, "--report", dir.file("to_out.json").string()}, "is also the -o output"},
        // A file the front meshes would replace.
        {{"-o", (dir.path() / "fronts" / "front_0.obj").string(), "--fronts-mesh",
          (dir.path() / "fronts").string()}, "is where --fronts-mesh writes front_0.obj"},
        {{"-o", "/dev/stdout", "--report", "/dev/stdout"}, "is also the -o output"},
    };
    fs::create_symlink(out, dir.file("to_out.json"));
    for (const auto& [outputs, message] : cases) {
        std::vector<std::string> args = {"segment", cube.path.string(), "--seeds", "0", "-q"};
        args.insert(args.end(), outputs.begin(), outputs.end());
        const auto run = runCli(args);
        EXPECT_EQ(run.exitCode, 2) << message << "\n" << run.err;
        EXPECT_EQ(lineCount(run.err), 1u) << run.err;
        EXPECT_NE(run.err.find(message), std::string::npos) << run.err;
        EXPECT_EQ(test::readFileBytes(cube.path), before);
        // (entriesIn() names the link by the file it points to: fs::relative
        // resolves links.)
        EXPECT_EQ(entriesIn(dir.path()), (std::set<std::string>{"cube.ply", "seeds.txt", "to_out.json"}));
        EXPECT_TRUE(fs::is_symlink(dir.file("link.ply")));
    }
}

// A link is written through (the link stays), a FIFO or a device is written
// in place instead of being replaced by a regular file.
TEST(CommandSegment, OutputsGoThroughLinksAndIntoFifosAndDevices)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 2000);
    const std::vector<std::string> run = {"segment", cube.path.string(), "--seeds", "0", "-q", "-o"};
    const auto segmentTo = [&run](const fs::path& output) {
        std::vector<std::string> args = run;
        args.push_back(output.string());
        return runCli(args);
    };
    ASSERT_EQ(segmentTo(dir.file("plain.ply")).exitCode, 0);
    const std::string expected = test::readFileBytes(dir.file("plain.ply"));

    fs::create_symlink("target.ply", dir.file("link.ply")); // dangling until written
    auto result = segmentTo(dir.file("link.ply"));
    EXPECT_EQ(result.exitCode, 0) << result.err;
    EXPECT_TRUE(fs::is_symlink(dir.file("link.ply")));
    EXPECT_EQ(test::readFileBytes(dir.file("target.ply")), expected);

    // Opened for reading before the run and without blocking, so that a
    // run that replaced the FIFO instead fails this test rather than hangs it.
    const fs::path fifo = dir.file("pipe.ply");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    const int readEnd = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
    ASSERT_GE(readEnd, 0);
    std::string piped;
    std::atomic<bool> finished{false};
    std::thread reader([&] {
        char buffer[1 << 16];
        for (;;) {
            const ssize_t count = ::read(readEnd, buffer, sizeof buffer);
            if (count > 0) {
                piped.append(buffer, static_cast<std::size_t>(count));
            } else if (finished) {
                break; // the writer has exited: nothing more will come
            } else {
                std::this_thread::sleep_for(std::chrono::milliseconds(1));
            }
        }
    });
    result = segmentTo(fifo);
    finished = true;
    reader.join();
    ::close(readEnd);
    EXPECT_EQ(result.exitCode, 0) << result.err;
    EXPECT_EQ(fs::status(fifo).type(), fs::file_type::fifo);
    EXPECT_EQ(piped, expected);

    // A device of its own, so that a regression replaces no device of the
    // machine's; creating one takes root.
    const fs::path full = dir.file("full");
    if (::mknod(full.c_str(), S_IFCHR | 0666, makedev(1, 7)) != 0) {
        GTEST_SKIP() << "mknod needs root: the /dev/full case is not run";
    }
    result = segmentTo(full);
    EXPECT_EQ(result.exitCode, 1) << result.err;
    EXPECT_EQ(lineCount(result.err), 1u) << result.err;
    EXPECT_NE(result.err.find("No space left on device"), std::string::npos) << result.err;
    EXPECT_EQ(fs::status(full).type(), fs::file_type::character);

    // A later output that fails leaves the earlier ones as they were: an
    // earlier run's file, a link, and no new file. (A FIFO would be written
    // first, which cannot be undone, and wait for a reader.)
    test::writeFileBytes(dir.file("earlier.ply"), "an earlier run's");
    for (const fs::path& first : {dir.file("earlier.ply"), dir.file("link.ply"), dir.file("new.ply")}) {
        for (const char* option : {"--report", "--vdb"}) {
            std::vector<std::string> args = run;
            args.insert(args.end(), {first.string(), option, full.string()});
            result = runCli(args);
            EXPECT_EQ(result.exitCode, 1) << first << " " << option << "\n" << result.err;
            EXPECT_NE(result.err.find("full: cannot write (No space left on device)"), std::string::npos)
                << result.err;
        }
    }
    EXPECT_EQ(test::readFileBytes(dir.file("earlier.ply")), "an earlier run's");
    EXPECT_TRUE(fs::is_symlink(dir.file("link.ply")));
    EXPECT_EQ(test::readFileBytes(dir.file("target.ply")), expected);
    EXPECT_FALSE(fs::exists(dir.file("new.ply")));
}

// A writer's error keeps its kind through the staged outputs, so that the
// exit code is the one the writer meant: an input property the PLY writer
// cannot carry over is a usage error (2), as in `curvature`.
TEST(CommandSegment, AWritersErrorKeepsItsExitCode)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 2000);
    PlyWriteOptions ascii;
    ascii.encoding = PlyEncoding::Ascii;
    writePly(cube.cloud, cube.path, ascii);
    std::string text = test::readFileBytes(cube.path);
    const std::string declared = "property int label";
    ASSERT_NE(text.find(declared), std::string::npos);
    text.replace(text.find(declared), declared.size(), "property int \x1b[1mlabel");
    test::writeFileBytes(cube.path, text);
    const auto run = runCli({"segment", cube.path.string(), "--seeds", "0", "-q", "-o", dir.file("out.ply").string()});
    EXPECT_EQ(run.exitCode, 2) << run.err;
    EXPECT_EQ(lineCount(run.err), 1u) << run.err;
    EXPECT_NE(run.err.find("not a valid PLY property name"), std::string::npos) << run.err;
    EXPECT_FALSE(fs::exists(dir.file("out.ply")));
    for (const auto& entry : fs::directory_iterator(dir.path())) {
        EXPECT_NE(entry.path().filename().string().rfind(".vdbseg-", 0), 0u) << entry.path();
    }
}

// A stop signal ignored when the tool starts stays ignored (nohup; the
// shell's background jobs ignore SIGINT): the run goes on to its outputs.
TEST(CommandSegment, ASignalIgnoredAtStartStaysIgnored)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 20000);
    const fs::path output = dir.file("parts.ply"), code = dir.file("exit_code"), err = dir.file("err");
    // The signal comes once the run has begun its first stage (its
    // handlers are in place by then), polled from its progress.
    const std::string script = "trap '' HUP; '" + test::cliPath() + "' segment '" + cube.path.string() +
                               "' --seeds 0 -o '" + output.string() + "' 2> '" + err.string() +
                               "' & pid=$!; until grep -q 'spatial sort' '" + err.string() +
                               "'; do sleep 0.01; done; kill -HUP $pid; wait $pid; echo $? > '" +
                               code.string() + "'";
    ASSERT_EQ(std::system(script.c_str()), 0); // /bin/sh -c
    EXPECT_EQ(test::readFileBytes(code), "0\n");
    EXPECT_TRUE(fs::exists(output));
}

// An output into a FIFO waits for its reader, as a shell redirection does;
// a stop ends the wait: exit 130, no output, no temporary left.
TEST(CommandSegment, AStopEndsTheWaitForAFifosReader)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 2000);
    const fs::path fifo = dir.file("report.json");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    test::CliProcess process({"segment", cube.path.string(), "--seeds", "0", "-o",
                              dir.file("parts.ply").string(), "--report", fifo.string()});
    // "boundary cut: ... s" is the last stage before the outputs; the small
    // PLY is written well within the second after it.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (process.errorOutputSoFar().find("boundary cut:") == std::string::npos &&
           std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_NE(process.errorOutputSoFar().find("boundary cut:"), std::string::npos);
    std::this_thread::sleep_for(std::chrono::seconds(1));
    process.sendSignal(SIGINT);
    const auto result = process.wait(30); // killed (137) if the stop went unheard
    EXPECT_EQ(result.exitCode, 130) << result.err;
    EXPECT_NE(result.err.find("interrupted"), std::string::npos) << result.err;
    EXPECT_EQ(lineCount(result.err.substr(result.err.find("vdb_segment segment: interrupted"))), 1u) << result.err;
    EXPECT_FALSE(fs::exists(dir.file("parts.ply")));
    EXPECT_EQ(fs::status(fifo).type(), fs::file_type::fifo);
    const std::string temporaries = ".vdbseg-" + std::to_string(process.pid()) + "-";
    for (const fs::path& folder : {dir.path(), fs::temp_directory_path()}) {
        for (const auto& entry : fs::directory_iterator(folder)) {
            EXPECT_NE(entry.path().filename().string().rfind(temporaries, 0), 0u) << entry.path();
        }
    }
}

// What went into a device cannot be taken back, so a stop while a second
// FIFO waits for its reader says what the first one received.
TEST(CommandSegment, AStopWhileASecondFifoWaitsNamesWhatTheFirstReceived)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 2000);
    const fs::path labels = dir.file("parts.ply"), report = dir.file("report.json");
    ASSERT_EQ(::mkfifo(labels.c_str(), 0600), 0);
    ASSERT_EQ(::mkfifo(report.c_str(), 0600), 0);
    auto received = std::async(std::launch::async, [&] {
        std::ifstream in(labels, std::ios::binary);
        return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    });
    test::CliProcess process({"segment", cube.path.string(), "--seeds", "0", "-o", labels.string(),
                              "--report", report.string()});
    if (received.wait_for(std::chrono::seconds(120)) != std::future_status::ready) {
        ::close(::open(labels.c_str(), O_WRONLY | O_NONBLOCK)); // ends the reader, so the test can end
        FAIL() << "the labels never reached their FIFO: " << process.wait(30).err;
    }
    EXPECT_EQ(received.get().rfind("ply\n", 0), 0u);
    std::this_thread::sleep_for(std::chrono::milliseconds(500)); // the report's wait has begun
    process.sendSignal(SIGINT);
    const auto result = process.wait(30);
    EXPECT_EQ(result.exitCode, 130) << result.err;
    EXPECT_NE(result.err.find("interrupted (" + report.string() +
                              ": stopped while waiting for a reader, after " + labels.string() +
                              " had been written)"),
              std::string::npos)
        << result.err;
}

// A reader that opened the FIFO and does not read: the copy blocks once the
// pipe's buffer is full, and a stop ends it (a write resumed after every
// signal had made the run unstoppable), saying how much the reader got.
TEST(CommandSegment, AStopEndsACopyIntoAReaderThatDoesNotRead)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 4000);
    const fs::path fifo = dir.file("parts.ply");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    // Opened without blocking, so the test never waits for the tool here.
    const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
    ASSERT_GE(reader, 0);
    test::CliProcess process({"segment", cube.path.string(), "--seeds", "0", "-q", "-o", fifo.string()});
    // Until the copy has filled the pipe's buffer and blocks.
    int queued = 0;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while ((::ioctl(reader, FIONREAD, &queued) != 0 || queued < 65536) &&
           std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    EXPECT_GE(queued, 65536);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    process.sendSignal(SIGINT);
    const auto result = process.wait(30); // killed (137) if the stop went unheard
    ::close(reader);
    EXPECT_EQ(result.exitCode, 130) << result.err;
    EXPECT_NE(result.err.find("parts.ply: cannot write (stopped after "), std::string::npos) << result.err;
}

// The temporary's name does not grow with the target's: a name of 250
// bytes, valid on the file system, can be written.
TEST(CommandSegment, LongOutputNamesCanBeWritten)
{
    const test::TempDir dir;
    const Shape cube = writeShape(dir, "cube", 2000);
    const fs::path output = dir.file(std::string(246, 'a') + ".ply");
    const auto run = runCli({"segment", cube.path.string(), "--seeds", "0", "-q", "-o", output.string()});
    EXPECT_EQ(run.exitCode, 0) << run.err;
    EXPECT_TRUE(fs::exists(output));
    EXPECT_EQ(entriesIn(dir.path()), (std::set<std::string>{"cube.ply", output.filename().string()}));
}

/// Starts a segmentation of a cloud big enough to run for several seconds,
/// waits until stderr shows @a stage has ended, sends SIGINT: the run must
/// end within seconds with exit code 130 and leave no file at all.
void expectCleanInterruptAfter(const std::string& stage)
{
    const test::TempDir dir;
    const Shape dumbbell = writeShape(dir, "dumbbell", 50000);
    const test::TempDir out;
    test::CliProcess process({"segment", dumbbell.path.string(), "-o", out.file("parts.ply").string(),
                              "--seeds", joined(truePartSeeds(dumbbell.cloud)), "--vdb", out.file("parts.vdb").string(),
                              "--report", out.file("parts.json").string(), "--fronts-mesh",
                              out.file("fronts").string()});
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (process.errorOutputSoFar().find(stage + ":") == std::string::npos &&
           std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const std::string before = process.errorOutputSoFar();
    ASSERT_NE(before.find(stage + ":"), std::string::npos) << before;
    ASSERT_EQ(before.find("write:"), std::string::npos) << "finished before the interrupt\n" << before;
    process.sendSignal(SIGINT);
    const auto run = process.wait(10);
    EXPECT_EQ(run.exitCode, 130) << run.err;
    EXPECT_NE(run.err.find("interrupted, no output written"), std::string::npos) << run.err;
    EXPECT_TRUE(entriesIn(out.path()).empty());
}

TEST(CommandSegment, InterruptDuringTheGeometryLeavesNoFile)
{
    expectCleanInterruptAfter("spatial sort");
}

TEST(CommandSegment, InterruptDuringTheFrontsLeavesNoFile)
{
    expectCleanInterruptAfter("nearest samples of the voxels");
}

TEST(CommandSegment, HelpDescribesEveryOption)
{
    const auto run = runCli({"segment", "--help"});
    ASSERT_EQ(run.exitCode, 0);
    for (const char* option :
         {"--output", "--seeds", "--seed-points", "--seeds-file", "--auto-seeds", "--vdb", "--snapshots",
          "--fronts-mesh", "--report", "--keep-unlabeled", "--voxel-size", "--max-memory", "--threads",
          "--quiet", "--ascii", "--format", "--skip-non-finite", "--speed-curvature", "--crease-offsets",
          "--working-points", "--seed-start-reach"}) {
        EXPECT_NE(run.out.find(option), std::string::npos) << option;
    }
}

} // namespace
} // namespace vdbseg
