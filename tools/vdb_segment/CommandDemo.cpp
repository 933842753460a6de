// vdb_segment demo: the whole tool on a generated shape, with nothing to
// download. It writes every output into one folder and names it last.
#include "Commands.h"
#include "GeometryArguments.h"
#include "SegmentationArguments.h"
#include "SegmentationReport.h"

#include <vdbseg/Error.h>
#include <vdbseg/Render.h>
#include <vdbseg/Segmentation.h>
#include <vdbseg/SegmentationMetrics.h>
#include <vdbseg/Shapes.h>
#include <vdbseg/WritePointCloud.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <unistd.h>

namespace vdbseg::cli {

namespace {

struct DemoArguments
{
    std::string shape = "creature";
    std::size_t points = 50000;
    double noise = 0.0;
    std::uint64_t seed = 1;
    std::filesystem::path folder = "vdbseg-demo";
    GeometryArguments geometry;
    SegmentationArguments segmentation;
    RunOptions run;
};

/// One segmentation of the demo: run, write into @a staging, render, score.
void segmentAndReport(const DemoArguments& args, const SegmentationOptions& options,
                      const std::filesystem::path& staging, const PointCloud& shape,
                      const SeedSpec& seeds, const std::string& name, ConsoleInterrupter& interrupter)
{
    const SegmentationResult result = segmentPointCloud(shape, seeds, options, &interrupter);

    SegmentationOutputs outputs;
    outputs.ply = staging / (name + ".ply");
    outputs.vdb = staging / (name + ".vdb");
    outputs.frontsMesh = staging / (name + "_fronts");
    outputs.report = staging / (name + ".json");
    writeSegmentationOutputs(outputs, args.folder / "shape.ply", shape, result, args.segmentation,
                             args.geometry, stalledFrontWarnings(shape.positions, result, options));

    writePng(renderPointCloud(shape.positions, colorsFromLabels(result.labels),
                              result.normals, RenderOptions{}, &interrupter),
             staging / (name + ".png"));

    const RegionMeasures before = compareRegions(shape.intAttributes.at("label"), result.frontLabels);
    const RegionMeasures after = compareRegions(shape.intAttributes.at("label"), result.labels);
    std::printf("%-16s %3zu seeds  %3zu segments  Rand index error %.4f (fronts alone %.4f, "
                "%.1f%% unlabeled before the cut)  %.2f s\n",
                name.c_str(), result.seeds.size(), after.resultSegmentCount, after.randIndexError,
                before.randIndexError,
                100.0 * result.cutStatistics.unlabeledBefore / double(shape.size()),
                result.seconds.total());
}

/// Makes @a folder (and its missing parents); returns the outermost folder
/// it created, empty when @a folder existed.
std::filesystem::path makeFolder(const std::filesystem::path& folder)
{
    std::error_code error;
    if (std::filesystem::exists(folder, error) && !std::filesystem::is_directory(folder, error)) {
        throw Error("--output-dir " + folder.string() + ": is a file, not a folder");
    }
    return createFolders(folder);
}

void runDemo(const DemoArguments& args)
{
    const int partCount = shapeInfo(args.shape).partCount; // an unknown shape fails before any file
    // Resolved first, so that a bad option fails before any file.
    SegmentationOptions options = args.segmentation.resolve();
    options.geometry = args.geometry.resolve();
    const auto threadLimit = limitThreads(args.run.threads);
    ConsoleInterrupter interrupter(args.run.quiet);

    // Everything is written into a staging folder inside the output folder
    // and moved into place at the end, so that a failed or interrupted demo
    // leaves nothing of its own (and the outputs of an earlier demo stay).
    const std::filesystem::path created = makeFolder(args.folder);
    const std::filesystem::path staging = args.folder / (".demo-" + std::to_string(::getpid()));
    try {
        std::filesystem::create_directory(staging);
        ShapeOptions shapeOptions;
        shapeOptions.pointCount = args.points;
        shapeOptions.noise = args.noise;
        shapeOptions.seed = args.seed;
        const PointCloud shape = generateShape(args.shape, shapeOptions, &interrupter);
        writePly(shape, staging / "shape.ply");
        std::printf("%s: %zu points, %d true parts, noise %g of the bounding-box diagonal\n",
                    args.shape.c_str(), shape.size(), partCount, args.noise);

        SeedSpec truthSeeds;
        truthSeeds.explicitSeeds = seedsFromLabels(shape.positions, shape.intAttributes.at("label"));
        segmentAndReport(args, options, staging, shape, truthSeeds, "true_part_seeds", interrupter);

        SeedSpec autoSeeds;
        autoSeeds.automatic = parseAutoSeeds("auto");
        segmentAndReport(args, options, staging, shape, autoSeeds, "automatic_seeds", interrupter);

        for (const auto& entry : std::filesystem::directory_iterator(staging)) {
            const std::filesystem::path target = args.folder / entry.path().filename();
            std::filesystem::remove_all(target);
            std::filesystem::rename(entry.path(), target);
        }
        std::filesystem::remove(staging);
    } catch (...) {
        std::error_code ignored;
        std::filesystem::remove_all(created.empty() ? staging : created, ignored);
        throw;
    }
    std::printf("outputs (PLY, VDB, front meshes, JSON reports, PNG pictures) in:\n%s\n",
                std::filesystem::absolute(args.folder).lexically_normal().string().c_str());
}

} // namespace

Command addDemoCommand(CLI::App& tool)
{
    auto args = std::make_shared<DemoArguments>();
    CLI::App* command = tool.add_subcommand(
        "demo",
        "Generate a shape with known parts, segment it with one seed per true part and with "
        "automatic seeds, write every output and print the Rand index error of each against "
        "the ground truth; the last line names the output folder");
    command->add_option("--shape", args->shape, "Generated shape (see generate --list)")
        ->capture_default_str();
    command->add_option("--points", args->points, "Points to sample")
        ->check(CLI::Range(std::size_t{100}, kMaxShapePoints))
        ->capture_default_str();
    command->add_option("--noise", args->noise,
                        "Noise sigma along the normal, fraction of the bounding-box diagonal")
        ->check(numberIn(0.0, kMaxShapeNoise))
        ->capture_default_str();
    command->add_option("--seed", args->seed, "Random seed of the sampling")
        ->check(unsignedInteger())
        ->capture_default_str();
    command->add_option("--output-dir", args->folder, "Folder for the outputs")
        ->type_name("DIR")
        ->check(nonEmptyPath())
        ->capture_default_str();
    addGeometryOptions(*command, args->geometry);
    addSegmentationOptions(*command, args->segmentation);
    addRunOptions(*command, args->run);
    return {command, [args] { runDemo(*args); }};
}

} // namespace vdbseg::cli
