// bench_quality: segmentation quality on every generated shape against its
// ground truth, with one seed per true part and with automatic seeds, at
// several noise levels, for any choice of speed measure and law. Prints a
// Markdown table (and JSON lines with --json); asserts nothing. The tables
// of docs/segmentation.md and docs/benchmarks.md come from it.
#include "BenchArguments.h"
#include "BenchInputs.h"
#include "BenchSupport.h"

#include <vdbseg/Segmentation.h>
#include <vdbseg/SegmentationMetrics.h>
#include <vdbseg/Shapes.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace {

using namespace vdbseg;
using namespace vdbseg::bench;

struct Arguments
{
    std::vector<std::string> shapes{"cube", "cylinder", "dumbbell", "bracket", "creature"};
    std::vector<std::string> measures{curvatureMeasureName(SegmentationOptions{}.speedCurvature)};
    std::vector<std::string> noises{"0", "0.0005", "0.002"};
    std::vector<std::string> seedModes{"truth", "auto"};
    std::size_t points = 50'000;
    std::uint64_t sampleSeed = 1;
    std::string normalization = speedNormalizationName(SpeedLaw{}.normalization);
    std::vector<float> range;  ///< empty: the law's defaults
    float exponent = SpeedLaw{}.exponent;
    float dilation = SegmentationOptions{}.measureDilation;
    float seedStartReach = SegmentationOptions{}.seedStartReach;
    CreaseOffsets creaseOffsets;
    float smoothing = SegmentationOptions{}.geometry.smoothing.sigma;
    bool pathSpeedCap = FrontOptions{}.pathSpeedCap;
    float stopSpeed = FrontOptions{}.stopSpeed;
    float cfl = FrontOptions{}.cfl;
    bool featureNormalsForCut = SegmentationOptions{}.featureNormalsForCut;
    float voxelFactor = VoxelSizeOptions{}.spacingFactor;
    std::size_t workingPoints = SegmentationOptions{}.workingPoints;
    std::size_t cutNeighbors = BoundaryCutOptions{}.neighbors;
    std::string json;
};

void run(const Arguments& args)
{
    std::printf("| shape | noise | seeds | measure | law | RI error | GCE | Hamming | unlabeled by fronts | "
                "RI error of fronts alone | segments | seconds |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const std::string& shapeName : args.shapes) {
        for (const std::string& noise : args.noises) {
            ShapeOptions shapeOptions;
            shapeOptions.pointCount = args.points;
            shapeOptions.noise = std::stod(noise);
            shapeOptions.seed = args.sampleSeed;
            const PointCloud shape = generateShape(shapeName, shapeOptions);
            const std::vector<std::int32_t>& truth = shape.intAttributes.at("label");
            for (const std::string& seedMode : args.seedModes) {
                SeedSpec seeds;
                if (seedMode == "truth") seeds.explicitSeeds = seedsFromLabels(shape.positions, truth);
                else seeds.automatic = parseAutoSeeds("auto");
                for (const std::string& measure : args.measures) {
                    SegmentationOptions options;
                    options.speedCurvature = parseCurvatureMeasure(measure);
                    options.geometry.smoothing.sigma = args.smoothing;
                    options.creaseOffsets = args.creaseOffsets;
                    options.measureDilation = args.dilation;
                    options.seedStartReach = args.seedStartReach;
                    SpeedLaw& law = options.fronts.law;
                    law.normalization = parseSpeedNormalization(args.normalization);
                    law.exponent = args.exponent;
                    options.fronts.pathSpeedCap = args.pathSpeedCap;
                    options.fronts.stopSpeed = args.stopSpeed;
                    options.fronts.cfl = args.cfl;
                    options.featureNormalsForCut = args.featureNormalsForCut;
                    options.voxelSize.spacingFactor = args.voxelFactor;
                    options.cut.neighbors = args.cutNeighbors;
                    options.workingPoints = args.workingPoints;
                    if (args.range.size() == 2) {
                        (law.normalization == SpeedNormalization::Global ? law.lowPercentile : law.lowValue) = args.range[0];
                        (law.normalization == SpeedNormalization::Global ? law.highPercentile : law.highValue) = args.range[1];
                    }
                    const auto start = Clock::now();
                    const SegmentationResult result = segmentPointCloud(shape, seeds, options);
                    const double seconds = secondsSince(start);
                    const RegionMeasures final = compareRegions(truth, result.labels);
                    const RegionMeasures fronts = compareRegions(truth, result.frontLabels);
                    const double unlabeled =
                        double(result.cutStatistics.unlabeledBefore) / double(shape.size());
                    const std::string lawName = args.normalization + " p" + std::to_string(args.exponent).substr(0, 3);
                    std::printf("| %s | %s | %s | %s | %s | %.4f | %.4f | %.4f | %.3f | %.4f | %zu | %.2f |\n",
                                shapeName.c_str(), noise.c_str(), seedMode.c_str(), measure.c_str(),
                                lawName.c_str(), final.randIndexError, final.globalConsistencyError,
                                final.hammingDistance, unlabeled, fronts.randIndexError,
                                final.resultSegmentCount, seconds);
                    std::fflush(stdout);
                    if (!args.json.empty()) {
                        nlohmann::ordered_json row{
                            {"shape", shapeName}, {"points", shape.size()}, {"noise", std::stod(noise)},
                            {"seeds", seedMode}, {"measure", measure}, {"normalization", args.normalization},
                            {"exponent", args.exponent}, {"dilation", args.dilation},
                            {"seed_start_reach", args.seedStartReach},
                            {"smoothing", args.smoothing},
                            {"crease_offsets", {args.creaseOffsets.concave, args.creaseOffsets.convex}},
                            {"path_speed_cap", args.pathSpeedCap},
                            {"stop_speed", args.stopSpeed},
                            {"cfl", args.cfl},
                            {"feature_normals_for_cut", args.featureNormalsForCut},
                            {"voxel_factor", args.voxelFactor}, {"voxel_size", result.voxelSize},
                            {"working_points", result.workingPointCount()},
                            {"shell_voxels", result.shellVoxels},
                            {"evolution_seconds", result.seconds.evolution},
                            {"cut_neighbors", args.cutNeighbors},
                            {"cut_seconds", result.seconds.cut},
                            {"rand_index_error", final.randIndexError},
                            {"gce", final.globalConsistencyError}, {"lce", final.localConsistencyError},
                            {"hamming", final.hammingDistance}, {"unlabeled_before_cut", unlabeled},
                            {"fronts_rand_index_error", fronts.randIndexError},
                            {"segments", final.resultSegmentCount}, {"true_segments", final.truthSegmentCount},
                            {"seconds", seconds}};
                        std::ofstream(args.json, std::ios::app) << row.dump() << '\n';
                    }
                }
            }
        }
    }
}

} // namespace

