// Boundary refinement by minimum cut (paper Eq. 15): exactness of the s-t
// cut, the alpha-expansion for three segments or more, what the stage never
// touches, isolated zones, determinism.
#include <vdbseg/BoundaryCut.h>
#include <vdbseg/Error.h>

#include "SyntheticSurfaces.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>

namespace {

using vdbseg::BoundaryCutOptions;
using vdbseg::BoundaryCutResult;
using vdbseg::IsolatedZonePolicy;
using vdbseg::NeighborGraph;
using vdbseg::ZoneResolution;

/// A cloud with normals, its k-NN graph and labels to complete.
struct CutProblem
{
    std::vector<Eigen::Vector3f> positions;
    std::vector<Eigen::Vector3f> normals;
    NeighborGraph graph;
    std::vector<std::int32_t> labels;

    BoundaryCutResult run(const BoundaryCutOptions& options = {}) const
    {
        return vdbseg::completeLabelsByMinCut(positions, normals, graph, labels, options);
    }
};

NeighborGraph knnGraph(const std::vector<Eigen::Vector3f>& positions, std::size_t k)
{
    const vdbseg::NeighborIndex index(positions);
    return vdbseg::computeKNearestGraph(index, positions, k);
}

/// The rows of @a graph cut to their first @a k entries (the k nearest,
/// as the library's graphs list closest first): the cut's graph before it
/// is symmetrized (BoundaryCutOptions::neighbors).
NeighborGraph firstNeighbors(const NeighborGraph& graph, std::size_t k)
{
    NeighborGraph cut;
    cut.offsets.push_back(0);
    for (std::size_t p = 0; p < graph.size(); ++p) {
        const std::size_t end = graph.offsets[p] + std::min(graph.degree(p), k);
        for (std::size_t e = graph.offsets[p]; e < end; ++e) {
            cut.indices.push_back(graph.indices[e]);
            if (!graph.distances.empty()) cut.distances.push_back(graph.distances[e]);
        }
        cut.offsets.push_back(cut.indices.size());
    }
    return cut;
}

/// Eq. 15 written out independently of the library: the energy of @a labels
/// summed over the undirected edges of the symmetrized cut graph (each row's
/// first @a neighbors entries) with an end in the zone (the unlabeled
/// points), avg d over every edge those rows list.
double referenceEnergy(const CutProblem& problem, const std::vector<std::int32_t>& labels,
                       std::size_t neighbors = BoundaryCutOptions{}.neighbors)
{
    const auto deviation = [&](std::size_t p, std::size_t q) {
        const double cosine = problem.normals[p].normalized().dot(problem.normals[q].normalized());
        return 1.0 - std::clamp(cosine, -1.0, 1.0);
    };
    const NeighborGraph listed = firstNeighbors(problem.graph, neighbors);
    double sum = 0.0;
    for (std::size_t p = 0; p < listed.size(); ++p) {
        for (std::size_t e = listed.offsets[p]; e < listed.offsets[p + 1]; ++e) {
            sum += deviation(p, listed.indices[e]);
        }
    }
    const double mean = sum / static_cast<double>(listed.indices.size());
    const NeighborGraph symmetric = vdbseg::symmetrizeNeighborGraph(listed);
    double energy = 0.0;
    for (std::size_t p = 0; p < symmetric.size(); ++p) {
        for (std::size_t e = symmetric.offsets[p]; e < symmetric.offsets[p + 1]; ++e) {
            const std::size_t q = symmetric.indices[e];
            if (q < p) continue;
            const bool touchesZone = problem.labels[p] < 0 || problem.labels[q] < 0;
            if (touchesZone && labels[p] != labels[q]) energy += 1.0 / (1.0 + deviation(p, q) / mean);
        }
    }
    return energy;
}

/// Two planes meeting at a 90 degree crease along the y axis, sampled on a
/// jittered grid of spacing h in arc length u (crease at u = 0); PCA normals.
/// Points with u <= uLow are labeled 0, u >= uHigh labeled 1, the band
/// between is one zone whose middle is NOT at the crease.
struct Roof
{
    static constexpr float h = 0.02f;
    static constexpr float uLow = -0.8f;
    static constexpr float uHigh = 0.4f;
    CutProblem problem;
    std::vector<float> u;
};

Roof makeRoof()
{
    Roof roof;
    std::mt19937 random(7);
    std::uniform_real_distribution<float> jitter(-0.3f * Roof::h, 0.3f * Roof::h);
    const float s = std::sqrt(0.5f);
    for (int i = 0; i < 140; ++i) {
        for (int j = 0; j < 50; ++j) {
            const float u = -1.4f + (static_cast<float>(i) + 0.5f) * Roof::h + jitter(random);
            const float y = (static_cast<float>(j) + 0.5f) * Roof::h + jitter(random);
            roof.problem.positions.emplace_back(u * s, y, -std::abs(u) * s);
            roof.u.push_back(u);
            roof.problem.labels.push_back(u <= Roof::uLow ? 0 : u >= Roof::uHigh ? 1 : -1);
        }
    }
    roof.problem.graph = knnGraph(roof.problem.positions, 12);
    std::vector<float> variation;
    vdbseg::test::estimatePcaNormals(roof.problem.positions, roof.problem.graph,
                                     [](const Eigen::Vector3f&) { return Eigen::Vector3f(0.f, 0.f, 1.f); },
                                     roof.problem.normals, variation);
    return roof;
}

TEST(SymmetrizeNeighborGraph, IsSymmetricDeduplicatedAndKeepsEveryEdge)
{
    const vdbseg::test::SyntheticSurface cube = vdbseg::test::sampleCubeSurface(12, 0.3f, 3);
    const NeighborGraph knn = knnGraph(cube.positions, 8);
    const NeighborGraph symmetric = vdbseg::symmetrizeNeighborGraph(knn);
    ASSERT_EQ(symmetric.size(), knn.size());
    std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
    for (std::uint32_t p = 0; p < symmetric.size(); ++p) {
        for (std::size_t e = symmetric.offsets[p]; e < symmetric.offsets[p + 1]; ++e) {
            EXPECT_NE(symmetric.indices[e], p);
            EXPECT_TRUE(edges.emplace(p, symmetric.indices[e]).second) << "duplicate " << p;
            if (e > symmetric.offsets[p]) {
                EXPECT_LE(symmetric.distances[e - 1], symmetric.distances[e]);
            }
            EXPECT_FLOAT_EQ(symmetric.distances[e],
                            (cube.positions[p] - cube.positions[symmetric.indices[e]]).norm());
        }
    }
    for (const auto& [p, q] : edges) {
        EXPECT_TRUE(edges.count({q, p})) << p << "-" << q;
    }
    for (std::uint32_t p = 0; p < knn.size(); ++p) {
        for (std::size_t e = knn.offsets[p]; e < knn.offsets[p + 1]; ++e) {
            EXPECT_TRUE(edges.count({p, knn.indices[e]}));
        }
    }
    // A k-NN graph is not symmetric, so the union is strictly larger.
    EXPECT_GT(symmetric.indices.size(), knn.indices.size());
    EXPECT_EQ(vdbseg::symmetrizeNeighborGraph(symmetric).indices, symmetric.indices);
}

TEST(SymmetrizeNeighborGraph, DropsRepeatsAndSelfLoops)
{
    // Point 0 lists 1 twice and itself; 2 lists 1; 1 lists nobody.
    NeighborGraph graph;
    graph.offsets = {0, 3, 3, 4};
    graph.indices = {1, 0, 1, 1};
    graph.distances = {2.f, 0.f, 2.f, 1.f};
    const NeighborGraph symmetric = vdbseg::symmetrizeNeighborGraph(graph);
    EXPECT_EQ(symmetric.offsets, (std::vector<std::size_t>{0, 1, 3, 4}));
    EXPECT_EQ(symmetric.indices, (std::vector<std::uint32_t>{1, 2, 0, 1})); // row 1 closest first
    EXPECT_EQ(symmetric.distances, (std::vector<float>{2.f, 1.f, 2.f, 1.f}));
}

TEST(SymmetrizeNeighborGraph, RejectsMalformedGraphs)
{
    NeighborGraph graph;
    graph.offsets = {0, 1, 2};
    graph.indices = {1, 2};
    graph.distances = {1.f, 1.f};
    EXPECT_THROW(vdbseg::symmetrizeNeighborGraph(graph), vdbseg::InputError);
    graph.indices = {1, 0};
    graph.distances = {1.f};
    EXPECT_THROW(vdbseg::symmetrizeNeighborGraph(graph), vdbseg::InputError);
}

TEST(BoundaryCut, TwoPlanesAreCutAlongTheCrease)
{
    const Roof roof = makeRoof();
    const BoundaryCutResult result = roof.problem.run();
    const auto& statistics = result.statistics;
    ASSERT_EQ(statistics.zones.size(), 1u);
    EXPECT_EQ(statistics.zones[0].resolution, ZoneResolution::MinCut);
    EXPECT_EQ(statistics.zones[0].touchingSegments, (std::vector<std::int32_t>{0, 1}));
    EXPECT_EQ(statistics.unlabeledAfter, 0u);
    EXPECT_EQ(statistics.zonesByTouchingCount, (std::vector<std::size_t>{0, 0, 1}));

    // The zone's middle is at u = -0.2; the cut must follow the normals to
    // the crease at u = 0 instead. Every point farther than one grid spacing
    // from the crease is on its own side.
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < roof.u.size(); ++i) {
        const std::int32_t expected = roof.u[i] < 0.f ? 0 : 1;
        if (std::abs(roof.u[i]) > Roof::h) {
            EXPECT_EQ(result.labels[i], expected) << "u = " << roof.u[i];
        }
        wrong += result.labels[i] != expected;
    }
    // At most the points within one spacing of the crease (2 rows of 50).
    EXPECT_LE(wrong, 100u);
    EXPECT_NEAR(statistics.totalCutCost, referenceEnergy(roof.problem, result.labels), 1e-9);

