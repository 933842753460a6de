// The level-set engine against answers known exactly: a front on a flat
// patch with a constant field is a disc of radius r0 + F_A t.
#include <vdbseg/CurvatureField.h>
#include <vdbseg/EikonalOracle.h>
#include <vdbseg/FrontPropagation.h>
#include <vdbseg/NeighborIndex.h>
#include <vdbseg/Shell.h>
#include <vdbseg/SpeedField.h>

#include "SyntheticSurfaces.h"

#include <gtest/gtest.h>
#include <openvdb/tools/Morphology.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>

#include <vdbseg/Error.h>

namespace {

using namespace vdbseg;

/// Points on a regular grid of the square [-half, half]^2 in the plane z = 0.
std::vector<Eigen::Vector3f> planePatch(float half, float spacing)
{
    std::vector<Eigen::Vector3f> points;
    const int n = static_cast<int>(std::round(2.f * half / spacing));
    for (int i = 0; i <= n; ++i) {
        for (int j = 0; j <= n; ++j) {
            points.emplace_back(-half + spacing * i, -half + spacing * j, 0.f);
        }
    }
    return points;
}

struct Scene
{
    std::vector<Eigen::Vector3f> points;
    openvdb::MaskGrid::Ptr shell;
    openvdb::FloatGrid::Ptr field;
};

/// The flat patch with the field @a fieldOf(point) extended to the shell.
template <typename FieldFunction>
Scene flatScene(float voxelSize, FieldFunction fieldOf)
{
    openvdb::initialize();
    Scene scene;
    scene.points = planePatch(1.f, 0.01f);
    ShellOptions shellOptions;
    shellOptions.voxelSize = voxelSize;
    scene.shell = buildShell(scene.points, shellOptions);
    NeighborIndex index(scene.points);
    const auto nearest = buildNearestSampleGrid(*scene.shell, index);
    std::vector<float> values;
    for (const Eigen::Vector3f& p : scene.points) values.push_back(fieldOf(p));
    scene.field = extendPointValues(*nearest, values, "curvature");
    return scene;
}

Scene flatScene(float voxelSize)
{
    return flatScene(voxelSize, [](const Eigen::Vector3f&) { return 0.f; });
}

/// Voxels of @a grid whose value satisfies @a inside, as a mask.
template <typename GridT, typename Predicate>
openvdb::MaskGrid::Ptr voxelsWhere(const GridT& grid, Predicate inside)
{
    auto mask = openvdb::MaskGrid::create(false);
    mask->setTransform(grid.transform().copy());
    auto accessor = mask->getAccessor();
    for (auto voxel = grid.cbeginValueOn(); voxel; ++voxel) {
        if (inside(*voxel)) accessor.setValueOn(voxel.getCoord());
    }
    return mask;
}

/// Number of voxels of @a a farther than @a voxels (26-neighbourhood steps)
/// from every voxel of @a b.
std::size_t voxelsBeyond(const openvdb::MaskGrid& a, const openvdb::MaskGrid& b, int voxels)
{
    openvdb::MaskGrid::Ptr grown = b.deepCopy();
    openvdb::tools::dilateActiveValues(grown->tree(), voxels, openvdb::tools::NN_FACE_EDGE_VERTEX);
    openvdb::MaskGrid::Ptr outside = a.deepCopy();
    outside->tree().topologyDifference(grown->tree());
    return outside->activeVoxelCount();
}

TEST(FrontPropagation, FlatPatchFrontIsADiscOfRadiusR0PlusFaT)
{
    const float h = 0.015f;
    const Scene scene = flatScene(h);
    FrontOptions options;
    FrontPropagator engine(scene.shell, scene.field, options);
    engine.addSeed(Eigen::Vector3f(0.f, 0.f, 0.f));
    const int steps = 60;
    for (int s = 0; s < steps; ++s) ASSERT_TRUE(engine.step());

    const float radius =
        (options.seedRadius + options.speedScale * static_cast<float>(engine.time())) * h;
    const std::vector<std::int32_t> labels = engine.labelPoints(scene.points);
    std::size_t checked = 0;
    for (std::size_t p = 0; p < scene.points.size(); ++p) {
        const float r = scene.points[p].norm();
        if (r < radius - h) {
            EXPECT_EQ(labels[p], 0) << "point at r = " << r / h << " voxels, front at " << radius / h;
            ++checked;
        } else if (r > radius + h) {
            EXPECT_EQ(labels[p], -1) << "point at r = " << r / h << " voxels, front at " << radius / h;
            ++checked;
        }
    }
    EXPECT_GT(checked, scene.points.size() / 2);
    // A lone front: no band voxel is another front's. One more step counts
    // the band as it stands before it, split by Phi.
    const FrontStatistics before = engine.statistics();
    EXPECT_EQ(before.otherFrontVoxels, 0u);
    std::size_t band = 0, outside = 0, deepInside = 0;
    for (auto voxel = engine.front(0)->cbeginValueOn(); voxel; ++voxel) {
        ++band;
        outside += *voxel > 0.f;
        deepInside += *voxel < -1.5f * h;
    }
    ASSERT_TRUE(engine.step());
    const FrontStatistics& after = engine.statistics();
    EXPECT_EQ(after.advectedVoxels - before.advectedVoxels, band);
    EXPECT_EQ(after.outsideVoxels - before.outsideVoxels, outside);
    EXPECT_EQ(after.deepInsideVoxels - before.deepInsideVoxels, deepInside);
    EXPECT_GT(outside, 0u);
    EXPECT_GT(deepInside, 0u);
}

TEST(FrontPropagation, SphereFrontIsAGeodesicCap)
{
    // On the unit sphere with a constant field the front is the cap of
    // geodesic radius r0 + F_A t around the seed. After 100 steps the cap's
    // geodesic radius is ~1.55, where a front cutting through the inside
    // (Euclidean distance, the chord) would reach 0.24 farther (8 voxels).
    openvdb::initialize();
    const float h = 0.03f;
    const std::vector<Eigen::Vector3f> points = test::sampleFibonacciSphere(40'000);
    ShellOptions shellOptions;
    shellOptions.voxelSize = h;
    const openvdb::MaskGrid::Ptr shell = buildShell(points, shellOptions);
    const NeighborIndex index(points);
    const auto field = extendPointValues(*buildNearestSampleGrid(*shell, index),
                                         std::vector<float>(points.size(), 0.f), "curvature");
    FrontOptions options;
    FrontPropagator engine(shell, field, options);
    const Eigen::Vector3f pole(0.f, 0.f, 1.f);
    engine.addSeed(pole);
    for (int s = 0; s < 100; ++s) ASSERT_TRUE(engine.step());

    const float radius =
        (options.seedRadius + options.speedScale * static_cast<float>(engine.time())) * h;
    ASSERT_GT(radius, 1.4f);
    const std::vector<std::int32_t> labels = engine.labelPoints(points);
    float farthestLabeled = 0.f, nearestUnlabeled = 10.f;
    for (std::size_t p = 0; p < points.size(); ++p) {
        const float geodesic = std::acos(std::clamp(points[p].dot(pole), -1.f, 1.f));
        if (labels[p] == 0) farthestLabeled = std::max(farthestLabeled, geodesic);
        else nearestUnlabeled = std::min(nearestUnlabeled, geodesic);
    }
    std::printf("cap radius %.2f voxels: labeled up to %.2f, unlabeled from %.2f\n", radius / h,
                farthestLabeled / h, nearestUnlabeled / h);
    // A cap: labeled and unlabeled points meet along one circle of latitude.
    EXPECT_LT(farthestLabeled - nearestUnlabeled, h);
    // Of the geodesic radius (measured: 2.2 voxels, 4% behind; the shell's
    // curved walls slow the first-order scheme), not of the chord's
    // 2 asin(radius / 2), 7.7 voxels ahead.
    EXPECT_NEAR(0.5f * (farthestLabeled + nearestUnlabeled), radius, 3 * h);
}

TEST(FrontPropagation, MatchesTheEikonalArrivalTimesWithinTwoVoxels)
{
    // Curvature rising along x: with the Global law (m, M = 50th and 90th
    // percentiles) the front runs at full speed for x < 0 and slows down to a
    // stop near x = 0.8, so the speed varies over most of the patch.
    const float h = 0.02f;
    const Scene scene = flatScene(h, [](const Eigen::Vector3f& p) { return 0.5f * (p.x() + 1.f); });
    FrontOptions options;
    options.law.normalization = SpeedNormalization::Global;
    FrontPropagator engine(scene.shell, scene.field, options);
    const Eigen::Vector3f seed(-0.4f, 0.1f, 0.f);
    engine.addSeed(seed);
    ArrivalTimeOptions oracleOptions;
    oracleOptions.speedScale = options.speedScale;
    oracleOptions.seedRadius = options.seedRadius;
    const ArrivalTimes oracle = computeArrivalTimes(*scene.shell, *engine.speed(), {seed}, oracleOptions);

    for (int checkpoint = 1; checkpoint <= 4; ++checkpoint) {
        for (int s = 0; s < 40; ++s) engine.step();
        const float t = static_cast<float>(engine.time());
        const auto pde = voxelsWhere(*engine.owners(), [](std::int32_t owner) { return owner == 0; });
        const auto eikonal = voxelsWhere(*oracle.time, [t](float arrival) { return arrival <= t; });
        ASSERT_GT(pde->activeVoxelCount(), 100u);
        EXPECT_EQ(voxelsBeyond(*pde, *eikonal, 2), 0u) << "at t = " << t;
        EXPECT_EQ(voxelsBeyond(*eikonal, *pde, 2), 0u) << "at t = " << t;
    }
}

/// A flat patch with a disc of radius 0.35 around @a slowSeed where the
/// field gives a fifth of full speed under the default (Fixed) law.
Scene slowDiscScene(float h, const Eigen::Vector3f& slowSeed)
{
    const float c = 0.14f;
    const SpeedLaw law;
    const float slow = normalizedSpeed(c, law.lowValue, law.highValue, law);
    EXPECT_GT(slow, 0.1f);
    EXPECT_LT(slow, 0.3f);
    return flatScene(h, [=](const Eigen::Vector3f& p) { return (p - slowSeed).norm() < 0.35f ? c : 0.f; });
}

TEST(FrontPropagation, AFrontMuchSlowerThanTheOtherMovesLessOftenAndStillMatchesTheOracle)
{
    // Two fronts: one on a flat region at full speed, one in the slow disc.
    // The slow one may wait between moves; both must still follow the
    // oracle's competing fronts within two voxels.
    const float h = 0.02f;
    const Eigen::Vector3f fastSeed(-0.5f, 0.f, 0.f), slowSeed(0.45f, 0.f, 0.f);
    const FrontOptions options;
    const Scene scene = slowDiscScene(h, slowSeed);
    FrontPropagator engine(scene.shell, scene.field, options);
    engine.addSeed(fastSeed);
    engine.addSeed(slowSeed);
    ArrivalTimeOptions oracleOptions;
    oracleOptions.speedScale = options.speedScale;
    oracleOptions.seedRadius = options.seedRadius;
    const ArrivalTimes oracle =
        computeArrivalTimes(*scene.shell, *engine.speed(), {fastSeed, slowSeed}, oracleOptions);

    for (int checkpoint = 1; checkpoint <= 3; ++checkpoint) {
        for (int s = 0; s < 30; ++s) engine.step();
        const float t = static_cast<float>(engine.time());
        for (std::int32_t front = 0; front < 2; ++front) {
            const auto pde = voxelsWhere(*engine.owners(), [front](std::int32_t o) { return o == front; });
            auto eikonal = voxelsWhere(*oracle.time, [t](float arrival) { return arrival <= t; });
            eikonal->tree().topologyIntersection(
                voxelsWhere(*oracle.label, [front](std::int32_t l) { return l == front; })->tree());
            ASSERT_GT(pde->activeVoxelCount(), 50u) << "front " << front;
            EXPECT_EQ(voxelsBeyond(*pde, *eikonal, 2), 0u) << "front " << front << " at t = " << t;
            EXPECT_EQ(voxelsBeyond(*eikonal, *pde, 2), 0u) << "front " << front << " at t = " << t;
        }
    }
    const FrontReport& fast = engine.reports()[0];
    const FrontReport& crawling = engine.reports()[1];
    EXPECT_EQ(fast.moves, fast.steps);
    EXPECT_LT(crawling.moves, crawling.steps / 2);
    EXPECT_GT(crawling.moves, 0);
}

TEST(FrontPropagation, FrontsThatWaitGiveTheSameResultWithOneAndTwoThreads)
{
    const float h = 0.02f;
    const Eigen::Vector3f fastSeed(-0.5f, 0.f, 0.f), slowSeed(0.45f, 0.f, 0.f);
    const Scene scene = slowDiscScene(h, slowSeed);
    const auto runWith = [&](int threads) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                  static_cast<std::size_t>(threads));
        FrontPropagator engine(scene.shell, scene.field, FrontOptions{});
        engine.addSeed(fastSeed);
        engine.addSeed(slowSeed);
        engine.run();
        std::vector<std::int32_t> owners;
        for (auto voxel = engine.owners()->cbeginValueOn(); voxel; ++voxel) owners.push_back(*voxel);
        EXPECT_LT(engine.reports()[1].moves, engine.reports()[1].steps); // it did wait
        const FrontStatistics& s = engine.statistics();
        return std::make_tuple(engine.labelPoints(scene.points), owners, engine.reports()[1].moves,
                               s.steps, s.advectedVoxels, s.outsideVoxels, s.otherFrontVoxels);
    };
    EXPECT_EQ(runWith(1), runWith(2));
}

