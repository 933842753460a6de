#include <vdbseg/Segmentation.h>

#include <vdbseg/CurvatureField.h>
#include <vdbseg/Error.h>
#include <vdbseg/NeighborIndex.h>
#include <vdbseg/Subsample.h>

#include "GeometryKernels.h"
#include "ScopedTimer.h"

#include <tbb/task_group.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <optional>

namespace vdbseg {

namespace {

} // namespace

void validateWorkingPoints(std::size_t workingPoints)
{
    if (workingPoints != 0 && workingPoints < kMinWorkingPoints) {
        throw ParameterError("--working-points " + std::to_string(workingPoints) +
                             ": must be 0 (every point) or at least " +
                             std::to_string(kMinWorkingPoints));
    }
}

float curvatureScale(const SurfaceGeometry& geometry, const GeometryOptions& options, float voxelSize)
{
    float scale = geometry.neighborhoodRadius;
    if (!(scale > 0.f)) {
        // Fixed k: the radius of a disc holding k points at the mean spacing.
        const float k = static_cast<float>(options.neighborhoods.k);
        scale = std::max(geometry.meanSpacing, 1e-30f) * std::sqrt(k / 3.14159265f);
    }
    const float defaultVoxelSize = VoxelSizeOptions{}.spacingFactor * geometry.meanSpacing;
    if (voxelSize > defaultVoxelSize && defaultVoxelSize > 0.f) scale *= voxelSize / defaultVoxelSize;
    return scale;
}

namespace {

/// Starts of the fronts of @a result's seeds, with the speed law of
/// @a engine (its m and M), once the measure is known.
std::vector<std::uint32_t> startsOfFronts(const SegmentationResult& result,
                                          const FrontPropagator& engine,
                                          const SegmentationOptions& options)
{
    const auto range = engine.speedRange();
    if (options.seedStartReach <= 0.f || !range) return seedPoints(result.seeds);
    const auto [m, M] = *range;
    std::vector<float> speed(result.speedCurvature.size());
    for (std::size_t i = 0; i < speed.size(); ++i) {
        speed[i] = normalizedSpeed(result.speedCurvature[i], m, M, options.fronts.law);
    }
    constexpr float kStartSpeed = 0.5f;
    return frontStartPoints(result.seeds, result.geometry.neighbors, speed, kStartSpeed,
                            options.seedStartReach * result.curvatureScale);
}

/// The pipeline on every point of @a cloud (validated by the caller), a
/// working set of @a inputPoints points or the whole input.
SegmentationResult segmentEveryPoint(const PointCloud& cloud, std::size_t inputPoints,
                                     const SeedSpec& seedSpec, const SegmentationOptions& options,
                                     Interrupter* interrupter, const EvolutionObserver& observer)
{
    SegmentationResult result;
    const std::vector<Eigen::Vector3f>& positions = cloud.positions;
    std::vector<float> seedStrength; // N values: where automatic seeds look for flat regions

    // The k-d tree over the cloud's own order (seeds, the voxels' nearest
    // samples) is built on one thread; building it as a task while the
    // geometry stage runs lets a thread the geometry leaves idle (its own
    // serial k-d tree and sort) do it.
    // Its exception is kept for after wait(): the task group's destructor
    // would rethrow it while the geometry's own exception unwinds.
    std::optional<NeighborIndex> index;
    std::exception_ptr indexFailure;
    tbb::task_group indexing;
    indexing.run([&] {
        try {
            index.emplace(positions);
        } catch (...) {
            indexFailure = std::current_exception();
        }
    });

    {
        detail::ScopedTimer timer(result.seconds.geometry);
        GeometryOptions geometryOptions = options.geometry;
        geometryOptions.keepNeighborGraph = true;
        result.geometry = estimateSurfaceGeometry(cloud, geometryOptions, interrupter);
        result.voxelSize = resolveVoxelSize(options.voxelSize, computeBounds(cloud).diagonal(),
                                            result.geometry.meanSpacing);
        result.curvatureScale = curvatureScale(result.geometry, options.geometry, result.voxelSize);
        result.speedCurvature =
            computeCurvatureMeasure(options.speedCurvature, result.geometry.curvatures.k1,
                                    result.geometry.curvatures.k2, result.curvatureScale,
                                    options.creaseOffsets);
        // Rows of the graph reach R: a wider ball is the sum of smaller ones.
        // Seeds look for flat regions in the measure after the first pass:
        // the full dilation erodes small faces until they hold no seed (the
        // bracket's automatic seeds, docs/segmentation.md "Dilation").
        const int passes = static_cast<int>(std::ceil(options.measureDilation));
        const float graphReach = curvatureScale(result.geometry, options.geometry);
        const float passRadius =
            passes == 0 ? 0.f : options.measureDilation / float(passes) * graphReach;
        seedStrength = result.speedCurvature;
        for (int pass = 0; pass < passes; ++pass) {
            result.speedCurvature =
                dilatePointValues(result.speedCurvature, result.geometry.neighbors, passRadius);
            if (pass == 0) seedStrength = result.speedCurvature;
        }
    }

    indexing.wait();
    if (indexFailure) std::rethrow_exception(indexFailure);
    {
        detail::ScopedTimer timer(result.seconds.seeds);
        ScopedOperation operation(interrupter, "seeds");
        result.seeds = selectSeeds(seedSpec, positions, *index, result.geometry.neighbors,
                                   seedStrength, options.seedPlacement, interrupter);
    }

    openvdb::MaskGrid::Ptr shell;
    {
        detail::ScopedTimer timer(result.seconds.grid);
        ShellOptions shellOptions;
        shellOptions.voxelSize = result.voxelSize;
        shellOptions.thickness = options.shellThickness;
        // Two samples one mean spacing s apart stay in one piece of shell
        // only if s <= (2 thickness + 1) voxels; below that the shell is an
        // island per point and no front leaves its seed (measured on a cube:
        // 99.9% of the points unreached at 0.25 s with thickness 1).
        const float smallestVoxel =
            result.geometry.meanSpacing / float(2 * options.shellThickness + 1);
        if (shellOptions.voxelSize < smallestVoxel) {
            char subset[128] = "";
            if (cloud.size() < inputPoints) {
                std::snprintf(subset, sizeof subset,
                              " (of the working set: %zu of the %zu points, --working-points)",
                              cloud.size(), inputPoints);
            }
            char message[384];
            std::snprintf(message, sizeof message,
                          "voxel size %g is below the mean point spacing %g%s / (2 x shell "
                          "thickness + 1): the shell would fall apart into one island per point; "
                          "use a larger voxel size or a thicker shell",
                          double(shellOptions.voxelSize), double(result.geometry.meanSpacing), subset);
            throw ParameterError(message);
        }
        shellOptions.maxMemoryBytes = resolveMemoryBudget(options.maxMemoryBytes);
        shellOptions.fronts = result.seeds.size();
        shell = buildShell(positions, shellOptions, interrupter);
        result.shellVoxels = shell->activeVoxelCount();
        const openvdb::Int32Grid::Ptr nearest = buildNearestSampleGrid(*shell, *index, interrupter);
        result.curvatureField = extendPointValues(*nearest, result.speedCurvature, "curvature");
    }

    {
        detail::ScopedTimer timer(result.seconds.evolution);
        FrontPropagator engine(shell, result.curvatureField, options.fronts, interrupter);
        result.frontStarts = startsOfFronts(result, engine, options);
        for (std::uint32_t start : result.frontStarts) engine.addSeed(positions[start]);
        {
            ScopedOperation operation(interrupter, "front propagation");
            while (engine.step()) {
                const int step = engine.statistics().steps;
                if (observer.interval > 0 && observer.onStep && step % observer.interval == 0) {
                    observer.onStep(step, engine);
                }
            }
        }
        result.frontLabels = engine.labelPoints(positions);
        result.speedField = engine.speed();
        for (std::size_t i = 0; i < engine.frontCount(); ++i) result.fronts.push_back(engine.front(i));
        result.voxelLabels = engine.owners();
        result.frontReports = engine.reports();
        result.frontStatistics = engine.statistics();
    }

    {
        detail::ScopedTimer timer(result.seconds.cut);
        const std::vector<Eigen::Vector3f> cutNormals =
            options.featureNormalsForCut
                ? estimateFeatureNormals(positions, result.geometry.neighbors,
                                         result.geometry.normals.normals, result.geometry.meanSpacing,
                                         options.featureNormals, interrupter)
                : result.geometry.normals.normals;
        BoundaryCutResult cut =
            completeLabelsByMinCut(positions, cutNormals,
                                   result.geometry.neighbors, result.frontLabels, options.cut,
                                   interrupter);
        result.labels = std::move(cut.labels);
        result.cutStatistics = std::move(cut.statistics);
    }
    return result;
}

template <class T>
std::vector<T> expand(const std::vector<T>& workingValues, const std::vector<std::uint32_t>& nearest)
{
    std::vector<T> values(nearest.size());
    for (std::size_t i = 0; i < nearest.size(); ++i) values[i] = workingValues[nearest[i]];
    return values;
}

/// The pipeline on a random subset of @a cloud, its labels carried to every
/// point by the nearest subset member.
SegmentationResult segmentWorkingSet(const PointCloud& cloud, const SeedSpec& seedSpec,
                                     const SegmentationOptions& options,
                                     Interrupter* interrupter, const EvolutionObserver& observer)
{
    std::vector<Seed> explicitSeeds;
    std::vector<std::uint32_t> subset;
    PointCloud working;
    double selectSeconds = 0.0, transferSeconds = 0.0;
    {
        detail::ScopedTimer timer(selectSeconds);
        ScopedOperation operation(interrupter, "working set");
        // Explicit seeds are matched to the whole cloud by the same rule as
        // without a working set (the nearest sample; same errors), then kept
        // in the subset. A scan of the points per position costs less than a
        // k-d tree over all of them, up to a few dozen positions.
        constexpr std::ptrdiff_t kMostScans = 32;
        const std::ptrdiff_t positionSeeds =
            std::count_if(seedSpec.explicitSeeds.begin(), seedSpec.explicitSeeds.end(),
                          [](const SeedRequest& r) { return r.kind == SeedRequest::Kind::Position; });
        explicitSeeds =
            positionSeeds <= kMostScans
                ? resolveSeeds(seedSpec.explicitSeeds, cloud.positions)
                : resolveSeeds(seedSpec.explicitSeeds, cloud.positions, NeighborIndex(cloud.positions));
        std::vector<std::uint32_t> keep;
        for (const Seed& seed : explicitSeeds) keep.push_back(seed.point);

        subset = subsamplePoints(cloud.size(), options.workingPoints, keep);
        working.positions.reserve(subset.size());
        for (std::uint32_t i : subset) working.positions.push_back(cloud.positions[i]);
        if (cloud.hasNormals()) {
            working.normals.reserve(subset.size());
            for (std::uint32_t i : subset) working.normals.push_back(cloud.normals[i]);
        }
    }
    SeedSpec workingSeeds;
    workingSeeds.automatic = seedSpec.automatic;
    for (const Seed& seed : explicitSeeds) {
        SeedRequest request;
        request.kind = SeedRequest::Kind::Index;
        request.index = static_cast<std::uint64_t>(
            std::lower_bound(subset.begin(), subset.end(), seed.point) - subset.begin());
        request.origin = seed.origin;
        workingSeeds.explicitSeeds.push_back(request);
    }

    SegmentationResult result =
        segmentEveryPoint(working, cloud.size(), workingSeeds, options, interrupter, observer);
    for (std::uint32_t& start : result.frontStarts) start = subset[start];
    for (std::size_t k = 0; k < result.seeds.size(); ++k) {
        if (k < explicitSeeds.size()) {
            result.seeds[k] = explicitSeeds[k];
        } else {
            result.seeds[k].point = subset[result.seeds[k].point];
        }
    }
    {
        detail::ScopedTimer timer(transferSeconds);
        ScopedOperation operation(interrupter, "working set");
        const std::vector<std::uint32_t> nearest = nearestSubsetMember(cloud.positions, subset);
        result.labels = expand(result.labels, nearest);
        result.frontLabels = expand(result.frontLabels, nearest);
        result.speedCurvature = expand(result.speedCurvature, nearest);
        // A point's own normal where the normal stage would have kept it
        // (NormalOptions::keepInputNormals), turned like its nearest member's
        // when that stage turns normals outward; else the member's.
        const NormalOptions& normalOptions = options.geometry.normals;
        const bool ownNormals = cloud.hasNormals() && normalOptions.keepInputNormals;
        result.normals.resize(cloud.size());
        for (std::size_t i = 0; i < cloud.size(); ++i) {
            const Eigen::Vector3f& member = result.geometry.normals.normals[nearest[i]];
            Eigen::Vector3f own;
            if (ownNormals && detail::usableNormal(cloud.normals[i], own)) {
                result.normals[i] = normalOptions.outward && own.dot(member) < 0.f ? -own : own;
            } else {
                result.normals[i] = member;
            }
        }
    }
    result.cutStatistics.unlabeledBefore = static_cast<std::size_t>(
        std::count(result.frontLabels.begin(), result.frontLabels.end(), -1));
    result.cutStatistics.unlabeledAfter =
        static_cast<std::size_t>(std::count(result.labels.begin(), result.labels.end(), -1));
    result.workingPoints = std::move(subset);
    result.seconds.workingSet = selectSeconds + transferSeconds;
    return result;
}

} // namespace

SegmentationResult segmentPointCloud(const PointCloud& cloud, const SeedSpec& seedSpec,
                                     const SegmentationOptions& options,
                                     Interrupter* interrupter, const EvolutionObserver& observer)
{
    validatePointCloud(cloud, "input");
    validateCoordinateRange(cloud, "input");
    validateFrontOptions(options.fronts);
    if (!(options.measureDilation >= 0.f && options.measureDilation <= kMaxMeasureDilation)) {
        throw ParameterError("--measure-dilation " + std::to_string(options.measureDilation) +
                             ": must be between 0 and " + std::to_string(int(kMaxMeasureDilation)) +
                             " neighbourhood radii");
    }
    validateWorkingPoints(options.workingPoints);
    if (!(options.seedStartReach >= 0.f && options.seedStartReach <= kMaxSeedStartReach)) {
        throw ParameterError("--seed-start-reach " + std::to_string(options.seedStartReach) +
                             ": must be between 0 and " + std::to_string(int(kMaxSeedStartReach)) +
                             " neighbourhood radii");
    }
    if (seedSpec.empty()) throw ParameterError("no seeds given");
    if (options.workingPoints != 0 && cloud.size() > options.workingPoints) {
        return segmentWorkingSet(cloud, seedSpec, options, interrupter, observer);
    }
    SegmentationResult result =
        segmentEveryPoint(cloud, cloud.size(), seedSpec, options, interrupter, observer);
    result.normals = result.geometry.normals.normals;
    return result;
}

} // namespace vdbseg
