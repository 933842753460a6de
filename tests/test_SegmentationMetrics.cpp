// Tests of the benchmark measures (SegmentationMetrics.h) and of the
// `vdb_segment eval` command over them.
#include <vdbseg/Error.h>
#include <vdbseg/NeighborIndex.h>
#include <vdbseg/SegmentationMetrics.h>

#include "SyntheticSurfaces.h"
#include "TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using vdbseg::kUnlabeled;
using Labels = std::vector<std::int32_t>;

// ---------------------------------------------------------------------------
// Reference implementations straight from the definitions, by brute force
// over points and pairs, to check the contingency-table code against.

/// Segment ids with every unlabeled point a segment of its own.
std::vector<std::int64_t> segmentIds(const Labels& labels)
{
    std::vector<std::int64_t> ids(labels.size());
    for (std::size_t i = 0; i < labels.size(); ++i) {
        ids[i] = labels[i] == kUnlabeled ? -1 - static_cast<std::int64_t>(i) : labels[i];
    }
    return ids;
}

double bruteForceRandIndexError(const Labels& truth, const Labels& result)
{
    const auto t = segmentIds(truth), r = segmentIds(result);
    std::uint64_t disagreeing = 0, pairs = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
        for (std::size_t j = i + 1; j < t.size(); ++j) {
            disagreeing += (t[i] == t[j]) != (r[i] == r[j]) ? 1 : 0;
            ++pairs;
        }
    }
    return static_cast<double>(static_cast<long double>(disagreeing) / pairs);
}

/// E(S1, S2, p) = |S1(p) \ S2(p)| / |S1(p)| for every point p.
std::vector<double> bruteForceRefinementErrors(const std::vector<std::int64_t>& s1,
                                               const std::vector<std::int64_t>& s2)
{
    std::vector<double> errors(s1.size());
    for (std::size_t p = 0; p < s1.size(); ++p) {
        std::size_t inS1 = 0, outsideS2 = 0;
        for (std::size_t q = 0; q < s1.size(); ++q) {
            if (s1[q] != s1[p]) continue;
            ++inS1;
            outsideS2 += s2[q] != s2[p] ? 1 : 0;
        }
        errors[p] = static_cast<double>(outsideS2) / static_cast<double>(inS1);
    }
    return errors;
}

/// Dh(S1 => S2) = sum over segments of S2 of the points outside their best
/// match in S1.
std::size_t bruteForceDirectionalHamming(const std::vector<std::int64_t>& s1,
                                         const std::vector<std::int64_t>& s2)
{
    std::map<std::int64_t, std::map<std::int64_t, std::size_t>> overlaps; // s2 -> s1 -> count
    for (std::size_t p = 0; p < s1.size(); ++p) ++overlaps[s2[p]][s1[p]];
    std::size_t distance = 0;
    for (const auto& [segment, row] : overlaps) {
        std::size_t size = 0, best = 0;
        for (const auto& [other, count] : row) {
            size += count;
            best = std::max(best, count);
        }
        distance += size - best;
    }
    return distance;
}

Labels randomLabels(std::size_t n, int segments, double unlabeledFraction, unsigned seed)
{
    std::mt19937 random(seed);
    std::uniform_int_distribution<int> label(0, segments - 1);
    std::bernoulli_distribution unlabeled(unlabeledFraction);
    Labels labels(n);
    for (auto& l : labels) l = unlabeled(random) ? kUnlabeled : label(random);
    return labels;
}

/// Points with a hand-made neighbour graph.
struct Chain
{
    std::vector<Eigen::Vector3f> positions;
    vdbseg::NeighborGraph graph{{0}, {}, {}};
};

/// Appends n points at x = 0, 1, ..., n-1 and height y, each joined to the
/// next only (one direction), so that the code must use edges backwards too.
void appendForwardChain(Chain& chain, std::size_t n, float y = 0.f)
{
    const std::size_t first = chain.positions.size();
    for (std::size_t i = 0; i < n; ++i) {
        chain.positions.emplace_back(static_cast<float>(i), y, 0.f);
        if (i + 1 < n) {
            chain.graph.indices.push_back(static_cast<std::uint32_t>(first + i + 1));
            chain.graph.distances.push_back(1.f);
        }
        chain.graph.offsets.push_back(chain.graph.indices.size());
    }
}