    // The cut's graph is the rows' first BoundaryCutOptions::neighbors
    // entries (8 of the 12 here), or the whole rows with 0.
    BoundaryCutOptions wholeRows;
    wholeRows.neighbors = 0;
    const BoundaryCutResult whole = roof.problem.run(wholeRows);
    const std::size_t all = std::numeric_limits<std::size_t>::max();
    EXPECT_NEAR(whole.statistics.totalCutCost, referenceEnergy(roof.problem, whole.labels, all), 1e-9);
    EXPECT_GT(std::abs(whole.statistics.totalCutCost - statistics.totalCutCost), 1e-3);
}

/// The cube with face labels away from the edges; face f is left unlabeled
/// within bandOf(f) of its border, so the zones' middles are not the edges.
CutProblem makeCubeProblem(const vdbseg::test::SyntheticSurface& cube)
{
    CutProblem problem;
    problem.positions = cube.positions;
    problem.graph = knnGraph(cube.positions, 12);
    std::vector<float> variation;
    vdbseg::test::estimatePcaNormals(problem.positions, problem.graph,
                                     [](const Eigen::Vector3f& p) { return p; }, problem.normals, variation);
    for (std::size_t i = 0; i < cube.positions.size(); ++i) {
        const float band = 0.15f + 0.06f * static_cast<float>(cube.part[i]);
        problem.labels.push_back(cube.creaseDistance[i] > band ? cube.part[i] : -1);
    }
    return problem;
}