TEST(FrontPropagation, FrontNeverLeavesTheShell)
{
    const Scene scene = flatScene(0.02f);
    FrontPropagator engine(scene.shell, scene.field, FrontOptions{});
    engine.addSeed(Eigen::Vector3f(0.5f, -0.5f, 0.f));
    for (int s = 0; s < 50; ++s) engine.step();
    auto band = voxelsWhere(*engine.front(0), [](float) { return true; });
    band->tree().topologyDifference(scene.shell->tree());
    EXPECT_EQ(band->activeVoxelCount(), 0u);
    auto owned = voxelsWhere(*engine.owners(), [](std::int32_t owner) { return owner >= 0; });
    owned->tree().topologyDifference(scene.shell->tree());
    EXPECT_EQ(owned->activeVoxelCount(), 0u);
}

TEST(FrontPropagation, TwoFrontsMeetHalfwayAndNeverShareAPoint)
{
    const float h = 0.02f;
    const Scene scene = flatScene(h);
    FrontPropagator engine(scene.shell, scene.field, FrontOptions{});
    engine.addSeed(Eigen::Vector3f(-0.5f, 0.f, 0.f));
    engine.addSeed(Eigen::Vector3f(0.5f, 0.f, 0.f));
    engine.run();
    for (const FrontReport& report : engine.reports()) {
        EXPECT_NE(report.reason, FrontStop::StepLimit);
        EXPECT_NE(report.reason, FrontStop::Running);
    }
    const std::vector<std::int32_t> labels = engine.labelPoints(scene.points);
    for (std::size_t p = 0; p < scene.points.size(); ++p) {
        const float x = scene.points[p].x();
        if (x < -1.5f * h) {
            EXPECT_EQ(labels[p], 0) << "x = " << x;
        } else if (x > 1.5f * h) {
            EXPECT_EQ(labels[p], 1) << "x = " << x;
        }
    }
    // Each front's band runs on into the other's voxels, where its speed is
    // 0; the counts split the band by Phi and owner at each step's start.
    const FrontStatistics& statistics = engine.statistics();
    EXPECT_GT(statistics.otherFrontVoxels, 0u);
    EXPECT_LT(statistics.otherFrontVoxels, statistics.advectedVoxels);
    EXPECT_GT(statistics.outsideVoxels, 0u);
    EXPECT_GT(statistics.deepInsideVoxels, 0u);
    EXPECT_LE(statistics.outsideVoxels + statistics.deepInsideVoxels, statistics.advectedVoxels);
    for (double seconds : {statistics.advectionSeconds, statistics.bandRebuildSeconds,
                           statistics.trimSeconds, statistics.claimSeconds}) {
        EXPECT_GT(seconds, 0.0);
    }
    // Owned voxels are disjoint by construction; each point has one label.
    const auto first = voxelsWhere(*engine.owners(), [](std::int32_t o) { return o == 0; });
    const auto second = voxelsWhere(*engine.owners(), [](std::int32_t o) { return o == 1; });
    EXPECT_EQ(first->activeVoxelCount() + second->activeVoxelCount(),
              voxelsWhere(*engine.owners(), [](std::int32_t o) { return o >= 0; })->activeVoxelCount());
}