Chain forwardChain(std::size_t n)
{
    Chain chain;
    appendForwardChain(chain, n);
    return chain;
}

Labels blocks(std::initializer_list<std::pair<std::int32_t, int>> runs)
{
    Labels labels;
    for (const auto& [label, count] : runs) labels.insert(labels.end(), count, label);
    return labels;
}

// ---------------------------------------------------------------------------
// Region measures.

// T = {0,1,2} {3,4,5}, R = {0,1} {2,3,4,5}. By hand: 15 pairs; truth pairs
// 3+3, result pairs 1+6, cell pairs 1+0+3, so 6+7-2*4 = 5 disagree.
// E(T,R): 1/3, 1/3, 2/3, 0, 0, 0 (sum 4/3); E(R,T): 0, 0, 3/4, 1/4, 1/4, 1/4
// (sum 3/2); pointwise minima 0, 0, 2/3, 0, 0, 0.
// Rm: truth segments keep 2 and 3 of their points: (6-5)/6; Rf: result
// segments keep 2 and 3: (6-5)/6.
TEST(RegionMeasures, HandComputedSixPoints)
{
    const Labels truth{0, 0, 0, 1, 1, 1};
    const Labels result{0, 0, 1, 1, 1, 1};
    const vdbseg::RegionMeasures m = vdbseg::compareRegions(truth, result);
    EXPECT_EQ(m.pointCount, 6u);
    EXPECT_EQ(m.truthSegmentCount, 2u);
    EXPECT_EQ(m.resultSegmentCount, 2u);
    EXPECT_DOUBLE_EQ(m.randIndexError, 5.0 / 15.0);
    EXPECT_DOUBLE_EQ(m.globalConsistencyError, (4.0 / 3.0) / 6.0);
    EXPECT_DOUBLE_EQ(m.localConsistencyError, (2.0 / 3.0) / 6.0);
    EXPECT_DOUBLE_EQ(m.hammingMissingRate, 1.0 / 6.0);
    EXPECT_DOUBLE_EQ(m.hammingFalseAlarmRate, 1.0 / 6.0);
    EXPECT_DOUBLE_EQ(m.hammingDistance, 1.0 / 6.0);
}

// T = {0,1} {2,3}, R = {0} {1 unlabeled} {2,3}. 6 pairs; the pair (0,1) is
// the only disagreement. E(T,R) = 1/2, 1/2, 0, 0 and E(R,T) = 0 everywhere:
// GCE = LCE = 0. Truth segment {0,1} keeps one point: Rm = 1/4; every result
// segment lies inside a truth segment: Rf = 0.
TEST(RegionMeasures, HandComputedWithAnUnlabeledPoint)
{
    const vdbseg::RegionMeasures m = vdbseg::compareRegions({0, 0, 1, 1}, {5, kUnlabeled, 7, 7});
    EXPECT_EQ(m.resultSegmentCount, 2u);
    EXPECT_EQ(m.resultUnlabeledCount, 1u);
    EXPECT_EQ(m.truthUnlabeledCount, 0u);
    EXPECT_DOUBLE_EQ(m.randIndexError, 1.0 / 6.0);
    EXPECT_DOUBLE_EQ(m.globalConsistencyError, 0.0);
    EXPECT_DOUBLE_EQ(m.localConsistencyError, 0.0);
    EXPECT_DOUBLE_EQ(m.hammingMissingRate, 0.25);
    EXPECT_DOUBLE_EQ(m.hammingFalseAlarmRate, 0.0);
    EXPECT_DOUBLE_EQ(m.hammingDistance, 0.125);
}