TEST(BoundaryCut, CubeCornerThreeSegmentsByAlphaExpansion)
{
    // The octant x, y, z > 0: parts of faces +x (1), +y (3), +z (5) around
    // the corner (1, 1, 1), with open borders on the coordinate planes.
    const vdbseg::test::SyntheticSurface cube = vdbseg::test::sampleCubeSurface(40, 0.3f, 11);
    vdbseg::test::SyntheticSurface corner;
    for (std::size_t i = 0; i < cube.positions.size(); ++i) {
        const Eigen::Vector3f& p = cube.positions[i];
        if (p.minCoeff() <= 0.f) continue;
        corner.positions.push_back(p);
        corner.part.push_back(cube.part[i]);
        // Distance to the corner's edges only: the open borders do not count.
        float distance = 2.f;
        for (int axis = 0; axis < 3; ++axis) {
            if (p[axis] != 1.f) distance = std::min(distance, 1.f - p[axis]);
        }
        corner.creaseDistance.push_back(distance);
    }
    const CutProblem problem = makeCubeProblem(corner);
    const BoundaryCutResult result = problem.run();
    const auto& statistics = result.statistics;
    ASSERT_EQ(statistics.zones.size(), 1u);
    const vdbseg::BoundaryZone& zone = statistics.zones[0];
    EXPECT_EQ(zone.touchingSegments, (std::vector<std::int32_t>{1, 3, 5}));
    EXPECT_EQ(zone.resolution, ZoneResolution::AlphaExpansion);
    EXPECT_TRUE(zone.converged);
    EXPECT_GE(zone.expansionCycles, 2); // at least one cycle that lowered, one that did not
    EXPECT_EQ(statistics.unlabeledAfter, 0u);

    const float spacing = 2.f / 40.f;
    for (std::size_t i = 0; i < corner.positions.size(); ++i) {
        if (corner.creaseDistance[i] > spacing) {
            EXPECT_EQ(result.labels[i], corner.part[i]) << i;
        }
    }
    EXPECT_NEAR(zone.cutCost, referenceEnergy(problem, result.labels), 1e-9);
}

