#include "SegmentationArguments.h"

#include "CliSupport.h"

#include <vdbseg/Error.h>
#include <vdbseg/Shell.h>

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace vdbseg::cli {

std::size_t parseByteCount(const std::string& text)
{
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    double scale = 1.0;
    const std::string unit = end ? std::string(end) : std::string();
    if (unit == "K" || unit == "k") scale = 1024.0;
    else if (unit == "M" || unit == "m") scale = 1024.0 * 1024.0;
    else if (unit == "G" || unit == "g") scale = 1024.0 * 1024.0 * 1024.0;
    else if (!unit.empty()) scale = -1.0;
    // Below one byte it would round to 0, which means "the default".
    if (end == text.c_str() || scale < 0.0 || !(value * scale >= 1.0) || !std::isfinite(value) ||
        value * scale > 1e15) {
        throw ParameterError("--max-memory '" + text + "' is not a size such as 512M or 4G");
    }
    return static_cast<std::size_t>(value * scale);
}

SegmentationOptions SegmentationArguments::resolve() const
{
    SegmentationOptions resolved = options;
    resolved.speedCurvature = parseCurvatureMeasure(speedCurvature);
    if (!creaseOffsets.empty()) {
        if (creaseOffsets.size() != 2) {
            throw ParameterError("--crease-offsets takes two numbers CONCAVE,CONVEX");
        }
        resolved.creaseOffsets.concave = creaseOffsets[0];
        resolved.creaseOffsets.convex = creaseOffsets[1];
    }
    validateCreaseOffsets(resolved.creaseOffsets);
    SpeedLaw& law = resolved.fronts.law;
    law.normalization = parseSpeedNormalization(speedNormalization);
    if (!speedRange.empty()) {
        if (speedRange.size() != 2) throw ParameterError("--speed-range takes two numbers LOW,HIGH");
        if (law.normalization == SpeedNormalization::Global) {
            law.lowPercentile = speedRange[0];
            law.highPercentile = speedRange[1];
        } else {
            law.lowValue = speedRange[0];
            law.highValue = speedRange[1];
        }
    }
    validateSpeedLaw(law);
    if (maxMemory) resolved.maxMemoryBytes = parseByteCount(*maxMemory);
    validateWorkingPoints(resolved.workingPoints);
    if (isolatedZones == "new") resolved.cut.isolatedZones = IsolatedZonePolicy::NewSegment;
    else if (isolatedZones == "nearest") resolved.cut.isolatedZones = IsolatedZonePolicy::NearestSegment;
    else resolved.cut.isolatedZones = IsolatedZonePolicy::KeepUnlabeled;
    validateFrontOptions(resolved.fronts);
    return resolved;
}

std::string SegmentationArguments::describe() const
{
    const SegmentationOptions resolved = resolve();
    const SpeedLaw& law = resolved.fronts.law;
    std::ostringstream text;
    text << "speed curvature " << speedCurvature;
    if (resolved.speedCurvature == CurvatureMeasure::Crease) {
        text << " (offsets concave " << resolved.creaseOffsets.concave << ", convex "
             << resolved.creaseOffsets.convex << ")";
    }
    text << ", normalization " << speedNormalization
         << " [" << (law.normalization == SpeedNormalization::Global ? law.lowPercentile : law.lowValue)
         << ", " << (law.normalization == SpeedNormalization::Global ? law.highPercentile : law.highValue)
         << "], exponent " << law.exponent << ", floor " << law.floor;
    return text.str();
}

std::map<std::string, std::string> SegmentationArguments::metadata(
    const GeometryArguments& geometry) const
{
    const SegmentationOptions resolved = resolve();
    const FrontOptions& f = resolved.fronts;
    const auto number = [](double v) {
        std::ostringstream text;
        text << v;
        return text.str();
    };
    const VoxelSizeOptions& voxels = resolved.voxelSize;
    const std::string voxelRule =
        voxels.voxelSize > 0.f ? "voxel size " + number(voxels.voxelSize)
        : voxels.resolution > 0 ? "resolution " + number(voxels.resolution)
                                : number(voxels.spacingFactor) + " mean spacings";
    return {
        {"vdbseg_geometry", geometry.describe()},
        {"vdbseg_voxel_rule", voxelRule},
        {"vdbseg_max_memory_bytes", std::to_string(resolveMemoryBudget(resolved.maxMemoryBytes))},
        {"vdbseg_speed_law", describe()},
        {"vdbseg_crease_concave_offset", number(resolved.creaseOffsets.concave)},
        {"vdbseg_crease_convex_offset", number(resolved.creaseOffsets.convex)},
        {"vdbseg_measure_dilation", number(resolved.measureDilation)},
        {"vdbseg_seed_start_reach", number(resolved.seedStartReach)},
        {"vdbseg_working_points", number(double(resolved.workingPoints))},
        {"vdbseg_shell_thickness", number(resolved.shellThickness)},
        {"vdbseg_band_half_width", number(f.halfWidth)},
        {"vdbseg_seed_radius", number(f.seedRadius)},
        {"vdbseg_cfl", number(f.cfl)},
        {"vdbseg_speed_scale", number(f.speedScale)},
        {"vdbseg_reinit_iterations", number(f.reinitIterations)},
        {"vdbseg_stop_speed", number(f.stopSpeed)},
        {"vdbseg_stop_window", number(f.stopWindow)},
        {"vdbseg_max_steps", number(f.maxSteps)},
        {"vdbseg_keep_unlabeled", resolved.cut.keepUnlabeled ? "true" : "false"},
        {"vdbseg_isolated_zones", isolatedZones},
        {"vdbseg_cut_neighbors", number(resolved.cut.neighbors)},
    };
}

void addSegmentationOptions(CLI::App& command, SegmentationArguments& args)
{
    SegmentationOptions& o = args.options;
    command.add_option("--speed-curvature", args.speedCurvature,
                       "Curvature measure that slows the fronts: gaussian (the paper's |K|), "
                       "mean, curvedness, concave (minima rule) or crease (concave creases and "
                       "sharp convex edges); docs/segmentation.md compares them")
        ->check(CLI::IsMember({"gaussian", "mean", "curvedness", "concave", "crease"}))
        ->capture_default_str();
    const CreaseOffsets defaultOffsets;
    std::ostringstream offsetsHelp;
    offsetsHelp << "Offsets of the crease measure max(0, -k2 R - CONCAVE, k1 R - CONVEX): the "
                   "dimensionless concave and convex bend that still counts as smooth (default "
                << defaultOffsets.concave << "," << defaultOffsets.convex
                << "; docs/segmentation.md)";
    command.add_option("--crease-offsets", args.creaseOffsets, offsetsHelp.str())
        ->delimiter(',')
        ->expected(2)
        ->type_name("CONCAVE,CONVEX");
    command.add_option("--speed-normalization", args.speedNormalization,
                       "Where m and M of F = F_A (1 - (c - m)/(M - m))^p come from: fixed "
                       "(given values of the dimensionless measure), global (quantiles of the "
                       "field) or band (min and max over each front's band, the paper's rule)")
        ->check(CLI::IsMember({"fixed", "global", "band"}))
        ->capture_default_str();
    command.add_option("--speed-range", args.speedRange,
                       "m,M: values for fixed (default 0.05,0.25), quantiles for global "
                       "(default 0.5,0.9)")
        ->delimiter(',')
        ->expected(2)
        ->type_name("LOW,HIGH");
    command.add_option("--speed-exponent", o.fronts.law.exponent,
                       "p of the speed law; 1 is the paper's linear Eq. 8")
        ->check(numberIn(0.1, 16.0))
        ->capture_default_str();
    command.add_option("--speed-floor", o.fronts.law.floor,
                       "Minimum speed as a fraction of F_A (0: fronts can stop)")
        ->check(numberIn(0.0, 0.99))
        ->capture_default_str();
    command.add_option("--measure-dilation", o.measureDilation,
                       "Radius, in neighbourhood radii R, of a maximum filter applied to the "
                       "measure before it reaches the grid (closes gaps in creases; 0: none)")
        ->check(numberIn(0.0, kMaxMeasureDilation))
        ->capture_default_str();
    command.add_option("--seed-start-reach", o.seedStartReach,
                       "How far, in neighbourhood radii R, a seed inside a crease zone moves "
                       "its front's start to the nearest point of at least half speed (0: "
                       "fronts start at their seeds)")
        ->check(numberIn(0.0, kMaxSeedStartReach))
        ->capture_default_str();
    command.add_option("--working-points", o.workingPoints,
                       "Clouds of more points are segmented on a random subset of N points "
                       "(plus the explicit seeds) and every point takes the label of its "
                       "nearest subset point; 0 (every point) or at least " +
                           std::to_string(kMinWorkingPoints))
        ->check(CLI::Range(std::size_t{0}, std::size_t{4'000'000'000}))
        ->type_name("N")
        ->capture_default_str();
    // Three ways to give one voxel size: at most one of them.
    CLI::Option* voxelSize =
        command.add_option("--voxel-size", o.voxelSize.voxelSize,
                           "Voxel size in world units (default: --voxel-factor x mean spacing)")
            ->check(numberIn(1e-30, 1e30)) // a float; 0 would mean "the default"
            ->type_name("H");
    CLI::Option* resolution =
        command.add_option("--resolution", o.voxelSize.resolution,
                           "Voxels along the bounding-box diagonal (instead of --voxel-size)")
            ->check(CLI::Range(8, 100000))
            ->type_name("N")
            ->excludes(voxelSize);
    command.add_option("--voxel-factor", o.voxelSize.spacingFactor,
                       "Default voxel size in mean point spacings")
        ->check(numberIn(0.25, 100.0))
        ->capture_default_str()
        ->excludes(voxelSize)
        ->excludes(resolution);
    command.add_option("--shell-thickness", o.shellThickness,
                       "Voxel layers around the voxels that hold points")
        ->check(CLI::Range(1, 8))
        ->capture_default_str();
    command.add_option("--max-memory", args.maxMemory,
                       "Refuse grids estimated to need more, e.g. 2G (default: half the RAM)")
        ->type_name("SIZE");
    command.add_option("--band-width", o.fronts.halfWidth,
                       "Narrow band half width in voxels (the paper's 4)")
        ->check(CLI::Range(2, 16))
        ->capture_default_str();
    command.add_option("--seed-radius", o.fronts.seedRadius, "Initial sphere radius, voxels")
        ->check(numberIn(0.5, 16.0))
        ->capture_default_str();
    command.add_option("--cfl", o.fronts.cfl, "Voxels the fastest front moves per step")
        ->check(numberIn(0.05, 0.9))
        ->capture_default_str();
    command.add_option("--reinit-iterations", o.fronts.reinitIterations,
                       "Re-initialization sweeps per step")
        ->check(CLI::Range(1, 8))
        ->capture_default_str();
    command.add_option("--stop-speed", o.fronts.stopSpeed,
                       "A front stops once its frontier speed stays below this fraction of F_A")
        ->check(numberIn(0.01, 0.99))
        ->capture_default_str();
    command.add_option("--stop-window", o.fronts.stopWindow,
                       "... for as long as this many steps take at full speed")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    command.add_option("--max-steps", o.fronts.maxSteps,
                       "Global step cap (0: 20 x the grid's extent / cfl)")
        ->check(CLI::Range(0, 100000000))
        ->capture_default_str();
    command.add_flag("--keep-unlabeled", o.cut.keepUnlabeled,
                     "Skip the min-cut completion: points no front reached keep label -1");
    command.add_option("--isolated-zones", args.isolatedZones,
                       "Unlabeled zones touching no segment: new (a segment each), nearest "
                       "(the nearest segment) or keep (-1)")
        ->check(CLI::IsMember({"new", "nearest", "keep"}))
        ->capture_default_str();
    command.add_option("--cut-neighbors", o.cut.neighbors,
                       "Nearest neighbours per point in the min-cut's graph (0: all of the "
                       "neighbourhood's)")
        ->check(CLI::Range(std::size_t{0}, std::size_t{1000}))
        ->capture_default_str();
}

} // namespace vdbseg::cli
