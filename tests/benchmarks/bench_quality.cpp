// bench_quality: segmentation quality on every generated shape against its
// ground truth, with one seed per true part and with automatic seeds, at
// several noise levels, for any choice of speed measure and law. Prints a
// Markdown table (and JSON lines with --json); asserts nothing. The tables
// of docs/segmentation.md and docs/benchmarks.md come from it.
#include "BenchInputs.h"
#include "BenchSupport.h"

#include <vdbseg/Segmentation.h>
#include <vdbseg/SegmentationMetrics.h>
#include <vdbseg/Shapes.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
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
    CreaseOffsets creaseOffsets;
    float smoothing = SegmentationOptions{}.geometry.smoothing.sigma;
    bool pathSpeedCap = FrontOptions{}.pathSpeedCap;
    float stopSpeed = FrontOptions{}.stopSpeed;
    bool featureNormalsForCut = SegmentationOptions{}.featureNormalsForCut;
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
                    SpeedLaw& law = options.fronts.law;
                    law.normalization = parseSpeedNormalization(args.normalization);
                    law.exponent = args.exponent;
                    options.fronts.pathSpeedCap = args.pathSpeedCap;
                    options.fronts.stopSpeed = args.stopSpeed;
                    options.featureNormalsForCut = args.featureNormalsForCut;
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
                            {"smoothing", args.smoothing},
                            {"crease_offsets", {args.creaseOffsets.concave, args.creaseOffsets.convex}},
                            {"path_speed_cap", args.pathSpeedCap},
                            {"stop_speed", args.stopSpeed},
                            {"feature_normals_for_cut", args.featureNormalsForCut},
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
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        const auto value = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
        if (arg == "--shapes") args.shapes = splitList(value());
        else if (arg == "--measures") args.measures = splitList(value());
        else if (arg == "--noises") args.noises = splitList(value());
        else if (arg == "--seeds") args.seedModes = splitList(value());
        else if (arg == "--points") args.points = std::stoull(value());
        else if (arg == "--sample-seed") args.sampleSeed = std::stoull(value());
        else if (arg == "--normalization") args.normalization = value();
        else if (arg == "--range") {
            args.range.clear();
            for (const std::string& v : splitList(value())) args.range.push_back(std::stof(v));
        } else if (arg == "--exponent") args.exponent = std::stof(value());
        else if (arg == "--dilation") args.dilation = std::stof(value());
        else if (arg == "--smooth") args.smoothing = std::stof(value());
        else if (arg == "--crease-offsets") {
            const std::vector<std::string> offsets = splitList(value());
            if (offsets.size() != 2) {
                std::fprintf(stderr, "bench_quality: --crease-offsets takes CONCAVE,CONVEX\n");
                return 2;
            }
            args.creaseOffsets = {std::stof(offsets[0]), std::stof(offsets[1])};
        }
        else if (arg == "--no-path-cap") args.pathSpeedCap = false;
        else if (arg == "--stop-speed") args.stopSpeed = std::stof(value());
        else if (arg == "--geometry-normals-for-cut") args.featureNormalsForCut = false;
        else if (arg == "--json") args.json = value();
        else {
            const bool help = arg == "--help" || arg == "-h";
            std::fprintf(help ? stdout : stderr,
                         "usage: bench_quality [--shapes a,b] [--measures a,b] [--noises 0,0.002] "
                         "[--seeds truth,auto] [--points N] [--sample-seed S] [--normalization "
                         "fixed|global|band] [--range LOW,HIGH] [--exponent P] [--dilation D] "
                         "[--crease-offsets CONCAVE,CONVEX] [--smooth SIGMA] "
                         "[--no-path-cap] [--stop-speed S] [--geometry-normals-for-cut] [--json OUT]\n");
            return help ? 0 : 2;
        }
    }
    openvdb::initialize();
    try {
        run(args);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_quality: %s\n", e.what());
        return 1;
    }
    return 0;
}