TEST(BoundaryCut, WholeCubeSixSegmentZoneFollowsTheEdges)
{
    const vdbseg::test::SyntheticSurface cube = vdbseg::test::sampleCubeSurface(30, 0.3f, 5);
    const CutProblem problem = makeCubeProblem(cube);
    const BoundaryCutResult result = problem.run();
    ASSERT_EQ(result.statistics.zones.size(), 1u);
    EXPECT_EQ(result.statistics.zones[0].touchingSegments.size(), 6u);
    EXPECT_EQ(result.statistics.zones[0].resolution, ZoneResolution::AlphaExpansion);
    const float spacing = 2.f / 30.f;
    for (std::size_t i = 0; i < cube.positions.size(); ++i) {
        if (cube.creaseDistance[i] > spacing) {
            EXPECT_EQ(result.labels[i], cube.part[i]) << i;
        }
    }
}

/// The cube problem with, in addition, random unlabeled discs inside the
/// faces: many zones of one segment besides the edge zone.
CutProblem makeHoledCubeProblem()
{
    const vdbseg::test::SyntheticSurface cube = vdbseg::test::sampleCubeSurface(30, 0.3f, 9);
    CutProblem problem = makeCubeProblem(cube);
    std::mt19937 random(21);
    std::uniform_int_distribution<std::size_t> pick(0, cube.positions.size() - 1);
    for (int hole = 0; hole < 60; ++hole) {
        const Eigen::Vector3f centre = cube.positions[pick(random)];
        for (std::size_t i = 0; i < cube.positions.size(); ++i) {
            if ((cube.positions[i] - centre).norm() < 0.08f) problem.labels[i] = -1;
        }
    }
    return problem;
}