int main(int argc, char** argv)
{
    Arguments args;
    CLI::App app{"Segmentation quality on the generated shapes against their ground truth, one "
                 "seed per true part and automatic seeds, at several noise levels; prints a "
                 "Markdown table and asserts nothing (docs/segmentation.md)"};
    app.add_option("--shapes", args.shapes, "Shapes, comma-separated")->delimiter(',');
    app.add_option("--measures", args.measures, "Speed measures, comma-separated")->delimiter(',');
    app.add_option("--noises", args.noises, "Noise levels (fractions of the diagonal)")->delimiter(',');
    app.add_option("--seeds", args.seedModes, "Seed modes: truth (one per true part), auto")
        ->delimiter(',')
        ->check(CLI::IsMember({"truth", "auto"}));
    app.add_option("--points", args.points, "Points per cloud")->check(CLI::PositiveNumber);
    app.add_option("--sample-seed", args.sampleSeed, "Sampling seed of the shapes");
    app.add_option("--normalization", args.normalization, "Speed normalization")
        ->check(CLI::IsMember({"fixed", "global", "band"}));
    app.add_option("--range", args.range, "m,M of the speed law")->delimiter(',')->expected(2);
    app.add_option("--exponent", args.exponent, "Exponent of the speed law");
    app.add_option("--dilation", args.dilation, "Measure dilation, neighbourhood radii R");
    app.add_option("--seed-start-reach", args.seedStartReach,
                   "How far a seed in a crease zone moves its front's start, radii R (0: not)");
    app.add_option("--smooth", args.smoothing, "Curvature smoothing sigma, mean spacings");
    std::vector<float> creaseOffsets;
    app.add_option("--crease-offsets", creaseOffsets, "CONCAVE,CONVEX offsets of the crease measure")
        ->delimiter(',')
        ->expected(2);
    app.add_flag("!--no-path-cap", args.pathSpeedCap, "Fronts without the path speed cap");
    app.add_option("--stop-speed", args.stopSpeed, "Front stop speed, fraction of F_A");
    app.add_option("--cfl", args.cfl, "Largest move of a front per step, voxels")->check(CLI::Range(0.01, 0.9));
    app.add_flag("!--geometry-normals-for-cut", args.featureNormalsForCut,
                 "Cut with the geometry stage's normals instead of the feature normals");
    app.add_option("--voxel-factor", args.voxelFactor, "Voxel size in mean point spacings")
        ->check(CLI::PositiveNumber);
    app.add_option("--working-points", args.workingPoints,
                   "Segment clouds of more points on a random subset of this many (0: every point)");
    app.add_option("--cut-neighbors", args.cutNeighbors, "Nearest neighbours in the cut's graph (0: all)");
    app.add_option("--json", args.json, "Also append one JSON line per run to this file");
    if (const std::optional<int> exitCode = parseArguments(app, argc, argv)) return *exitCode;
    if (creaseOffsets.size() == 2) args.creaseOffsets = {creaseOffsets[0], creaseOffsets[1]};
    openvdb::initialize();
    try {
        run(args);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_quality: %s\n", e.what());
        return 1;
    }
    return 0;
}
