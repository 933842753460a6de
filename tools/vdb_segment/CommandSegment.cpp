// vdb_segment segment: the whole method (Segmentation.h) from a point cloud
// and seeds to a labelled PLY, with the grids, front meshes and a JSON report
// on request.
#include "Commands.h"
#include "GeometryArguments.h"
#include "SegmentationArguments.h"
#include "SegmentationReport.h"

#include <vdbseg/Error.h>
#include <vdbseg/ReadPointCloud.h>
#include <vdbseg/Segmentation.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

namespace vdbseg::cli {

namespace {

struct SegmentArguments
{
    std::filesystem::path input;
    SegmentationOutputs outputs;
    int snapshots = 0;
    SeedOptionStrings seeds;
    GeometryArguments geometry;
    SegmentationArguments segmentation;
    ReadOptions read;
    RunOptions run;
};

void runSegment(const SegmentArguments& args)
{
    const SeedSpec seeds = parseSeedSpec(args.seeds);
    if (seeds.empty()) {
        throw ParameterError("no seeds: give --seeds, --seed-points, --seeds-file or --auto-seeds");
    }
    if (args.snapshots > 0 && !args.outputs.vdb) {
        throw ParameterError("--snapshots needs --vdb (the snapshots are grids in that file)");
    }
    std::vector<NamedPath> inputs = {{"input", args.input}};
    if (args.seeds.file) inputs.push_back({"--seeds-file", *args.seeds.file});
    std::vector<NamedPath> outputs = {{"-o", args.outputs.ply}};
    if (args.outputs.vdb) outputs.push_back({"--vdb", *args.outputs.vdb});
    if (args.outputs.report) outputs.push_back({"--report", *args.outputs.report});
    checkDistinctPaths(inputs, outputs);
    if (args.outputs.frontsMesh) {
        const NamedPath folder{"--fronts-mesh", *args.outputs.frontsMesh};
        checkDistinctPaths(inputs, {folder});
        checkDistinctPaths(outputs, {folder});
        std::vector<NamedPath> others = inputs;
        others.insert(others.end(), outputs.begin(), outputs.end());
        checkOutsideFolder(others, folder, isFrontMeshName);
    }
    checkSegmentationOutputs(args.outputs);
    SegmentationOptions options = args.segmentation.resolve();
    options.geometry = args.geometry.resolve();

    const auto threadLimit = limitThreads(args.run.threads);
    ConsoleInterrupter interrupter(args.run.quiet);
    InputClock inputClock{std::chrono::steady_clock::now()};
    PointCloud cloud = readPointCloud(args.input, args.read, nullptr, &interrupter);
    validateCoordinateRange(cloud, args.input.string());
    inputClock.readSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - inputClock.readStarted).count();

    std::vector<FrontSnapshot> snapshots;
    EvolutionObserver observer;
    if (args.snapshots > 0) {
        observer.interval = args.snapshots;
        observer.onStep = [&snapshots](int step, const FrontPropagator& engine) {
            snapshots.push_back({step, engine.owners()->deepCopy()});
        };
    }
    const SegmentationResult result =
        segmentPointCloud(cloud, seeds, options, &interrupter, observer);
    const std::vector<std::string> warnings = stalledFrontWarnings(cloud.positions, result, options);

    {
        ScopedOperation operation(&interrupter, "write");
        writeSegmentationOutputs(args.outputs, args.input, cloud, result, args.segmentation,
                                 args.geometry, warnings, snapshots, inputClock, &interrupter);
    }
    if (!args.run.quiet) {
        printSegmentationSummary(result, cloud.size());
        for (const std::string& warning : warnings) {
            std::fprintf(stderr, "vdb_segment segment: warning: %s\n", warning.c_str());
        }
    }
}

} // namespace

Command addSegmentCommand(CLI::App& tool)
{
    auto args = std::make_shared<SegmentArguments>();
    CLI::App* command = tool.add_subcommand(
        "segment",
        "Segment a point cloud into parts: one level-set front per seed grows over the voxel "
        "shell of the points, slowed by curvature, and the points no front reached are "
        "assigned by a minimum cut. Writes a PLY with int 'label' (segment k grows from the "
        "k-th seed), uchar red green blue, float 'curvature' (the measure used) and normals");
    command->add_option("input", args->input, "Input point cloud (PLY, OFF, OBJ, XYZ, PCD)")
        ->required()
        ->type_name("IN");
    command->add_option("-o,--output", args->outputs.ply, "Output PLY file")
        ->required()
        ->check(nonEmptyPath())
        ->type_name("OUT.ply");
    command->add_option("--seeds", args->seeds.indices, "Seed point indices, e.g. 12,407,9311")
        ->type_name("I,J,K");
    command->add_option("--seed-points", args->seeds.positions,
                        "Seed positions, each snapped to its nearest point, e.g. \"0 0 1; 1 0 0\"")
        ->type_name("\"X Y Z; ...\"");
    command->add_option("--seeds-file", args->seeds.file,
                        "File with one seed a line: a point index, or x y z ('#' comments)")
        ->type_name("FILE");
    command->add_option("--auto-seeds", args->seeds.automatic,
                        "Add N automatic seeds, or 'auto': one per flat region (docs/seeds.md)")
        ->type_name("N|auto");
    addGeometryOptions(*command, args->geometry);
    addSegmentationOptions(*command, args->segmentation);
    command->add_option("--vdb", args->outputs.vdb,
                        "Also write the grids (curvature, speed, labels, phi_<k>, points) to a "
                        ".vdb file for VDB viewers")
        ->type_name("OUT.vdb")
        ->check(nonEmptyPath());
    command->add_option("--snapshots", args->snapshots,
                        "With --vdb: add every front's region every K steps (phi_<k>_step<N>)")
        ->type_name("K")
        ->check(CLI::Range(1, 1000000));
    command->add_option("--fronts-mesh", args->outputs.frontsMesh,
                        "Also write each front's region surface as DIR/front_<k>.obj")
        ->type_name("DIR")
        ->check(nonEmptyPath());
    command->add_option("--report", args->outputs.report,
                        "Also write a JSON report: segments, seeds, stop reasons, the cut's zones, "
                        "stage times, peak memory, parameters (docs/segmentation.md)")
        ->type_name("OUT.json")
        ->check(nonEmptyPath());
    command->add_flag("--ascii", args->outputs.ascii, "Write an ASCII PLY instead of binary");
    addReadOptions(*command, args->read);
    addRunOptions(*command, args->run);
    return {command, [args] { runSegment(*args); }};
}

} // namespace vdbseg::cli