TEST(FrontPropagation, FrontStopsAtAHighCurvatureStripe)
{
    // c = 1 on the stripe 0.2 < x < 0.3, 0 elsewhere: with the default Fixed
    // law (M = 0.25) the stripe has zero speed.
    const float h = 0.02f;
    const Scene scene = flatScene(h, [](const Eigen::Vector3f& p) {
        return (p.x() > 0.2f && p.x() < 0.3f) ? 1.f : 0.f;
    });
    FrontPropagator engine(scene.shell, scene.field, FrontOptions{});
    engine.addSeed(Eigen::Vector3f(-0.5f, 0.f, 0.f));
    engine.run();
    EXPECT_EQ(engine.reports()[0].reason, FrontStop::Stalled);
    EXPECT_TRUE(engine.reports()[0].moved);
    const std::vector<std::int32_t> labels = engine.labelPoints(scene.points);
    for (std::size_t p = 0; p < scene.points.size(); ++p) {
        const float x = scene.points[p].x();
        if (x < 0.2f - 1.5f * h) {
            EXPECT_EQ(labels[p], 0) << "x = " << x;
        } else if (x > 0.2f + 1.5f * h) {
            EXPECT_EQ(labels[p], -1) << "x = " << x;
        }
    }
}

TEST(FrontPropagation, AFrontSeededInAZeroSpeedZoneNeverMoves)
{
    // The stripe of FrontStopsAtAHighCurvatureStripe, 0.2 wide: a front
    // started in its middle stalls where it started, while one started on
    // the flat stalls at the stripe after it moved (alone, so the steps
    // lengthen as it slows: its stop window runs out in fewer steps).
    const float h = 0.02f;
    const Scene scene = flatScene(h, [](const Eigen::Vector3f& p) {
        return (p.x() > 0.1f && p.x() < 0.3f) ? 1.f : 0.f;
    });
    FrontPropagator engine(scene.shell, scene.field, FrontOptions{});
    engine.addSeed(Eigen::Vector3f(0.2f, 0.f, 0.f));
    engine.addSeed(Eigen::Vector3f(-0.5f, 0.f, 0.f));
    engine.run();
    const FrontReport& inside = engine.reports()[0];
    const FrontReport& flat = engine.reports()[1];
    EXPECT_EQ(inside.reason, FrontStop::Stalled);
    EXPECT_FALSE(inside.moved);
    EXPECT_LE(inside.steps, FrontOptions{}.stopWindow);
    EXPECT_EQ(flat.reason, FrontStop::Stalled);
    EXPECT_TRUE(flat.moved);
    EXPECT_GT(flat.steps, inside.steps);
}

