// The whole pipeline against the generator's ground truth: one seed per
// true part and automatic seeds, noise-free and noisy, default options.
// The bounds are the figures measured with bench_quality (docs/segmentation.md)
// plus a margin for the sampling; the figures themselves are not asserted
// anywhere else.
#include <vdbseg/Error.h>
#include <vdbseg/FeatureNormals.h>
#include <vdbseg/Segmentation.h>
#include <vdbseg/SegmentationMetrics.h>
#include <vdbseg/Shapes.h>
#include <vdbseg/Shell.h>
#include <vdbseg/Subsample.h>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>

namespace {

using namespace vdbseg;

struct QualityCase
{
    const char* shape;
    double noise;          ///< fraction of the bounding-box diagonal
    bool automaticSeeds;   ///< false: one seed per true part
    double maxRandIndexError;
};

std::string caseName(const testing::TestParamInfo<QualityCase>& info)
{
    std::string name = info.param.shape;
    name += info.param.noise > 0 ? "_noisy" : "_clean";
    name += info.param.automaticSeeds ? "_auto_seeds" : "_true_part_seeds";
    return name;
}

/// A generated shape of @a points points (generator defaults otherwise).
PointCloud shapeOf(const char* shape, std::size_t points,
                   std::uint64_t sampleSeed = ShapeOptions{}.seed)
{
    ShapeOptions shapeOptions;
    shapeOptions.pointCount = points;
    shapeOptions.seed = sampleSeed;
    return generateShape(shape, shapeOptions);
}

/// One seed per true part of a generated @a cloud.
SeedSpec truePartSeeds(const PointCloud& cloud)
{
    SeedSpec seeds;
    seeds.explicitSeeds = seedsFromLabels(cloud.positions, cloud.intAttributes.at("label"));
    return seeds;
}

class SegmentationQuality : public testing::TestWithParam<QualityCase> {};

TEST_P(SegmentationQuality, RandIndexErrorWithinTheMeasuredBound)
{
    const QualityCase& c = GetParam();
    ShapeOptions shapeOptions;
    shapeOptions.pointCount = 50'000;
    shapeOptions.noise = c.noise;
    shapeOptions.seed = 3; // not one of the sample seeds the defaults were tuned on
    const PointCloud cloud = generateShape(c.shape, shapeOptions);
    const std::vector<std::int32_t>& truth = cloud.intAttributes.at("label");

    SeedSpec seeds;
    if (c.automaticSeeds) seeds.automatic = parseAutoSeeds("auto");
    else seeds = truePartSeeds(cloud);

    const SegmentationResult result = segmentPointCloud(cloud, seeds, SegmentationOptions{});
    ASSERT_EQ(result.labels.size(), cloud.size());
    for (std::int32_t label : result.labels) ASSERT_GE(label, 0) << "every point is labeled";
    const RegionMeasures comparison = compareRegions(truth, result.labels);
    std::printf("%s noise %g %s seeds: Rand index error %.4f (fronts alone %.4f), %zu seeds\n",
                c.shape, c.noise, c.automaticSeeds ? "automatic" : "true-part",
                comparison.randIndexError, compareRegions(truth, result.frontLabels).randIndexError,
                result.seeds.size());
    EXPECT_LE(comparison.randIndexError, c.maxRandIndexError);
}

// clang-format off
INSTANTIATE_TEST_SUITE_P(Shapes, SegmentationQuality, testing::Values(
    QualityCase{"cube",     0,     false, 0.01},
    QualityCase{"cylinder", 0,     false, 0.01},
    QualityCase{"dumbbell", 0,     false, 0.01},
    QualityCase{"bracket",  0,     false, 0.02},
    QualityCase{"creature", 0,     false, 0.02},
    QualityCase{"cube",     0.002, false, 0.04},
    QualityCase{"cylinder", 0.002, false, 0.04},
    QualityCase{"dumbbell", 0.002, false, 0.04},
    QualityCase{"bracket",  0.002, false, 0.04},
    // 0.0121 on this sampling since the measure is dilated by two
    // neighbourhood radii (0.118 with one: a leg's front leaked through a
    // flat stretch of its noisy crease; docs/segmentation.md, "Dilation").
    QualityCase{"creature", 0.002, false, 0.04},
    QualityCase{"cube",     0,     true,  0.05},
    QualityCase{"cylinder", 0,     true,  0.05},
    QualityCase{"dumbbell", 0,     true,  0.05},
    QualityCase{"bracket",  0,     true,  0.05}),
    caseName);
// clang-format on

TEST(Segmentation, LabelsDoNotDependOnTheThreadCount)
{
    const PointCloud cloud = shapeOf("bracket", 20'000);
    const SeedSpec seeds = truePartSeeds(cloud);
    std::vector<std::int32_t> labels[2];
    for (int threads : {1, 2}) {
        tbb::global_control control(tbb::global_control::max_allowed_parallelism, threads);
        labels[threads - 1] = segmentPointCloud(cloud, seeds, SegmentationOptions{}).labels;
    }
    EXPECT_EQ(labels[0], labels[1]);
}

TEST(Segmentation, CoarseVoxelsMeasureCurvatureAtTheGridsScale)
{
    // Twice the default voxel size: before the measure's scale grew with it,
    // the limb fronts of the creature ran into the body (Rand index error
    // 0.17 on this sampling); now 0.0048, as at the default voxel size
    // (docs/levelset.md, "Coarse voxels").
    const PointCloud cloud = shapeOf("creature", 50'000, 3);
    const std::vector<std::int32_t>& truth = cloud.intAttributes.at("label");
    const SeedSpec seeds = truePartSeeds(cloud);
    SegmentationOptions coarse;
    coarse.voxelSize.spacingFactor = 2.f * VoxelSizeOptions{}.spacingFactor;
    const SegmentationResult result = segmentPointCloud(cloud, seeds, coarse);
    EXPECT_NEAR(result.voxelSize, coarse.voxelSize.spacingFactor * result.geometry.meanSpacing,
                1e-6f * result.voxelSize);
    EXPECT_FLOAT_EQ(result.curvatureScale,
                    2.f * curvatureScale(result.geometry, SegmentationOptions{}.geometry));
    EXPECT_LE(compareRegions(truth, result.labels).randIndexError, 0.02);
}

TEST(Segmentation, ASeedOnACreaseStartsItsFrontOnItsOwnFace)
{
    // Face 0's seed 2 mean spacings from an edge of the cube, deep in the
    // edge's dilated crease zone: a front started there stalls at once.
    const PointCloud cloud = shapeOf("cube", 20'000, 3);
    const std::vector<std::int32_t>& truth = cloud.intAttributes.at("label");
    SeedSpec seeds = truePartSeeds(cloud);
    const NeighborIndex all(cloud.positions);
    double spacing = 0.0;
    std::vector<std::uint32_t> found;
    std::vector<float> distances2;
    for (const Eigen::Vector3f& p : cloud.positions) {
        all.knn(p, 2, found, distances2);
        spacing += std::sqrt(distances2[1]) / double(cloud.size());
    }
    std::vector<Eigen::Vector3f> otherFaces;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        if (truth[i] != 0) otherFaces.push_back(cloud.positions[i]);
    }
    const NeighborIndex others(otherFaces);
    std::uint32_t nearEdge = 0;
    float best = std::numeric_limits<float>::max();
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        if (truth[i] != 0) continue;
        const float clearance = (otherFaces[others.nearest(cloud.positions[i])] - cloud.positions[i]).norm();
        if (clearance >= 2.0 * spacing && clearance < best) {
            best = clearance;
            nearEdge = static_cast<std::uint32_t>(i);
        }
    }
    seeds.explicitSeeds[0].kind = SeedRequest::Kind::Index;
    seeds.explicitSeeds[0].index = nearEdge;

    const auto reachedShare = [&](const SegmentationResult& result) {
        std::size_t face = 0, reached = 0;
        for (std::size_t i = 0; i < cloud.size(); ++i) {
            face += truth[i] == 0;
            reached += truth[i] == 0 && result.frontLabels[i] == 0;
        }
        return double(reached) / double(face);
    };
    SegmentationOptions fixedStarts;
    fixedStarts.seedStartReach = 0.f;
    const SegmentationResult stalled = segmentPointCloud(cloud, seeds, fixedStarts);
    EXPECT_EQ(stalled.frontStarts[0], nearEdge);
    EXPECT_LT(reachedShare(stalled), 0.05);

    const SegmentationResult moved = segmentPointCloud(cloud, seeds, SegmentationOptions{});
    ASSERT_EQ(moved.frontStarts.size(), moved.seeds.size());
    EXPECT_EQ(moved.seeds[0].point, nearEdge);
    EXPECT_NE(moved.frontStarts[0], nearEdge);
    EXPECT_EQ(truth[moved.frontStarts[0]], 0);
    EXPECT_LE((cloud.positions[moved.frontStarts[0]] - cloud.positions[nearEdge]).norm(),
              SegmentationOptions{}.seedStartReach * moved.curvatureScale);
    for (std::size_t k = 1; k < moved.seeds.size(); ++k) {
        EXPECT_EQ(moved.frontStarts[k], moved.seeds[k].point) << "seed " << k << " is on a flat";
    }
    std::printf("face 0 reached by its front: %.3f from the seed, %.3f from its start\n",
                reachedShare(stalled), reachedShare(moved));
    EXPECT_GT(reachedShare(moved), 0.4); // 0.514 when written
    EXPECT_LE(compareRegions(truth, moved.labels).randIndexError, 0.01);
}

TEST(Segmentation, RefusesAnAbsurdMeasureDilationOrSeedStartReach)
{
    const PointCloud cloud = shapeOf("dumbbell", 2'000);
    const SeedSpec seeds = truePartSeeds(cloud);
    for (float bad : {-1.f, kMaxSeedStartReach + 1.f, std::nanf("")}) {
        SegmentationOptions dilation, reach;
        dilation.measureDilation = bad;
        reach.seedStartReach = bad;
        EXPECT_THROW(segmentPointCloud(cloud, seeds, dilation), ParameterError) << bad;
        EXPECT_THROW(segmentPointCloud(cloud, seeds, reach), ParameterError) << bad;
    }
}

TEST(Segmentation, DenseCloudsAreSegmentedOnARandomSubsetAndEveryPointLabeled)
{
    const PointCloud cloud = shapeOf("dumbbell", 40'000, 3);
    const std::vector<std::int32_t>& truth = cloud.intAttributes.at("label");
    const SeedSpec seeds = truePartSeeds(cloud);
    SegmentationOptions options;
    options.workingPoints = 10'000;
    const SegmentationResult result = segmentPointCloud(cloud, seeds, options);

    // The subset's 10,000 and the seeds it did not hold already.
    EXPECT_GE(result.workingPoints.size(), 10'000u);
    EXPECT_LE(result.workingPoints.size(), 10'000u + seeds.explicitSeeds.size());
    EXPECT_EQ(result.geometry.normals.normals.size(), result.workingPoints.size());
    ASSERT_EQ(result.labels.size(), cloud.size());
    ASSERT_EQ(result.frontLabels.size(), cloud.size());
    ASSERT_EQ(result.speedCurvature.size(), cloud.size());
    ASSERT_EQ(result.normals.size(), cloud.size());
    for (std::int32_t label : result.labels) ASSERT_GE(label, 0) << "every point is labeled";
    EXPECT_EQ(result.cutStatistics.unlabeledBefore,
              std::size_t(std::count(result.frontLabels.begin(), result.frontLabels.end(), -1)));
    // The seeds are the points given, in the cloud's numbering.
    ASSERT_EQ(result.seeds.size(), seeds.explicitSeeds.size());
    for (std::size_t k = 0; k < result.seeds.size(); ++k) {
        EXPECT_EQ(result.seeds[k].point, seeds.explicitSeeds[k].index);
        EXPECT_EQ(result.labels[result.seeds[k].point], std::int32_t(k));
    }
    const double error = compareRegions(truth, result.labels).randIndexError;
    std::printf("dumbbell, 40k points on %zu: Rand index error %.4f\n", result.workingPoints.size(),
                error);
    EXPECT_LE(error, 0.02);

    {
        // The subset and the nearest members do not depend on the thread count.
        tbb::global_control control(tbb::global_control::max_allowed_parallelism, 1);
        const SegmentationResult oneThread = segmentPointCloud(cloud, seeds, options);
        EXPECT_EQ(oneThread.workingPoints, result.workingPoints);
        EXPECT_EQ(oneThread.labels, result.labels);
    }

    options.workingPoints = 0;
    const SegmentationResult every = segmentPointCloud(cloud, seeds, options);
    EXPECT_TRUE(every.workingPoints.empty());
    EXPECT_EQ(every.geometry.normals.normals.size(), cloud.size());
    EXPECT_EQ(every.seconds.workingSet, 0.0);
}

TEST(Segmentation, PointsOutsideTheWorkingSetKeepTheirOwnNormals)
{
    ShapeOptions shapeOptions;
    shapeOptions.pointCount = 8'000;
    shapeOptions.withNormals = true;
    PointCloud cloud = generateShape("cube", shapeOptions);
    const std::vector<Eigen::Vector3f> outward = cloud.normals;
    for (Eigen::Vector3f& normal : cloud.normals) normal *= 2.f; // usable, not unit
    const std::size_t unusable = 5, inward = 7;
    cloud.normals[unusable] = Eigen::Vector3f::Zero();
    cloud.normals[inward] = -cloud.normals[inward];
    SegmentationOptions options;
    options.workingPoints = 2'000;
    const SegmentationResult result = segmentPointCloud(cloud, truePartSeeds(cloud), options);
    ASSERT_EQ(result.normals.size(), cloud.size());
    const auto outsideSubset = [&result](std::size_t i) {
        return !std::binary_search(result.workingPoints.begin(), result.workingPoints.end(), i);
    };
    ASSERT_TRUE(outsideSubset(unusable) && outsideSubset(inward));
    const std::vector<std::uint32_t> nearest = nearestSubsetMember(cloud.positions, result.workingPoints);
    std::size_t outside = 0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        if (!outsideSubset(i)) continue;
        ++outside;
        if (i == unusable) {
            EXPECT_EQ(result.normals[i], result.geometry.normals.normals[nearest[i]]);
        } else {
            // Its own, turned outward like the normal stage turns them.
            EXPECT_LT((result.normals[i] - outward[i]).norm(), 1e-5f) << i;
        }
    }
    EXPECT_GT(outside, 5'000u);

    // Where the normal stage does not keep input normals, neither does this.
    options.geometry.normals.keepInputNormals = false;
    const SegmentationResult estimated = segmentPointCloud(cloud, truePartSeeds(cloud), options);
    ASSERT_EQ(estimated.workingPoints, result.workingPoints);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        if (outsideSubset(i)) {
            ASSERT_EQ(estimated.normals[i], estimated.geometry.normals.normals[nearest[i]]) << i;
        }
    }
}

TEST(Segmentation, AutomaticSeedsOnTheSubsetAreNamedInTheCloudsNumbering)
{
    const PointCloud cloud = shapeOf("cube", 20'000);
    SeedSpec seeds;
    seeds.automatic = parseAutoSeeds("6");
    SegmentationOptions options;
    options.workingPoints = 5'000;
    const SegmentationResult result = segmentPointCloud(cloud, seeds, options);
    ASSERT_EQ(result.seeds.size(), 6u);
    for (std::size_t k = 0; k < result.seeds.size(); ++k) {
        const std::uint32_t point = result.seeds[k].point;
        EXPECT_TRUE(std::binary_search(result.workingPoints.begin(), result.workingPoints.end(), point));
        EXPECT_EQ(result.labels[point], std::int32_t(k));
    }
}

TEST(Segmentation, RefusesAWorkingSetTooSmallToSegment)
{
    const PointCloud cloud = shapeOf("dumbbell", 2'000);
    SegmentationOptions options;
    options.workingPoints = kMinWorkingPoints - 1;
    try {
        segmentPointCloud(cloud, truePartSeeds(cloud), options);
        ADD_FAILURE() << "a working set of " << options.workingPoints << " points was accepted";
    } catch (const ParameterError& error) {
        EXPECT_NE(std::string(error.what()).find("--working-points"), std::string::npos) << error.what();
    }
    options.workingPoints = kMinWorkingPoints; // the smallest accepted
    EXPECT_NO_THROW(segmentPointCloud(cloud, truePartSeeds(cloud), options));

    // A voxel size below the spacing: on a working set the message says
    // whose spacing it is (1002: the 1000 random points and two seeds).
    options.voxelSize.voxelSize = 1e-3f;
    try {
        segmentPointCloud(cloud, truePartSeeds(cloud), options);
        ADD_FAILURE() << "a voxel size below the subset's spacing was accepted";
    } catch (const ParameterError& error) {
        EXPECT_NE(std::string(error.what()).find("of the working set: 1002 of the 2000 points"),
                  std::string::npos)
            << error.what();
    }
}

TEST(FeatureNormals, StepAtASharpEdgeWherePcaNormalsRamp)
{
    // Two faces of a cube meeting at a right angle along the y axis.
    std::vector<Eigen::Vector3f> points, outward;
    const float spacing = 0.01f;
    for (int i = 0; i < 40; ++i) {
        for (int j = 0; j < 40; ++j) {
            points.emplace_back(i * spacing, j * spacing, 0.f); // top face, normal +z
            outward.emplace_back(0.f, 0.f, 1.f);
            points.emplace_back(0.f, j * spacing, -(i + 1) * spacing); // side face, normal -x
            outward.emplace_back(-1.f, 0.f, 0.f);
        }
    }
    const NeighborIndex index(points);
    const std::vector<Eigen::Vector3f> normals =
        estimateFeatureNormals(points, index, outward, spacing);
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
        if (points[i].y() < 5 * spacing || points[i].y() > 34 * spacing) continue; // open ends
        wrong += normals[i].dot(outward[i]) < 0.999f;
    }
    // Points on the edge line itself (x = z = 0) belong to both faces.
    EXPECT_LE(wrong, 30u);
    // From a graph with longer rows, the first 16 of each row are the same
    // neighbourhoods as the 16 nearest.
    const NeighborGraph longer = computeKNearestGraph(index, points, 24);
    const std::vector<Eigen::Vector3f> fromGraph =
        estimateFeatureNormals(points, longer, outward, spacing);
    ASSERT_EQ(fromGraph.size(), normals.size());
    for (std::size_t i = 0; i < points.size(); ++i) ASSERT_EQ(fromGraph[i], normals[i]) << i;
    EXPECT_THROW(estimateFeatureNormals(points, NeighborGraph{}, outward, spacing), ParameterError);
    EXPECT_THROW(estimateFeatureNormals(points, index, {}, spacing), ParameterError);
    EXPECT_THROW(estimateFeatureNormals(points, index, outward, 0.f), ParameterError);
}

// The budget the pipeline checks the grids against, and the report records.
TEST(Segmentation, MemoryBudgetIsTheLimitGivenOrHalfTheMachinesMemory)
{
    EXPECT_EQ(resolveMemoryBudget(std::size_t(3) << 30), std::size_t(3) << 30);
    EXPECT_EQ(resolveMemoryBudget(0), defaultMemoryBudget());
    EXPECT_GT(defaultMemoryBudget(), std::size_t(64) << 20);
}

} // namespace
