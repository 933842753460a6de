// bench_segmentation: the whole segment pipeline, stage by stage, from reading
// a PLY file to writing the labelled one, on generated shapes and on real
// scans, with 1 and 2 threads; beside the level-set evolution, the time of
// the fast-marching oracle on the same speed field. Each run is in this
// process under its own thread limit (runWithThreads()). Prints a Markdown table
// (and JSON lines with --json); asserts nothing. `make bench` runs it and
// docs/benchmarks.md shows its figures.
#include "BenchArguments.h"
#include "BenchInputs.h"
#include "BenchSupport.h"
#include "StageTimes.h"

#include <vdbseg/EikonalOracle.h>
#include <vdbseg/ReadPointCloud.h>
#include <vdbseg/Segmentation.h>
#include <vdbseg/SegmentationMetrics.h>
#include <vdbseg/Shapes.h>
#include <vdbseg/WritePointCloud.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace {

using namespace vdbseg;
using namespace vdbseg::bench;
namespace fs = std::filesystem;

struct Case
{
    std::string name;
    std::string kind;      ///< "generated" or "scan"
    std::string seedMode;  ///< "truth" (one per true part), "file" or "auto"
    fs::path file;         ///< input PLY
    SeedSpec seeds;
    bool hasTruth = false;
};