TEST(RegionMeasures, IdenticalAndRenamedLabelingsScoreZero)
{
    const Labels truth = randomLabels(5000, 12, 0.0, 1);
    Labels renamed(truth.size());
    // A bijection of the labels that also changes their order.
    for (std::size_t i = 0; i < truth.size(); ++i) renamed[i] = 1000 - 37 * truth[i];
    for (const Labels& result : {truth, renamed}) {
        const vdbseg::RegionMeasures m = vdbseg::compareRegions(truth, result);
        EXPECT_EQ(m.randIndexError, 0.0);
        EXPECT_EQ(m.globalConsistencyError, 0.0);
        EXPECT_EQ(m.localConsistencyError, 0.0);
        EXPECT_EQ(m.hammingDistance, 0.0);
        EXPECT_EQ(m.hammingMissingRate, 0.0);
        EXPECT_EQ(m.hammingFalseAlarmRate, 0.0);
        EXPECT_EQ(m.resultSegmentCount, 12u);
    }
}

TEST(RegionMeasures, RefinementHasNoConsistencyErrorNorFalseAlarm)
{
    const Labels truth = randomLabels(3000, 4, 0.0, 2);
    const Labels split = randomLabels(3000, 3, 0.0, 3);
    Labels refined(truth.size());
    for (std::size_t i = 0; i < truth.size(); ++i) refined[i] = truth[i] * 3 + split[i];
    const vdbseg::RegionMeasures m = vdbseg::compareRegions(truth, refined);
    EXPECT_EQ(m.globalConsistencyError, 0.0);
    EXPECT_EQ(m.localConsistencyError, 0.0);
    EXPECT_EQ(m.hammingFalseAlarmRate, 0.0);
    EXPECT_GT(m.hammingMissingRate, 0.5); // each truth part keeps about a third
    EXPECT_GT(m.randIndexError, 0.1);
}

TEST(RegionMeasures, AllUnlabeledIsEveryPairWrongButNoConsistencyError)
{
    const std::size_t n = 1000;
    const vdbseg::RegionMeasures m =
        vdbseg::compareRegions(Labels(n, 3), Labels(n, kUnlabeled));
    EXPECT_EQ(m.resultSegmentCount, 0u);
    EXPECT_EQ(m.resultUnlabeledCount, n);
    EXPECT_DOUBLE_EQ(m.randIndexError, 1.0);
    EXPECT_EQ(m.globalConsistencyError, 0.0);
    EXPECT_EQ(m.localConsistencyError, 0.0);
    EXPECT_DOUBLE_EQ(m.hammingMissingRate, (n - 1.0) / n);
    EXPECT_EQ(m.hammingFalseAlarmRate, 0.0);
}

TEST(RegionMeasures, AgreeWithBruteForceOnRandomLabelings)
{
    unsigned seed = 10;
    for (const int segments : {1, 2, 5, 40}) {
        for (const double unlabeled : {0.0, 0.1, 0.6}) {
            const std::size_t n = 300 + seed;
            const Labels truth = randomLabels(n, segments, unlabeled, seed++);
            const Labels result = randomLabels(n, segments + 1, unlabeled / 2, seed++);
            const vdbseg::RegionMeasures m = vdbseg::compareRegions(truth, result);
            SCOPED_TRACE("segments " + std::to_string(segments) + ", unlabeled " +
                         std::to_string(unlabeled));

            EXPECT_DOUBLE_EQ(m.randIndexError, bruteForceRandIndexError(truth, result));

            const auto t = segmentIds(truth), r = segmentIds(result);
            const std::vector<double> etr = bruteForceRefinementErrors(t, r);
            const std::vector<double> ert = bruteForceRefinementErrors(r, t);
            double sumTR = 0, sumRT = 0, sumMin = 0;
            for (std::size_t p = 0; p < n; ++p) {
                sumTR += etr[p];
                sumRT += ert[p];
                sumMin += std::min(etr[p], ert[p]);
            }
            // Sums of a few hundred doubles: the two orders of summation
            // differ in the last bits only.
            EXPECT_NEAR(m.globalConsistencyError, std::min(sumTR, sumRT) / n, 1e-13);
            EXPECT_NEAR(m.localConsistencyError, sumMin / n, 1e-13);

            const double rm = static_cast<double>(bruteForceDirectionalHamming(r, t)) / n;
            const double rf = static_cast<double>(bruteForceDirectionalHamming(t, r)) / n;
            EXPECT_DOUBLE_EQ(m.hammingMissingRate, rm);
            EXPECT_DOUBLE_EQ(m.hammingFalseAlarmRate, rf);
            EXPECT_DOUBLE_EQ(m.hammingDistance, (rm + rf) / 2);
        }
    }
}

