/// @file Segmentation.h
/// @brief The whole method in one call: differential geometry, seeds, voxel
///        shell and extended curvature field, level-set fronts, and the
///        min-cut completion of what the fronts left (every stage is also a
///        tool of its own: SurfaceGeometry.h, Seeds.h, Shell.h,
///        CurvatureField.h, FrontPropagation.h, BoundaryCut.h).
#pragma once

#include <vdbseg/BoundaryCut.h>
#include <vdbseg/FeatureNormals.h>
#include <vdbseg/FrontPropagation.h>
#include <vdbseg/Interrupter.h>
#include <vdbseg/PointCloud.h>
#include <vdbseg/Seeds.h>
#include <vdbseg/Shell.h>
#include <vdbseg/SpeedField.h>
#include <vdbseg/SurfaceGeometry.h>

#include <openvdb/openvdb.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace vdbseg {

/// @brief Largest SegmentationOptions::measureDilation, in neighbourhood radii.
constexpr float kMaxMeasureDilation = 8.f;

/// @brief Largest SegmentationOptions::seedStartReach, in neighbourhood
///        radii: a crease zone reaches beyond its crease by the dilation
///        plus the measure's own neighbourhood radius; one more for margin.
constexpr float kMaxSeedStartReach = kMaxMeasureDilation + 2.f;

/// @brief Smallest SegmentationOptions::workingPoints other than 0.
constexpr std::size_t kMinWorkingPoints = 1000;

/// @brief Every parameter of the pipeline. The defaults are the ones the
///        measurements in docs/segmentation.md chose.
struct SegmentationOptions
{
    /// Clouds of more points are segmented on a random subset of this many
    /// (subsamplePoints(), Subsample.h), plus the explicit seeds not already
    /// in it; every other point takes the label of its nearest subset member.
    /// Beyond this density the fronts and the cut gain little and cost in
    /// proportion (docs/segmentation.md, "Working set"). 0: every point;
    /// else at least kMinWorkingPoints.
    std::size_t workingPoints = 50000;
    GeometryOptions geometry;   ///< neighbourhoods, normals, curvatures, smoothing
    /// The curvature measure that slows the fronts (SpeedField.h).
    CurvatureMeasure speedCurvature = CurvatureMeasure::Crease;
    /// The offsets of the Crease measure (ignored by the other measures).
    CreaseOffsets creaseOffsets;
    /// Radius, in neighbourhood radii R (the adaptive radius; for fixed k
    /// that of a disc of k points), of the dilation of the measure before
    /// it is extended to the grid: closes gaps in creases. The neighbour
    /// graph reaches R, so a radius r is ceil(r) passes of
    /// dilatePointValues() of r / ceil(r) R each. 0: none; at most 8.
    /// Two radii close the noisy creases one radius left open
    /// (docs/segmentation.md, "Dilation").
    float measureDilation = 2.f;
    VoxelSizeOptions voxelSize; ///< the grid's resolution
    int shellThickness = 1;     ///< voxel layers around the sampled voxels
    /// Refuse runs whose grids would need more (bytes); 0: half the RAM.
    std::size_t maxMemoryBytes = 0;
    FrontOptions fronts;        ///< the level-set evolution and its speed law
    BoundaryCutOptions cut;     ///< the completion (keepUnlabeled skips it)
    /// The cut's capacities compare edge-preserving feature normals
    /// (FeatureNormals.h) rather than the geometry stage's normals, which
    /// blur over a neighbourhood radius across sharp edges.
    bool featureNormalsForCut = true;
    FeatureNormalOptions featureNormals; ///< used when featureNormalsForCut
    SeedPlacementOptions seedPlacement; ///< automatic seeds
    /// How far, in neighbourhood radii R, a seed inside a crease zone may
    /// move its front's start to the nearest point of at least half speed
    /// (frontStartPoints(), Seeds.h). Not for the Band speed law, whose m
    /// and M are not known before the fronts run. 0: fronts start at their
    /// seeds; at most kMaxSeedStartReach.
    float seedStartReach = 3.f;
};

/// @brief Wall-clock seconds of each stage.
struct StageSeconds
{
    double geometry = 0, seeds = 0, grid = 0, evolution = 0, cut = 0;
    /// choosing the working set and carrying the labels to every point
    /// (0 when every point is worked on)
    double workingSet = 0;

    /// @brief The sum of the stages.
    double total() const { return geometry + seeds + grid + evolution + cut + workingSet; }
};