struct Arguments
{
    std::vector<std::size_t> sizes{50'000, 1'000'000};
    std::vector<int> threads{1, 2};
    std::string shape = "creature";
    std::vector<std::string> scanArguments; ///< empty: defaultScans(); "none": no scan
    std::string json;  ///< JSON lines output, or empty
    bool oracle = true;
    VoxelSizeOptions voxelSize; ///< the grid of every case
    std::size_t workingPoints = SegmentationOptions{}.workingPoints;
};

/// Seconds of the fast-marching oracle on the run's own shell and speed.
double timeOracle(const SegmentationResult& result, const PointCloud& cloud)
{
    if (!result.speedField) return 0.0;
    const openvdb::MaskGrid::Ptr shell = openvdb::MaskGrid::create(std::make_shared<openvdb::MaskTree>(
        result.curvatureField->tree(), false, openvdb::TopologyCopy()));
    shell->setTransform(result.curvatureField->transform().copy());
    std::vector<Eigen::Vector3f> seeds;
    for (const Seed& seed : result.seeds) seeds.push_back(cloud.positions[seed.point]);
    const auto start = Clock::now();
    computeArrivalTimes(*shell, *result.speedField, seeds, ArrivalTimeOptions{});
    return secondsSince(start);
}

std::string joinPath(const OperationClock::Path& path)
{
    std::string joined;
    for (const std::string& name : path) joined += (joined.empty() ? "" : " > ") + name;
    return joined;
}

void runCase(const Case& c, int threads, const Arguments& args, const fs::path& scratch)
{
    runWithThreads(threads, [&] {
        const auto start = Clock::now();
        const PointCloud cloud = readPointCloud(c.file);
        const double read = secondsSince(start);
        OperationClock clock;
        SegmentationOptions options;
        options.voxelSize = args.voxelSize;
        options.workingPoints = args.workingPoints;
        const SegmentationResult result = segmentPointCloud(cloud, c.seeds, options, &clock);
        const auto writeStart = Clock::now();
        PointCloud labelled = cloud;
        labelled.intAttributes["label"] = result.labels;
        labelled.floatAttributes["curvature"] = result.speedCurvature;
        writePly(labelled, scratch / ("out_" + std::to_string(threads) + ".ply"));
        const double write = secondsSince(writeStart);
        const double total = secondsSince(start);
        const double peak = statusMegabytes("VmHWM");

        const double oracle = args.oracle ? timeOracle(result, cloud) : 0.0;
        const StageSeconds& s = result.seconds;
        const GeometrySubStages geometry = GeometrySubStages::from(clock);
        const double geometryRest = s.geometry - geometry.total();
        const double other = total - read - s.total() - write;
        const double updates = static_cast<double>(result.frontStatistics.advectedVoxels);
        const std::size_t workingPoints = result.workingPointCount();
        const double unlabeled = double(result.cutStatistics.unlabeledBefore) / double(cloud.size());
        const std::size_t segments =
            std::set<std::int32_t>(result.labels.begin(), result.labels.end()).size() -
            std::size_t(std::count(result.labels.begin(), result.labels.end(), kUnlabeled) > 0);
        nlohmann::ordered_json error = nullptr;
        if (c.hasTruth) error = compareRegions(cloud.intAttributes.at("label"), result.labels).randIndexError;

        std::printf("| %s | %zu | %d | %zu | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | "
                    "%.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.0f | %zu | %.0f | %.2f | %.3f | %.2f | %.3f |\n",
                    c.name.c_str(), cloud.size(), threads, result.seeds.size(), read,
                    geometry.neighbours, geometry.normals, geometry.curvature, geometry.smoothing,
                    geometryRest, s.seeds, s.grid, s.evolution, s.cut, s.workingSet, write, other,
                    total, peak, workingPoints,
                    cloud.size() / total / 1e3, updates / s.evolution / 1e6, oracle,
                    oracle > 0 ? s.evolution / oracle : 0.0, unlabeled);
        if (args.json.empty()) return;
        nlohmann::ordered_json operations;
        for (const auto& [path, seconds] : clock.selfSeconds()) operations[joinPath(path)] = seconds;
        const nlohmann::ordered_json row{
            {"case", c.name}, {"kind", c.kind}, {"input", c.file.filename().string()},
            {"points", cloud.size()}, {"working_points", workingPoints}, {"threads", threads},
            {"seed_mode", c.seedMode},
            {"seeds", result.seeds.size()}, {"segments", segments}, {"voxel_size", result.voxelSize},
            {"shell_voxels", result.shellVoxels}, {"steps", result.frontStatistics.steps},
            {"advected_voxels", updates},
            {"advected_outside", result.frontStatistics.outsideVoxels},
            {"advected_deep_inside", result.frontStatistics.deepInsideVoxels},
            {"advected_on_other_fronts", result.frontStatistics.otherFrontVoxels},
            {"evolution_pass_seconds",
             {{"advection", result.frontStatistics.advectionSeconds},
              {"band_rebuild", result.frontStatistics.bandRebuildSeconds},
              {"trim", result.frontStatistics.trimSeconds},
              {"claims", result.frontStatistics.claimSeconds}}},
            {"seconds",
             {{"read", read}, {"neighbours", geometry.neighbours}, {"normals", geometry.normals},
              {"curvature", geometry.curvature}, {"smoothing", geometry.smoothing},
              {"geometry_rest", geometryRest}, {"geometry", s.geometry}, {"seeds", s.seeds},
              {"grid", s.grid}, {"evolution", s.evolution}, {"cut", s.cut},
              {"working_set", s.workingSet}, {"write", write},
              {"other", other}, {"total", total}, {"oracle", oracle}}},
            {"peak_mb", peak},
            {"points_per_second", cloud.size() / total},
            {"voxel_updates_per_second", s.evolution > 0 ? updates / s.evolution : 0.0},
            {"unlabeled_before_cut", unlabeled},
            {"rand_index_error", error},
            {"operations", operations}};
        std::ofstream(args.json, std::ios::app) << row.dump() << '\n';
    });
}

std::vector<Case> makeCases(const Arguments& args, const fs::path& scratch)
{
    std::vector<Case> cases;
    for (std::size_t n : args.sizes) {
        ShapeOptions options;
        options.pointCount = n;
        const PointCloud shape = generateShape(args.shape, options);
        Case c;
        c.name = args.shape + " " + std::to_string(n / 1000) + "k";
        // A run on another working set than the default's is another case.
        if (args.workingPoints != SegmentationOptions{}.workingPoints) {
            c.name += args.workingPoints == 0
                          ? ", every point"
                          : ", " + std::to_string(args.workingPoints / 1000) + "k working points";
        }
        c.kind = "generated";
        c.seedMode = "truth";
        c.file = scratch / (args.shape + "_" + std::to_string(n) + ".ply");
        writePly(shape, c.file);
        c.seeds.explicitSeeds = seedsFromLabels(shape.positions, shape.intAttributes.at("label"));
        c.hasTruth = true;
        cases.push_back(c);
    }
    const std::vector<ScanInput> scans = resolveScans(args.scanArguments, VDBSEG_SHARED_DATA_DIR,
                                                      VDBSEG_BENCH_SOURCE_DIR "/bunny_seeds.txt");
    for (const ScanInput& scan : scans) {
        Case c;
        c.name = scan.name();
        c.kind = "scan";
        c.seedMode = scan.seedMode();
        c.file = scan.file;
        c.seeds = scan.seeds();
        cases.push_back(c);
    }
    return cases;
}

} // namespace