TEST(BoundaryCut, LabeledPointsNeverChangeAndEveryPointGetsALabel)
{
    const CutProblem problem = makeHoledCubeProblem();
    const BoundaryCutResult result = problem.run();
    const auto& byCount = result.statistics.zonesByTouchingCount;
    // 60 holes, many merged into the edge band: 15 one-segment zones and
    // the six-segment band with this data.
    EXPECT_GT(result.statistics.zones.size(), 10u);
    EXPECT_GT(byCount.at(1), 5u);
    EXPECT_EQ(byCount.size(), 7u);
    EXPECT_EQ(byCount.back(), 1u);
    std::size_t unlabeled = 0;
    for (std::size_t i = 0; i < problem.labels.size(); ++i) {
        if (problem.labels[i] >= 0) {
            EXPECT_EQ(result.labels[i], problem.labels[i]) << i;
        }
        EXPECT_GE(result.labels[i], 0) << i;
        unlabeled += problem.labels[i] < 0;
    }
    EXPECT_EQ(result.statistics.unlabeledBefore, unlabeled);
    EXPECT_EQ(result.statistics.unlabeledAfter, 0u);
    std::size_t reported = 0;
    for (const vdbseg::BoundaryZone& zone : result.statistics.zones) {
        std::size_t assigned = 0;
        for (const vdbseg::LabelShare& share : zone.assigned) assigned += share.points;
        EXPECT_EQ(assigned, zone.pointCount);
        reported += zone.pointCount;
        if (zone.resolution == ZoneResolution::SingleSegment) {
            EXPECT_EQ(zone.cutCost, 0.0);
        }
    }
    EXPECT_EQ(reported, unlabeled);
    EXPECT_NEAR(result.statistics.totalCutCost, referenceEnergy(problem, result.labels), 1e-9);
}

TEST(BoundaryCut, KeepUnlabeledChangesNothingButReportsZones)
{
    const CutProblem problem = makeHoledCubeProblem();
    BoundaryCutOptions options;
    options.keepUnlabeled = true;
    const BoundaryCutResult result = problem.run(options);
    EXPECT_EQ(result.labels, problem.labels);
    EXPECT_GT(result.statistics.zones.size(), 10u);
    EXPECT_EQ(result.statistics.unlabeledAfter, result.statistics.unlabeledBefore);
    for (const vdbseg::BoundaryZone& zone : result.statistics.zones) {
        EXPECT_EQ(zone.resolution, ZoneResolution::Unresolved);
        EXPECT_FALSE(zone.touchingSegments.empty());
    }
}

TEST(BoundaryCut, SameResultWhateverTheThreadCount)
{
    const CutProblem problem = makeHoledCubeProblem();
    std::vector<BoundaryCutResult> results;
    for (int threads : {1, 2, 4}) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        results.push_back(problem.run());
    }
    for (std::size_t r = 1; r < results.size(); ++r) {
        EXPECT_EQ(results[r].labels, results[0].labels);
        EXPECT_EQ(results[r].statistics.totalCutCost, results[0].statistics.totalCutCost);
        EXPECT_EQ(results[r].statistics.meanNormalDeviation, results[0].statistics.meanNormalDeviation);
        ASSERT_EQ(results[r].statistics.zones.size(), results[0].statistics.zones.size());
        for (std::size_t z = 0; z < results[0].statistics.zones.size(); ++z) {
            EXPECT_EQ(results[r].statistics.zones[z].cutCost, results[0].statistics.zones[z].cutCost);
            EXPECT_EQ(results[r].statistics.zones[z].maxFlows, results[0].statistics.zones[z].maxFlows);
        }
    }
}

TEST(BoundaryCut, MovesSolvedAheadGiveTheSequentialResult)
{
    // One six-segment zone and nothing else to do: with more than one
    // thread the idle ones solve the coming expansions from the current
    // labels, and those of a move that lowers the energy must be dropped.
    // Every figure of the run equals the one-thread run's.
    const vdbseg::test::SyntheticSurface cube = vdbseg::test::sampleCubeSurface(30, 0.3f, 5);
    const CutProblem problem = makeCubeProblem(cube);
    std::vector<BoundaryCutResult> results;
    for (int threads : {1, 2, 4}) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        results.push_back(problem.run());
    }
    const vdbseg::BoundaryZone& sequential = results[0].statistics.zones.at(0);
    ASSERT_EQ(sequential.resolution, ZoneResolution::AlphaExpansion);
    EXPECT_GT(sequential.maxFlows, 6); // more than one cycle: some moves lowered nothing
    for (std::size_t r = 1; r < results.size(); ++r) {
        EXPECT_EQ(results[r].labels, results[0].labels);
        const vdbseg::BoundaryZone& zone = results[r].statistics.zones.at(0);
        EXPECT_EQ(zone.cutCost, sequential.cutCost);
        EXPECT_EQ(zone.maxFlows, sequential.maxFlows);
        EXPECT_EQ(zone.expansionCycles, sequential.expansionCycles);
        EXPECT_EQ(zone.converged, sequential.converged);
    }
}

