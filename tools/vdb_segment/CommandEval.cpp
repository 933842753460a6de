// vdb_segment eval: the Princeton benchmark's measures of a segmentation
// against a ground truth, as JSON.
#include "Commands.h"

#include <vdbseg/AtomicFile.h>
#include <vdbseg/Error.h>
#include <vdbseg/NeighborIndex.h>
#include <vdbseg/PointCloud.h>
#include <vdbseg/ReadPointCloud.h>
#include <vdbseg/SegmentationMetrics.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

namespace vdbseg::cli {

namespace {

struct EvalOptions
{
    std::string truthPath;
    std::string resultPath;
    std::string truthProperty = "label";
    std::string resultProperty = "label";
    std::string outputPath;
    int neighbors = 10;
    RunOptions run;
};

/// The integer property @a name of @a cloud, checked to hold labels.
const std::vector<std::int32_t>& labelProperty(const PointCloud& cloud, const std::string& path,
                                               const std::string& name)
{
    const auto found = cloud.intAttributes.find(name);
    if (found == cloud.intAttributes.end()) {
        if (cloud.floatAttributes.count(name) != 0) {
            throw InputError(path + ": property '" + name +
                             "' holds real numbers, labels must be an integer property");
        }
        std::string known;
        for (const auto& [other, values] : cloud.intAttributes) {
            known += (known.empty() ? "" : ", ") + other;
        }
        throw InputError(path + ": no property '" + name + "' (integer properties: " +
                         (known.empty() ? "none" : known) + ")");
    }
    validateLabels(found->second, path + ": property '" + name + "'");
    return found->second;
}

/// Points are matched by index, so both files must list the same points in
/// the same order; a tolerance absorbs a round trip through another tool
/// (double to float, ASCII with few digits).
void checkSamePoints(const PointCloud& truth, const PointCloud& result,
                     const EvalOptions& options)
{
    if (truth.size() != result.size()) {
        throw InputError(options.resultPath + " has " + std::to_string(result.size()) +
                         " points, " + options.truthPath + " has " +
                         std::to_string(truth.size()) + " (eval matches points by index)");
    }
    const float tolerance = 1e-4f * std::max(computeBounds(truth).diagonal(), 1e-30f);
    for (std::size_t i = 0; i < truth.size(); ++i) {
        if ((truth.positions[i] - result.positions[i]).norm() > tolerance) {
            throw InputError(options.resultPath + ": point " + std::to_string(i) +
                             " is not at the position of point " + std::to_string(i) + " of " +
                             options.truthPath +
                             " (eval matches points by index: list the same points in the "
                             "same order)");
        }
    }
}

nlohmann::ordered_json metricsToJson(const SegmentationMetrics& metrics,
                                     const EvalOptions& options)
{
    const RegionMeasures& regions = metrics.regions;
    const CutDiscrepancy& cut = metrics.cut;
    const double n = static_cast<double>(regions.pointCount);
    // Insertion order: the inputs, then the measures as the benchmark lists them.
    nlohmann::ordered_json json;
    json["truth"] = options.truthPath;
    json["result"] = options.resultPath;
    json["truth_property"] = options.truthProperty;
    json["result_property"] = options.resultProperty;
    json["points"] = regions.pointCount;
    json["truth_segments"] = regions.truthSegmentCount;
    json["result_segments"] = regions.resultSegmentCount;
    json["unlabeled_fraction"] = static_cast<double>(regions.resultUnlabeledCount) / n;
    json["truth_unlabeled_fraction"] = static_cast<double>(regions.truthUnlabeledCount) / n;
    json["rand_index_error"] = regions.randIndexError;
    json["gce"] = regions.globalConsistencyError;
    json["lce"] = regions.localConsistencyError;
    json["hamming"] = regions.hammingDistance;
    json["hamming_rm"] = regions.hammingMissingRate;
    json["hamming_rf"] = regions.hammingFalseAlarmRate;
    json["cut_discrepancy"] =
        cut.defined() ? nlohmann::ordered_json(cut.value) : nlohmann::ordered_json(); // null
    json["cut_result_to_truth"] = cut.resultToTruth;
    json["cut_truth_to_result"] = cut.truthToResult;
    json["mean_radius"] = cut.meanRadius;
    json["truth_boundary_points"] = cut.truthBoundaryCount;
    json["result_boundary_points"] = cut.resultBoundaryCount;
    json["cut_euclidean_fallback_points"] = cut.euclideanFallbackCount;
    json["neighbors"] = options.neighbors;
    return json;
}

void runEval(const EvalOptions& options)
{
    if (!options.outputPath.empty()) {
        checkDistinctPaths({{"--truth", options.truthPath}, {"--result", options.resultPath}},
                           {{"-o", options.outputPath}});
        checkWritableOutput(options.outputPath);
    }
    const auto threadLimit = limitThreads(options.run.threads);
    ConsoleInterrupter interrupter(options.run.quiet);

    const PointCloud truth = readPointCloud(options.truthPath, {}, nullptr, &interrupter);
    const PointCloud result = readPointCloud(options.resultPath, {}, nullptr, &interrupter);
    validatePointCloud(truth, options.truthPath);
    validatePointCloud(result, options.resultPath);
    checkSamePoints(truth, result, options);
    const auto& truthLabels = labelProperty(truth, options.truthPath, options.truthProperty);
    const auto& resultLabels = labelProperty(result, options.resultPath, options.resultProperty);

    const NeighborIndex index(truth.positions);
    const NeighborGraph graph = computeKNearestGraph(
        index, truth.positions, static_cast<std::size_t>(options.neighbors), &interrupter);
    const SegmentationMetrics metrics = computeSegmentationMetrics(
        truthLabels, resultLabels, truth.positions, graph, &interrupter);

    const std::string text = metricsToJson(metrics, options).dump(2) + "\n";
    if (!options.outputPath.empty()) {
        writeBytesAtomically(options.outputPath, text);
    }
    std::cout << text << std::flush;
}

} // namespace

Command addEvalCommand(CLI::App& tool)
{
    auto options = std::make_shared<EvalOptions>();
    CLI::App* command = tool.add_subcommand(
        "eval",
        "Compare a segmentation with a ground truth of the same points (matched by index) and "
        "print the Princeton Segmentation Benchmark's measures as JSON: rand_index_error, gce, "
        "lce, hamming (hamming_rm, hamming_rf), cut_discrepancy, segment counts and the "
        "unlabeled fraction. Label -1 means unlabeled. See docs/evaluation.md.");
    command->add_option("--truth", options->truthPath,
                        "Ground-truth point cloud with an integer label per point")
        ->required();
    command->add_option("--result", options->resultPath,
                        "Segmented point cloud: the same points in the same order")
        ->required();
    command->add_option("--truth-prop", options->truthProperty,
                        "Integer property holding the ground-truth labels")
        ->capture_default_str();
    command->add_option("--result-prop", options->resultProperty,
                        "Integer property holding the result labels")
        ->capture_default_str();
    command->add_option("-o,--output", options->outputPath,
                        "Also write the JSON to this file (replaced atomically)")
        ->check(nonEmptyPath());
    command->add_option("--neighbors", options->neighbors,
                        "Neighbours per point of the graph that defines boundary points and "
                        "carries the cut-discrepancy distances")
        ->capture_default_str()
        ->check(CLI::Range(1, 100));
    addRunOptions(*command, options->run);
    return {command, [options] { runEval(*options); }};
}

} // namespace vdbseg::cli