int main(int argc, char** argv)
{
    Arguments args;
    CLI::App app{"The whole segment pipeline stage by stage, from reading to writing, on a generated "
                 "shape (one seed per true part) and on real scans, with each thread count; prints a "
                 "Markdown table and asserts nothing (docs/benchmarks.md)"};
    app.add_option("--sizes", args.sizes, "Points of the generated shape, comma-separated; 0: none")
        ->delimiter(',');
    app.add_option("--threads", args.threads, "Thread counts, comma-separated")
        ->delimiter(',')
        ->check(CLI::Range(1, 1024));
    app.add_option("--shape", args.shape, "Generated shape (vdb_segment generate --list)");
    app.add_option("--scan", args.scanArguments,
                   "FILE, FILE:SEEDS (a seeds file) or FILE:auto, repeatable; 'none': no scan; "
                   "default: the scans of ../shared/data (or $VDBSEG_DATA_DIR) that are present");
    app.add_option("--json", args.json, "Also append one JSON line per run to this file");
    app.add_flag("!--no-oracle", args.oracle, "Do not time the fast-marching oracle");
    app.add_option("--voxel-size", args.voxelSize.voxelSize, "Voxel size of every case, world units")
        ->check(CLI::PositiveNumber);
    app.add_option("--working-points", args.workingPoints,
                   "Segment clouds of more points on a random subset of this many (0: every point)");
    app.add_option("--voxel-factor", args.voxelSize.spacingFactor,
                   "Voxel size in mean point spacings (when --voxel-size is not given)")
        ->check(CLI::PositiveNumber);
    if (const std::optional<int> exitCode = parseArguments(app, argc, argv)) return *exitCode;
    args.sizes.erase(std::remove(args.sizes.begin(), args.sizes.end(), 0), args.sizes.end());
    openvdb::initialize();
    const fs::path scratch = fs::temp_directory_path() / ("vdbseg-bench-" + std::to_string(::getpid()));
    fs::create_directories(scratch);
    try {
        const std::vector<Case> cases = makeCases(args, scratch);
        std::printf("| case | points | threads | seeds | read s | neighbours s | normals s | "
                    "curvature s | smoothing s | geometry rest s | seeds s | grid s | evolution s | "
                    "cut s | working set s | write s | other s | total s | peak MB | working points | "
                    "k points/s | M updates/s | oracle s | evolution/oracle | unlabeled before cut |\n"
                    "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
                    "---|---|---|---|\n");
        for (const Case& c : cases) {
            for (int threads : args.threads) runCase(c, threads, args, scratch);
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_segmentation: %s\n", e.what());
        fs::remove_all(scratch);
        return 1;
    }
    fs::remove_all(scratch);
    return 0;
}