// At 5M points the pair counts (~1.25e13) and squared segment sizes
// (2.5e13) overflow 32 bits; the closed forms below would show it.
TEST(RegionMeasures, ExactAtFiveMillionPoints)
{
    const std::uint64_t n = 5'000'000;
    Labels halves(n, 0);
    std::fill(halves.begin() + n / 2, halves.end(), 1);
    const Labels whole(n, 9);

    const vdbseg::RegionMeasures merged = vdbseg::compareRegions(halves, whole);
    const std::uint64_t pairs = n * (n - 1) / 2, pairsPerHalf = (n / 2) * (n / 2 - 1) / 2;
    EXPECT_DOUBLE_EQ(merged.randIndexError,
                     static_cast<double>(static_cast<long double>(pairs - 2 * pairsPerHalf) / pairs));
    EXPECT_EQ(merged.globalConsistencyError, 0.0);
    EXPECT_EQ(merged.hammingMissingRate, 0.0);
    EXPECT_DOUBLE_EQ(merged.hammingFalseAlarmRate, 0.5);

    const vdbseg::RegionMeasures same = vdbseg::compareRegions(whole, whole);
    EXPECT_EQ(same.randIndexError, 0.0);
    EXPECT_EQ(same.globalConsistencyError, 0.0);
    EXPECT_EQ(same.hammingDistance, 0.0);
}

TEST(RegionMeasures, OnePointIsPerfectAgreement)
{
    const vdbseg::RegionMeasures m = vdbseg::compareRegions({4}, {kUnlabeled});
    EXPECT_EQ(m.randIndexError, 0.0);
    EXPECT_EQ(m.hammingDistance, 0.0);
}

TEST(RegionMeasures, RejectsBadInput)
{
    EXPECT_THROW(vdbseg::compareRegions({0, 1}, {0, 1, 2}), vdbseg::InputError);
    EXPECT_THROW(vdbseg::compareRegions({}, {}), vdbseg::InputError);
    try {
        vdbseg::compareRegions({0, 1, 2}, {0, -3, 2});
        FAIL() << "label -3 accepted";
    } catch (const vdbseg::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("result labels: point 1 has label -3"),
                  std::string::npos)
            << e.what();
    }
}

// ---------------------------------------------------------------------------
// Boundaries and cut discrepancy.

TEST(CutDiscrepancy, BoundaryPointsUseEdgesInBothDirections)
{
    const Chain chain = forwardChain(10);
    const Labels labels = blocks({{0, 5}, {1, 5}});
    EXPECT_EQ(vdbseg::findBoundaryPoints(labels, chain.graph),
              (std::vector<std::uint32_t>{4, 5}));

    // An unlabeled point is a segment of its own: it and its neighbours are
    // boundary points.
    Labels withHole = labels;
    withHole[2] = kUnlabeled;
    EXPECT_EQ(vdbseg::findBoundaryPoints(withHole, chain.graph),
              (std::vector<std::uint32_t>{1, 2, 3, 4, 5}));
}