/// @brief Everything the run produced.
struct SegmentationResult
{
    /// N labels, in the cloud's order: k for the segment grown from the k-th
    /// seed, labels >= seeds.size() for isolated zones the cut turned into
    /// segments, -1 only with keepUnlabeled.
    std::vector<std::int32_t> labels;
    /// N labels as the fronts left them (before the cut), -1 = unreached.
    std::vector<std::int32_t> frontLabels;
    /// N values of the curvature measure that drove the speed,
    /// dimensionless (curvatures times curvatureScale).
    std::vector<float> speedCurvature;
    /// N unit normals, as estimated (geometry.normals) for the worked-on
    /// points; for the others their own where the normal stage keeps input
    /// normals (turned like their nearest worked-on point's when it turns
    /// normals outward), else their nearest worked-on point's.
    std::vector<Eigen::Vector3f> normals;
    /// The W points the stages worked on (SegmentationOptions::workingPoints),
    /// as ascending indices into the cloud; empty when W = N.
    std::vector<std::uint32_t> workingPoints;

    /// @brief W: the number of points the stages worked on.
    std::size_t workingPointCount() const
    {
        return workingPoints.empty() ? labels.size() : workingPoints.size();
    }
    float curvatureScale = 0.f;   ///< R of the measure, world units (curvatureScale())
    /// Normals, curvatures and neighbour graph of the W worked-on points, in
    /// the order of workingPoints (of the cloud when that is empty).
    SurfaceGeometry geometry;
    std::vector<Seed> seeds;      ///< the seeds, in label order; Seed::point indexes the cloud
    /// One point per seed, indexing the cloud: where its front started
    /// (SegmentationOptions::seedStartReach).
    std::vector<std::uint32_t> frontStarts;
    float voxelSize = 0.f;        ///< world units
    std::size_t shellVoxels = 0;  ///< active voxels of the shell
    openvdb::FloatGrid::Ptr curvatureField; ///< extended field K*, named "curvature"
    openvdb::FloatGrid::ConstPtr speedField; ///< normalized speed (Global law), named "speed"
    std::vector<openvdb::FloatGrid::ConstPtr> fronts; ///< final Phi per seed, "phi_<k>"
    openvdb::Int32Grid::ConstPtr voxelLabels; ///< owner per shell voxel, "labels"
    std::vector<FrontReport> frontReports;   ///< per seed
    FrontStatistics frontStatistics;
    /// The cut on the worked-on points; unlabeledBefore and unlabeledAfter
    /// count over all N points.
    BoundaryCutStatistics cutStatistics;
    StageSeconds seconds;
};

/// @brief Checks SegmentationOptions::workingPoints: 0 or at least
///        kMinWorkingPoints.
/// @throw ParameterError naming --working-points otherwise
void validateWorkingPoints(std::size_t workingPoints);

/// @brief The length scale R that makes curvature measures dimensionless:
///        the adaptive neighbourhood radius of @a geometry, or for fixed-k
///        neighbourhoods the radius of a disc holding k points at the mean
///        spacing (world units); times voxelSize / h0 when the voxels are
///        coarser than the default rule's h0 (VoxelSizeOptions::spacingFactor
///        mean spacings), so that the measure describes the surface at the
///        scale the fronts resolve it (docs/levelset.md, "Coarse voxels").
/// @param voxelSize  the grid's voxel size, world units; 0: not yet known
float curvatureScale(const SurfaceGeometry& geometry, const GeometryOptions& options,
                     float voxelSize = 0.f);

/// @brief Called every @a interval steps of the evolution with the step
///        number and the engine (e.g. to save snapshots of the fronts).
struct EvolutionObserver
{
    int interval = 0; ///< 0: never called
    std::function<void(int step, const FrontPropagator& engine)> onStep;
};

/// @brief Segments @a cloud from the seeds of @a seeds.
/// @param cloud  N >= 3 points (validatePointCloud()); its normals are used
///               where usable (GeometryOptions), else estimated
/// @throw InputError for a bad cloud or bad seeds, ParameterError for
///        invalid options (a workingPoints between 1 and kMinWorkingPoints
///        - 1), a voxel size below the mean spacing / (2 x shell thickness
///        + 1) or a grid beyond the memory budget,
///        InterruptedError when @a interrupter asks to stop
SegmentationResult segmentPointCloud(const PointCloud& cloud, const SeedSpec& seeds,
                                     const SegmentationOptions& options = {},
                                     Interrupter* interrupter = nullptr,
                                     const EvolutionObserver& observer = {});

} // namespace vdbseg
