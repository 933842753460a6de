// vdb_segment generate: synthetic point clouds with ground truth (Shapes.h).
#include "Commands.h"

#include <vdbseg/Error.h>
#include <vdbseg/Shapes.h>
#include <vdbseg/WritePointCloud.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

namespace vdbseg::cli {

namespace {

struct GenerateArguments
{
    std::string shape;
    std::filesystem::path output;
    ShapeOptions shapeOptions;
    bool ascii = false;
    bool list = false;
    RunOptions run;
};

void printShapeList()
{
    for (const ShapeInfo& info : listShapes()) {
        std::printf("%-10s %2d  %s\n", info.name.c_str(), info.partCount, info.description.c_str());
    }
}

void generate(const GenerateArguments& args)
{
    if (args.list) {
        printShapeList();
        return;
    }
    if (args.shape.empty()) throw ParameterError("SHAPE is required (see --list)");
    if (args.output.empty()) throw ParameterError("--output is required");
    checkWritableOutput(args.output);

    const auto threadLimit = limitThreads(args.run.threads);
    ConsoleInterrupter interrupter(args.run.quiet);
    const PointCloud cloud = generateShape(args.shape, args.shapeOptions, &interrupter);
    PlyWriteOptions plyOptions;
    plyOptions.encoding = args.ascii ? PlyEncoding::Ascii : PlyEncoding::BinaryLittleEndian;
    writePly(cloud, args.output, plyOptions);
    if (!args.run.quiet) {
        std::fprintf(stderr, "wrote %zu points of %s to %s\n", cloud.size(), args.shape.c_str(),
                     args.output.string().c_str());
    }
}

} // namespace

Command addGenerateCommand(CLI::App& tool)
{
    auto args = std::make_shared<GenerateArguments>();
    CLI::App* command = tool.add_subcommand(
        "generate",
        "Sample an analytic shape uniformly by area into a PLY file with ground truth: int "
        "'label' (part), float 'k1_true' 'k2_true' (principal curvatures, positive on a "
        "sphere) and 'nx_true' 'ny_true' 'nz_true' (exact outward normals)");
    command->add_option("shape", args->shape, "Shape name (see --list)")->type_name("SHAPE");
    command->add_option("-o,--output", args->output, "Output PLY file")
        ->type_name("OUT.ply")
        ->check(nonEmptyPath());
    command->add_option("--points", args->shapeOptions.pointCount,
                        "Number of points, exactly")
        ->check(CLI::Range(std::size_t{1}, kMaxShapePoints))
        ->capture_default_str();
    command->add_option("--noise", args->shapeOptions.noise,
                        "Gaussian displacement along the true normal; sigma as a fraction of "
                        "the bounding-box diagonal")
        ->type_name("SIGMA")
        ->check(numberIn(0.0, kMaxShapeNoise))
        ->capture_default_str();
    command->add_option("--seed", args->shapeOptions.seed,
                        "Random seed: the same options give the same file, byte for byte")
        ->check(unsignedInteger())
        ->capture_default_str();
    command->add_option("--density-ratio", args->shapeOptions.densityRatio,
                        "Non-uniform sampling: density grows smoothly along x so that the +x end "
                        "is R times as dense as the -x end (1: uniform by area)")
        ->type_name("R")
        ->check(numberIn(1.0, kMaxShapeDensityRatio))
        ->capture_default_str();
    command->add_flag("--normals", args->shapeOptions.withNormals,
                      "Also write the exact normals as the PLY's nx ny nz (off: estimators must "
                      "not get them by accident)");
    command->add_flag("--ascii", args->ascii, "Write an ASCII PLY instead of binary");
    CLI::Option* list =
        command->add_flag("--list", args->list, "Print each shape's name and part count, and exit");
    for (const char* excluded : {"shape", "--output"}) {
        list->excludes(command->get_option(excluded));
    }
    addRunOptions(*command, args->run);
    return {command, [args] { generate(*args); }};
}

} // namespace vdbseg::cli