/// Labels and owner grid of three fronts on the ramp field with @a threads.
std::pair<std::vector<std::int32_t>, std::vector<std::int32_t>> runWithThreads(int threads)
{
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(threads));
    const Scene scene = flatScene(0.02f, [](const Eigen::Vector3f& p) {
        return std::fabs(std::sin(4.f * p.x()) * std::cos(3.f * p.y()));
    });
    FrontOptions options;
    options.law.normalization = SpeedNormalization::Band;
    FrontPropagator engine(scene.shell, scene.field, options);
    engine.addSeed(Eigen::Vector3f(-0.6f, -0.6f, 0.f));
    engine.addSeed(Eigen::Vector3f(0.6f, -0.2f, 0.f));
    engine.addSeed(Eigen::Vector3f(0.f, 0.7f, 0.f));
    engine.run();
    std::vector<std::int32_t> owners;
    for (auto voxel = engine.owners()->cbeginValueOn(); voxel; ++voxel) owners.push_back(*voxel);
    return {engine.labelPoints(scene.points), owners};
}

TEST(FrontPropagation, SameResultWithOneAndTwoThreads)
{
    const auto one = runWithThreads(1);
    const auto two = runWithThreads(2);
    EXPECT_EQ(one.first, two.first);
    EXPECT_EQ(one.second, two.second);
    std::set<std::int32_t> used(one.first.begin(), one.first.end());
    EXPECT_GE(used.size(), 3u);
}