// Truth boundary {4, 5}; result boundary {6, 7, 8}. Along the chain:
// result -> truth 1, 2, 3 (mean 2); truth -> result 2, 1 (mean 1.5).
// Points 0..9 lie 4.5, 3.5, ..., 0.5 from their centroid: mean radius 2.5.
// CD = (2 + 1.5) / 2 / 2.5 = 0.7 (pooling both sides, as the benchmark's
// program does, would give 9 / 5 / 2.5 = 0.72).
TEST(CutDiscrepancy, HandComputedChain)
{
    const Chain chain = forwardChain(10);
    const Labels truth = blocks({{0, 5}, {1, 5}});
    const Labels result = blocks({{0, 7}, {1, 1}, {2, 2}});
    const vdbseg::CutDiscrepancy cut =
        vdbseg::computeCutDiscrepancy(truth, result, chain.positions, chain.graph);
    EXPECT_EQ(cut.truthBoundaryCount, 2u);
    EXPECT_EQ(cut.resultBoundaryCount, 3u);
    EXPECT_DOUBLE_EQ(cut.resultToTruth, 2.0);
    EXPECT_DOUBLE_EQ(cut.truthToResult, 1.5);
    EXPECT_DOUBLE_EQ(cut.meanRadius, 2.5);
    EXPECT_DOUBLE_EQ(cut.value, 0.7);
    EXPECT_EQ(cut.euclideanFallbackCount, 0u);
    EXPECT_TRUE(cut.defined());
}

// On a unit circle of 400 points the graph distance between the half-planes'
// boundaries is 99 chords (a quarter turn less one point spacing), where the
// straight line would be much shorter (about 1.39).
TEST(CutDiscrepancy, MeasuresAlongTheGraphNotInAStraightLine)
{
    const std::size_t n = 400;
    std::vector<Eigen::Vector3f> positions;
    Labels upper, right;
    for (std::size_t i = 0; i < n; ++i) {
        const double angle = 2 * M_PI * (i + 0.5) / n;
        positions.emplace_back(static_cast<float>(std::cos(angle)),
                               static_cast<float>(std::sin(angle)), 0.f);
        upper.push_back(std::sin(angle) > 0 ? 0 : 1);
        right.push_back(std::cos(angle) > 0 ? 0 : 1);
    }
    const vdbseg::NeighborIndex index(positions);
    const vdbseg::NeighborGraph graph = vdbseg::computeKNearestGraph(index, positions, 2);
    const vdbseg::CutDiscrepancy cut =
        vdbseg::computeCutDiscrepancy(upper, right, positions, graph);

    const double chord = 2 * std::sin(M_PI / n);
    EXPECT_EQ(cut.truthBoundaryCount, 4u);
    EXPECT_EQ(cut.resultBoundaryCount, 4u);
    // Float positions and edge lengths: relative error ~1e-6 over 99 edges.
    EXPECT_NEAR(cut.resultToTruth, 99 * chord, 1e-5);
    EXPECT_NEAR(cut.truthToResult, 99 * chord, 1e-5);
    EXPECT_NEAR(cut.meanRadius, 1.0, 1e-6);
    EXPECT_NEAR(cut.value, 99 * chord, 2e-5);
}

// Two chains 100 apart; the result cuts the second chain, where the truth
// has no boundary, so no path leads to a truth boundary point.
TEST(CutDiscrepancy, FallsBackToStraightLinesAcrossComponents)
{
    Chain chain = forwardChain(10);
    appendForwardChain(chain, 10, 100.f);
    const Labels truth = blocks({{0, 5}, {1, 5}, {2, 10}});
    const Labels result = blocks({{0, 5}, {1, 5}, {2, 5}, {3, 5}});
    const vdbseg::CutDiscrepancy cut =
        vdbseg::computeCutDiscrepancy(truth, result, chain.positions, chain.graph);

    EXPECT_EQ(cut.euclideanFallbackCount, 2u); // points 14 and 15, 100 above 4 and 5
    EXPECT_DOUBLE_EQ(cut.resultToTruth, (0.0 + 0.0 + 100.0 + 100.0) / 4);
    EXPECT_DOUBLE_EQ(cut.truthToResult, 0.0);
    double radius = 0;
    for (int x = 0; x < 10; ++x) radius += 2 * std::hypot(x - 4.5, 50.0);
    EXPECT_NEAR(cut.meanRadius, radius / 20, 1e-9);
    EXPECT_NEAR(cut.value, 25.0 / cut.meanRadius, 1e-12);
}

