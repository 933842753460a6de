// vdb_segment curvature: normals and principal curvatures of a point cloud
// (SurfaceGeometry.h), written as a PLY file.
#include "Commands.h"
#include "GeometryArguments.h"

#include <vdbseg/ReadPointCloud.h>
#include <vdbseg/SurfaceGeometry.h>
#include <vdbseg/WritePointCloud.h>

#include <cstdio>
#include <filesystem>
#include <memory>

namespace vdbseg::cli {

namespace {

struct CurvatureArguments
{
    std::filesystem::path input;
    std::filesystem::path output;
    GeometryArguments geometry;
    bool ascii = false;
    ReadOptions read;
    RunOptions run;
};

void printSummary(const CurvatureArguments& args, const PointCloud& cloud,
                  const SurfaceGeometry& geometry)
{
    const NormalField& normals = geometry.normals;
    std::fprintf(stderr, "%zu points, mean spacing %g", cloud.size(), double(geometry.meanSpacing));
    if (geometry.neighborhoodRadius > 0.f) {
        std::fprintf(stderr, ", neighbourhood radius %g", double(geometry.neighborhoodRadius));
    }
    if (geometry.smoothingSigma > 0.f) {
        std::fprintf(stderr, ", smoothing sigma %g", double(geometry.smoothingSigma));
    }
    std::fprintf(stderr, "\n");
    if (normals.keptInputNormals > 0 || normals.reestimatedInputNormals > 0) {
        std::fprintf(stderr, "input normals: %zu kept (%zu flipped outward), %zu re-estimated "
                             "(not finite or zero)\n",
                     normals.keptInputNormals, normals.flippedInputNormals,
                     normals.reestimatedInputNormals);
    }
    if (geometry.curvatures.degenerateCount > 0) {
        std::fprintf(stderr, "%zu degenerate points (too few or collinear neighbours): normal 0, "
                             "curvatures 0, 'degenerate' = 1\n",
                     geometry.curvatures.degenerateCount);
    }
    std::fprintf(stderr, "wrote %s\n", args.output.string().c_str());
}

void runCurvature(const CurvatureArguments& args)
{
    checkDistinctPaths({{"input", args.input}}, {{"-o", args.output}});
    checkWritableOutput(args.output);
    const GeometryOptions options = args.geometry.resolve();

    const auto threadLimit = limitThreads(args.run.threads);
    ConsoleInterrupter interrupter(args.run.quiet);
    PointCloud cloud = readPointCloud(args.input, args.read, nullptr, &interrupter);
    validateCoordinateRange(cloud, args.input.string());
    const SurfaceGeometry geometry = estimateSurfaceGeometry(cloud, options, &interrupter);
    storeSurfaceGeometry(geometry, cloud);

    PlyWriteOptions plyOptions;
    plyOptions.encoding = args.ascii ? PlyEncoding::Ascii : PlyEncoding::BinaryLittleEndian;
    char comment[200];
    std::snprintf(comment, sizeof comment,
                  "vdb_segment curvature: method %s, %s k %zu, smoothing sigma %g mean spacings",
                  curvatureMethodName(options.curvature.method), args.geometry.neighborhood.c_str(),
                  options.neighborhoods.k, options.smooth ? double(options.smoothing.sigma) : 0.0);
    plyOptions.comments.push_back(comment);
    writePly(cloud, args.output, plyOptions);
    if (!args.run.quiet) printSummary(args, cloud, geometry);
}

} // namespace

Command addCurvatureCommand(CLI::App& tool)
{
    auto args = std::make_shared<CurvatureArguments>();
    CLI::App* command = tool.add_subcommand(
        "curvature",
        "Estimate per-point normals (outward) and principal curvatures by the projection method; "
        "write a PLY with float nx ny nz k1 k2 gaussian_curvature mean_curvature (k1 >= k2, "
        "positive on a sphere, 1/world units for --method fit), int 'degenerate', and the "
        "input's own attributes");
    command->add_option("input", args->input, "Input point cloud (PLY, OFF, OBJ, XYZ, PCD)")
        ->required()
        ->type_name("IN");
    command->add_option("-o,--output", args->output, "Output PLY file")
        ->required()
        ->check(nonEmptyPath())
        ->type_name("OUT.ply");
    addGeometryOptions(*command, args->geometry);
    addPrincipalDirectionsOption(*command, args->geometry);
    command->add_flag("--ascii", args->ascii, "Write an ASCII PLY instead of binary");
    addReadOptions(*command, args->read);
    addRunOptions(*command, args->run);
    return {command, [args] { runCurvature(*args); }};
}

} // namespace vdbseg::cli