/// Two unit squares far apart: the first labeled 0 on its left half, 4 on
/// its right; the second carries no label at all.
CutProblem makeTwoPieces()
{
    CutProblem problem;
    for (int piece = 0; piece < 2; ++piece) {
        for (int i = 0; i < 20; ++i) {
            for (int j = 0; j < 20; ++j) {
                problem.positions.emplace_back(static_cast<float>(i) * 0.05f + 10.f * static_cast<float>(piece),
                                               static_cast<float>(j) * 0.05f, 0.f);
                problem.normals.emplace_back(0.f, 0.f, 1.f);
                problem.labels.push_back(piece == 1 ? -1 : i < 5 ? 0 : i >= 15 ? 4 : -1);
            }
        }
    }
    problem.graph = knnGraph(problem.positions, 8);
    return problem;
}

TEST(BoundaryCut, IsolatedZonesFollowThePolicy)
{
    const CutProblem problem = makeTwoPieces();
    const auto labelsOfPiece = [](const BoundaryCutResult& result, int piece) {
        return std::set<std::int32_t>(result.labels.begin() + piece * 400, result.labels.begin() + (piece + 1) * 400);
    };

    const BoundaryCutResult asNew = problem.run();
    ASSERT_EQ(asNew.statistics.zones.size(), 2u);
    EXPECT_EQ(asNew.statistics.zones[1].resolution, ZoneResolution::NewSegment);
    EXPECT_EQ(asNew.statistics.zonesByTouchingCount, (std::vector<std::size_t>{1, 0, 1}));
    EXPECT_EQ(asNew.statistics.newSegments, 1u);
    EXPECT_EQ(labelsOfPiece(asNew, 1), std::set<std::int32_t>{5}); // 1 + the largest label
    EXPECT_EQ(labelsOfPiece(asNew, 0), (std::set<std::int32_t>{0, 4}));

    BoundaryCutOptions options;
    options.isolatedZones = IsolatedZonePolicy::NearestSegment;
    const BoundaryCutResult asNearest = problem.run(options);
    EXPECT_EQ(asNearest.statistics.zones[1].resolution, ZoneResolution::NearestSegment);
    EXPECT_EQ(labelsOfPiece(asNearest, 1), std::set<std::int32_t>{4}); // label 4 is on the near side
    EXPECT_EQ(asNearest.statistics.newSegments, 0u);

    options.isolatedZones = IsolatedZonePolicy::KeepUnlabeled;
    const BoundaryCutResult kept = problem.run(options);
    EXPECT_EQ(labelsOfPiece(kept, 1), std::set<std::int32_t>{-1});
    EXPECT_EQ(kept.statistics.unlabeledAfter, 400u);
    EXPECT_EQ(kept.statistics.zones[1].resolution, ZoneResolution::Unresolved);

    // Nothing labeled anywhere: each piece is a new segment, under either
    // of the first two policies.
    CutProblem blank = problem;
    std::fill(blank.labels.begin(), blank.labels.end(), -1);
    options.isolatedZones = IsolatedZonePolicy::NearestSegment;
    const BoundaryCutResult fresh = blank.run(options);
    EXPECT_EQ(labelsOfPiece(fresh, 0), std::set<std::int32_t>{0});
    EXPECT_EQ(labelsOfPiece(fresh, 1), std::set<std::int32_t>{1});
}