TEST(CutDiscrepancy, UndefinedWhenOnlyOneSideHasACut)
{
    const Chain chain = forwardChain(10);
    const Labels one(10, 0), two = blocks({{0, 5}, {1, 5}});
    const vdbseg::CutDiscrepancy oneSided =
        vdbseg::computeCutDiscrepancy(one, two, chain.positions, chain.graph);
    EXPECT_FALSE(oneSided.defined());
    EXPECT_EQ(oneSided.truthBoundaryCount, 0u);
    EXPECT_EQ(oneSided.resultBoundaryCount, 2u);
    const vdbseg::CutDiscrepancy none =
        vdbseg::computeCutDiscrepancy(one, Labels(10, 3), chain.positions, chain.graph);
    EXPECT_TRUE(none.defined());
    EXPECT_EQ(none.value, 0.0);
}

TEST(CutDiscrepancy, RejectsAGraphOfAnotherCloud)
{
    const Chain chain = forwardChain(10);
    const Labels labels(11, 0);
    std::vector<Eigen::Vector3f> positions = chain.positions;
    positions.emplace_back(0.f, 0.f, 0.f);
    EXPECT_THROW(vdbseg::computeCutDiscrepancy(labels, labels, positions, chain.graph),
                 vdbseg::ParameterError);
    EXPECT_THROW(vdbseg::computeCutDiscrepancy(Labels(10, 0), Labels(10, 0), positions,
                                               chain.graph),
                 vdbseg::InputError);
    vdbseg::NeighborGraph broken = chain.graph;
    broken.indices[3] = 10;
    EXPECT_THROW(vdbseg::findBoundaryPoints(Labels(10, 0), broken), vdbseg::ParameterError);
}

// ---------------------------------------------------------------------------
// All measures together.

struct SphereCloud
{
    std::vector<Eigen::Vector3f> positions;
    vdbseg::NeighborGraph graph;
    Labels octants;
};

/// Points spread evenly on the unit sphere (Fibonacci lattice), labeled by
/// octant.
SphereCloud sphereCloud(std::size_t n)
{
    SphereCloud cloud;
    cloud.positions = vdbseg::test::sampleFibonacciSphere(n);
    for (const Eigen::Vector3f& p : cloud.positions) {
        cloud.octants.push_back((p.x() > 0) + 2 * (p.y() > 0) + 4 * (p.z() > 0));
    }
    const vdbseg::NeighborIndex index(cloud.positions);
    cloud.graph = vdbseg::computeKNearestGraph(index, cloud.positions, 10);
    return cloud;
}

TEST(SegmentationMetrics, RenamedLabelsScoreZeroOnEveryMeasure)
{
    const SphereCloud cloud = sphereCloud(5000);
    Labels renamed = cloud.octants;
    for (auto& label : renamed) label = 7 - label;
    const vdbseg::SegmentationMetrics m = vdbseg::computeSegmentationMetrics(
        cloud.octants, renamed, cloud.positions, cloud.graph);
    EXPECT_EQ(m.regions.randIndexError, 0.0);
    EXPECT_EQ(m.regions.hammingDistance, 0.0);
    EXPECT_EQ(m.cut.value, 0.0);
    EXPECT_GT(m.cut.truthBoundaryCount, 100u);
}