TEST(FrontPropagation, SpeedRangeIsTheLawsMAndM)
{
    // A field rising along x, so that its quantiles differ from the law's
    // fixed values.
    const Scene scene = flatScene(0.02f, [](const Eigen::Vector3f& p) { return 0.5f * (p.x() + 1.f); });
    FrontOptions options;
    options.law.normalization = SpeedNormalization::Fixed;
    const auto fixed = FrontPropagator(scene.shell, scene.field, options).speedRange();
    ASSERT_TRUE(fixed.has_value());
    EXPECT_EQ(*fixed, std::make_pair(options.law.lowValue, options.law.highValue));

    options.law.normalization = SpeedNormalization::Global;
    const FrontPropagator global(scene.shell, scene.field, options);
    ASSERT_TRUE(global.speedRange().has_value());
    EXPECT_EQ(*global.speedRange(),
              fieldQuantiles(*scene.field, options.law.lowPercentile, options.law.highPercentile));
    EXPECT_EQ(global.speedRange()->first, global.speed()->metaValue<float>("speed_m"));
    EXPECT_EQ(global.speedRange()->second, global.speed()->metaValue<float>("speed_M"));

    options.law.normalization = SpeedNormalization::Band;
    EXPECT_FALSE(FrontPropagator(scene.shell, scene.field, options).speedRange().has_value());
}