/// A random tiny problem: @a zoneSize unlabeled points 0.. and a rim of
/// points labeled 0 .. segments-1, random edges and normals.
CutProblem makeTinyProblem(std::size_t zoneSize, int segments, unsigned seed)
{
    std::mt19937 random(seed);
    std::normal_distribution<float> gaussian;
    const std::size_t rimSize = 2 * static_cast<std::size_t>(segments);
    const std::size_t n = zoneSize + rimSize;
    CutProblem problem;
    for (std::size_t i = 0; i < n; ++i) {
        problem.positions.emplace_back(static_cast<float>(i), 0.f, 0.f);
        problem.normals.push_back(Eigen::Vector3f(gaussian(random), gaussian(random), 1.5f).normalized());
        problem.labels.push_back(i < zoneSize ? -1 : static_cast<std::int32_t>((i - zoneSize) % segments));
    }
    // A chain through the zone keeps it connected; random extra edges, and
    // every rim point tied to two zone points.
    std::vector<std::vector<std::uint32_t>> rows(n);
    for (std::uint32_t i = 1; i < zoneSize; ++i) rows[i].push_back(i - 1);
    std::uniform_int_distribution<std::uint32_t> zonePoint(0, static_cast<std::uint32_t>(zoneSize - 1));
    for (std::size_t extra = 0; extra < zoneSize; ++extra) {
        const std::uint32_t a = zonePoint(random), b = zonePoint(random);
        if (a != b) rows[a].push_back(b);
    }
    for (std::size_t r = zoneSize; r < n; ++r) {
        rows[r].push_back(zonePoint(random));
        rows[r].push_back(zonePoint(random));
    }
    problem.graph.offsets.push_back(0);
    for (const auto& row : rows) {
        for (std::uint32_t q : row) {
            problem.graph.indices.push_back(q);
            problem.graph.distances.push_back(1.f);
        }
        problem.graph.offsets.push_back(problem.graph.indices.size());
    }
    return problem;
}

/// Minimum of referenceEnergy over every labeling of the zone with labels
/// 0 .. segments-1 (segments^zoneSize of them).
double bruteForceMinimum(const CutProblem& problem, std::size_t zoneSize, int segments)
{
    std::vector<std::int32_t> labels = problem.labels;
    std::fill(labels.begin(), labels.begin() + static_cast<std::ptrdiff_t>(zoneSize), 0);
    double best = std::numeric_limits<double>::infinity();
    for (;;) {
        best = std::min(best, referenceEnergy(problem, labels));
        std::size_t digit = 0;
        while (digit < zoneSize && ++labels[digit] == segments) labels[digit++] = 0;
        if (digit == zoneSize) return best;
    }
}

TEST(BoundaryCut, MaxFlowEqualsTheBruteForceMinimumOnTinyGraphs)
{
    for (unsigned seed = 1; seed <= 5; ++seed) {
        const CutProblem problem = makeTinyProblem(12, 2, seed);
        const BoundaryCutResult result = problem.run();
        ASSERT_EQ(result.statistics.zones.size(), 1u);
        ASSERT_EQ(result.statistics.zones[0].resolution, ZoneResolution::MinCut);
        const double minimum = bruteForceMinimum(problem, 12, 2);
        EXPECT_NEAR(result.statistics.totalCutCost, minimum, 1e-9) << "seed " << seed;
        EXPECT_NEAR(referenceEnergy(problem, result.labels), minimum, 1e-9) << "seed " << seed;
    }
}

TEST(BoundaryCut, AlphaExpansionIsWithinItsBoundOnTinyGraphs)
{
    int optimal = 0;
    for (unsigned seed = 1; seed <= 6; ++seed) {
        const CutProblem problem = makeTinyProblem(8, 3, seed);
        const BoundaryCutResult result = problem.run();
        ASSERT_EQ(result.statistics.zones[0].resolution, ZoneResolution::AlphaExpansion);
        const double minimum = bruteForceMinimum(problem, 8, 3);
        const double energy = referenceEnergy(problem, result.labels);
        EXPECT_NEAR(result.statistics.totalCutCost, energy, 1e-9);
        EXPECT_LE(energy, 2.0 * minimum + 1e-9) << "seed " << seed; // the Potts guarantee
        optimal += energy <= minimum + 1e-9;
    }
    // The factor 2 is a worst case; on such small problems the local
    // minimum is nearly always the global one.
    EXPECT_GE(optimal, 5);
}