TEST(SegmentationMetrics, DoNotDependOnTheThreadCount)
{
    const SphereCloud cloud = sphereCloud(20000);
    Labels result = cloud.octants;
    // Move one cut and unlabel a band, so that every measure is non-zero.
    for (std::size_t i = 0; i < result.size(); ++i) {
        const float x = cloud.positions[i].x();
        if (x > 0.f && x < 0.2f) result[i] = result[i] & ~1;
        if (std::abs(cloud.positions[i].z()) < 0.05f) result[i] = kUnlabeled;
    }
    const auto compute = [&] {
        return vdbseg::computeSegmentationMetrics(cloud.octants, result, cloud.positions,
                                                  cloud.graph);
    };
    const vdbseg::SegmentationMetrics parallel = compute();
    vdbseg::SegmentationMetrics serial;
    {
        const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
        serial = compute();
    }
    EXPECT_GT(parallel.regions.localConsistencyError, 0.0);
    EXPECT_GT(parallel.cut.value, 0.0);
    EXPECT_EQ(parallel.regions.randIndexError, serial.regions.randIndexError);
    EXPECT_EQ(parallel.regions.globalConsistencyError, serial.regions.globalConsistencyError);
    EXPECT_EQ(parallel.regions.localConsistencyError, serial.regions.localConsistencyError);
    EXPECT_EQ(parallel.regions.hammingDistance, serial.regions.hammingDistance);
    EXPECT_EQ(parallel.cut.value, serial.cut.value);
    EXPECT_EQ(parallel.cut.resultToTruth, serial.cut.resultToTruth);
    EXPECT_EQ(parallel.cut.truthToResult, serial.cut.truthToResult);
}

// ---------------------------------------------------------------------------
// The `eval` command.

/// An ASCII PLY file of points on the x axis with one per-point property.
std::string plyWithProperty(const std::string& type, const std::string& name,
                            const std::vector<std::string>& values)
{
    std::ostringstream ply;
    ply << "ply\nformat ascii 1.0\nelement vertex " << values.size()
        << "\nproperty float x\nproperty float y\nproperty float z\nproperty " << type << ' '
        << name << "\nend_header\n";
    for (std::size_t i = 0; i < values.size(); ++i) ply << i << " 0 0 " << values[i] << '\n';
    return ply.str();
}

std::vector<std::string> asStrings(const Labels& labels)
{
    std::vector<std::string> strings;
    for (const auto l : labels) strings.push_back(std::to_string(l));
    return strings;
}

class EvalCommand : public ::testing::Test
{
protected:
    std::string write(const std::string& name, const std::string& bytes)
    {
        const auto path = mDir.file(name);
        vdbseg::test::writeFileBytes(path, bytes);
        return path.string();
    }
    vdbseg::test::TempDir mDir;
};

TEST_F(EvalCommand, PrintsTheMeasuresAsJson)
{
    const std::string truth =
        write("truth.ply", plyWithProperty("int", "label", asStrings(blocks({{0, 5}, {1, 5}}))));
    const std::string result =
        write("result.ply", plyWithProperty("int", "part", asStrings(blocks({{0, 7}, {2, 3}}))));
    const std::string json = mDir.file("metrics.json").string();
    const auto run = vdbseg::test::runCli({"eval", "--truth", truth, "--result", result,
                                           "--result-prop", "part", "--neighbors", "2", "-o",
                                           json});
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const nlohmann::json printed = nlohmann::json::parse(run.out);
    EXPECT_EQ(printed, nlohmann::json::parse(vdbseg::test::readFileBytes(json)));

    const vdbseg::RegionMeasures expected =
        vdbseg::compareRegions(blocks({{0, 5}, {1, 5}}), blocks({{0, 7}, {2, 3}}));
    EXPECT_EQ(printed.at("points"), 10);
    EXPECT_EQ(printed.at("truth_segments"), 2);
    EXPECT_EQ(printed.at("result_segments"), 2);
    EXPECT_EQ(printed.at("unlabeled_fraction"), 0.0);
    EXPECT_DOUBLE_EQ(printed.at("rand_index_error").get<double>(), expected.randIndexError);
    EXPECT_DOUBLE_EQ(printed.at("gce").get<double>(), expected.globalConsistencyError);
    EXPECT_DOUBLE_EQ(printed.at("lce").get<double>(), expected.localConsistencyError);
    EXPECT_DOUBLE_EQ(printed.at("hamming").get<double>(), expected.hammingDistance);
    EXPECT_DOUBLE_EQ(printed.at("hamming_rm").get<double>(), expected.hammingMissingRate);
    EXPECT_DOUBLE_EQ(printed.at("hamming_rf").get<double>(), expected.hammingFalseAlarmRate);
    // Evenly spaced points on a line, 2 neighbours each: boundaries {4, 5}
    // and {6, 7}, 1.5 apart on average either way; mean radius 2.5.
    EXPECT_NEAR(printed.at("cut_discrepancy").get<double>(), 0.6, 1e-6);
    EXPECT_EQ(printed.at("truth_boundary_points"), 2);
    EXPECT_EQ(printed.at("result_boundary_points"), 2);
}