TEST(FrontPropagation, RejectsSeedsOutsideTheShellAndBadOptions)
{
    const Scene scene = flatScene(0.02f);
    FrontPropagator engine(scene.shell, scene.field, FrontOptions{});
    EXPECT_THROW(engine.addSeed(Eigen::Vector3f(0.f, 0.f, 0.5f)), ParameterError);
    EXPECT_THROW(engine.addSeed(Eigen::Vector3f(NAN, 0.f, 0.f)), ParameterError);
    FrontOptions bad;
    bad.cfl = 2.f;
    EXPECT_THROW(FrontPropagator(scene.shell, scene.field, bad), ParameterError);
    bad = FrontOptions{};
    bad.halfWidth = 1;
    EXPECT_THROW(FrontPropagator(scene.shell, scene.field, bad), ParameterError);
    bad = FrontOptions{};
    bad.law.floor = 1.5f;
    EXPECT_THROW(FrontPropagator(scene.shell, scene.field, bad), ParameterError);
    // A shell with an active tile: its voxels would hold no band and take
    // no claim, so it is refused rather than skipped.
    const openvdb::MaskGrid::Ptr tiled = scene.shell->deepCopy();
    tiled->tree().addTile(1, openvdb::Coord(1024, 1024, 1024), true, true);
    EXPECT_THROW(FrontPropagator(tiled, scene.field, FrontOptions{}), ParameterError);
}

} // namespace