TEST(BoundaryCut, AlphaExpansionEndsWhereNoExpansionLowersTheEnergy)
{
    // Every move reuses the zone's flow graph with new capacities: a term
    // left over from an earlier move would leave a labeling that some
    // expansion still improves. Try them all: 3 segments times
    // 2^8 subsets of the zone switching to each.
    constexpr std::size_t kZone = 8;
    for (unsigned seed = 1; seed <= 6; ++seed) {
        const CutProblem problem = makeTinyProblem(kZone, 3, seed);
        const BoundaryCutResult result = problem.run();
        ASSERT_EQ(result.statistics.zones[0].resolution, ZoneResolution::AlphaExpansion);
        ASSERT_TRUE(result.statistics.zones[0].converged);
        const double energy = referenceEnergy(problem, result.labels);
        for (std::int32_t alpha = 0; alpha < 3; ++alpha) {
            for (unsigned subset = 1; subset < (1u << kZone); ++subset) {
                std::vector<std::int32_t> moved = result.labels;
                for (std::size_t p = 0; p < kZone; ++p) {
                    if (subset & (1u << p)) moved[p] = alpha;
                }
                EXPECT_GE(referenceEnergy(problem, moved), energy - 1e-9)
                    << "seed " << seed << ", alpha " << alpha << ", subset " << subset;
            }
        }
    }
}

TEST(BoundaryCut, OneSegmentZoneTakesIt)
{
    CutProblem problem = makeTwoPieces();
    problem.positions.resize(400);
    problem.normals.resize(400);
    problem.labels.assign(400, 2);
    for (int i = 150; i < 170; ++i) problem.labels[static_cast<std::size_t>(i)] = -1;
    problem.graph = knnGraph(problem.positions, 8);
    const BoundaryCutResult result = problem.run();
    ASSERT_EQ(result.statistics.zones.size(), 1u);
    EXPECT_EQ(result.statistics.zones[0].resolution, ZoneResolution::SingleSegment);
    EXPECT_EQ(result.labels, std::vector<std::int32_t>(400, 2));
    EXPECT_EQ(result.statistics.totalCutCost, 0.0);
}

TEST(BoundaryCut, RejectsBadInput)
{
    const CutProblem good = makeTwoPieces();
    CutProblem bad = good;
    bad.normals.pop_back();
    EXPECT_THROW(bad.run(), vdbseg::ParameterError);
    bad = good;
    bad.labels[3] = -2;
    try {
        bad.run();
        FAIL() << "label -2 accepted";
    } catch (const vdbseg::InputError& error) {
        EXPECT_NE(std::string(error.what()).find("point 3"), std::string::npos) << error.what();
    }
    bad = good;
    bad.normals[7] = Eigen::Vector3f(NAN, 0.f, 0.f);
    EXPECT_THROW(bad.run(), vdbseg::InputError);
    bad.normals[7] = Eigen::Vector3f::Zero();
    EXPECT_THROW(bad.run(), vdbseg::InputError);
    BoundaryCutOptions options;
    options.maxExpansionCycles = 0;
    EXPECT_THROW(good.run(options), vdbseg::ParameterError);
}

TEST(BoundaryCut, EmptyCloudAndNothingToDo)
{
    const CutProblem empty;
    const BoundaryCutResult none = empty.run();
    EXPECT_TRUE(none.labels.empty());
    EXPECT_TRUE(none.statistics.zones.empty());

    CutProblem labeled = makeTwoPieces();
    std::fill(labeled.labels.begin(), labeled.labels.end(), 1);
    const BoundaryCutResult same = labeled.run();
    EXPECT_EQ(same.labels, labeled.labels);
    EXPECT_TRUE(same.statistics.zones.empty());
}

} // namespace