TEST_F(EvalCommand, ReportsTheUnlabeledFraction)
{
    const std::string truth = write("t.ply", plyWithProperty("int", "label", asStrings(Labels(8, 0))));
    const std::string result = write(
        "r.ply", plyWithProperty("int", "label", asStrings({0, 0, -1, 0, -1, 0, 0, 0})));
    const auto run = vdbseg::test::runCli({"eval", "--truth", truth, "--result", result});
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const nlohmann::json printed = nlohmann::json::parse(run.out);
    EXPECT_DOUBLE_EQ(printed.at("unlabeled_fraction").get<double>(), 0.25);
}

TEST_F(EvalCommand, RefusesToWriteOverAnInput)
{
    const std::string truth = write("t.ply", plyWithProperty("int", "label", asStrings(Labels(8, 0))));
    const std::string before = vdbseg::test::readFileBytes(truth);
    const auto run = vdbseg::test::runCli({"eval", "--truth", truth, "--result", truth, "-o", truth});
    EXPECT_EQ(run.exitCode, 2);
    EXPECT_NE(run.err.find("is the --truth file"), std::string::npos) << run.err;
    EXPECT_EQ(vdbseg::test::readFileBytes(truth), before);
}

TEST_F(EvalCommand, RejectsDifferentPointCounts)
{
    const std::string truth = write("t.ply", plyWithProperty("int", "label", asStrings(Labels(8, 0))));
    const std::string result = write("r.ply", plyWithProperty("int", "label", asStrings(Labels(9, 0))));
    const auto run = vdbseg::test::runCli({"eval", "--truth", truth, "--result", result});
    EXPECT_EQ(run.exitCode, 1);
    EXPECT_NE(run.err.find("9 points"), std::string::npos) << run.err;
    EXPECT_NE(run.err.find("8"), std::string::npos) << run.err;
    EXPECT_TRUE(run.out.empty());
}

TEST_F(EvalCommand, RejectsAMissingOrNonIntegerProperty)
{
    const std::string truth = write("t.ply", plyWithProperty("int", "label", asStrings(Labels(8, 0))));
    const auto missing = vdbseg::test::runCli(
        {"eval", "--truth", truth, "--result", truth, "--result-prop", "segment"});
    EXPECT_EQ(missing.exitCode, 1);
    EXPECT_NE(missing.err.find("'segment'"), std::string::npos) << missing.err;
    EXPECT_NE(missing.err.find("t.ply"), std::string::npos) << missing.err;

    const std::string floats =
        write("f.ply", plyWithProperty("float", "part", std::vector<std::string>(8, "0.5")));
    const auto notInteger = vdbseg::test::runCli(
        {"eval", "--truth", truth, "--result", floats, "--result-prop", "part"});
    EXPECT_EQ(notInteger.exitCode, 1);
    EXPECT_NE(notInteger.err.find("f.ply"), std::string::npos) << notInteger.err;
    EXPECT_NE(notInteger.err.find("integer"), std::string::npos) << notInteger.err;
}

TEST_F(EvalCommand, HelpDescribesEveryOption)
{
    const auto run = vdbseg::test::runCli({"eval", "--help"});
    EXPECT_EQ(run.exitCode, 0);
    for (const char* option : {"--truth", "--result", "--truth-prop", "--result-prop", "-o",
                               "--neighbors", "--threads"}) {
        EXPECT_NE(run.out.find(option), std::string::npos) << option;
    }
}

} // namespace
