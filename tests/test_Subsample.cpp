// The even subset and the nearest-member map that segmentPointCloud() uses on
// clouds denser than SegmentationOptions::workingPoints (Subsample.h).
#include <vdbseg/Error.h>
#include <vdbseg/Subsample.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace {

using namespace vdbseg;

/// @a n points uniformly at random on the unit square z = 0, rotated off the
/// axes so that the cells do not line up with the sheet.
std::vector<Eigen::Vector3f> randomSquare(std::size_t n, unsigned seed = 7)
{
    std::mt19937 random(seed);
    std::uniform_real_distribution<float> unit(0.f, 1.f);
    const Eigen::Matrix3f rotation =
        (Eigen::AngleAxisf(0.4f, Eigen::Vector3f::UnitX()) * Eigen::AngleAxisf(0.3f, Eigen::Vector3f::UnitY()))
            .toRotationMatrix();
    std::vector<Eigen::Vector3f> points(n);
    for (Eigen::Vector3f& p : points) p = rotation * Eigen::Vector3f(unit(random), unit(random), 0.f);
    return points;
}

TEST(Subsample, HoldsAboutTheTargetAndCoversTheSurfaceEvenly)
{
    const std::vector<Eigen::Vector3f> points = randomSquare(50'000);
    const std::size_t target = 5'000;
    const std::vector<std::uint32_t> subset = subsampleEvenly(points, target);
    EXPECT_GE(subset.size(), 9 * target / 10);
    EXPECT_LE(subset.size(), 11 * target / 10);
    EXPECT_TRUE(std::is_sorted(subset.begin(), subset.end()));
    EXPECT_EQ(std::adjacent_find(subset.begin(), subset.end()), subset.end());

    // Even: every point lies within about one mean member spacing of a
    // member (0.99 of sqrt(area / members) here). A random subset of the
    // same size leaves holes: its farthest point would be about
    // sqrt(ln(50000) / (pi 5000)) = 1.85 spacings away.
    const std::vector<std::uint32_t> nearest = nearestSubsetMember(points, subset);
    const float spacing = std::sqrt(1.f / float(subset.size()));
    float farthest = 0.f;
    for (std::size_t i = 0; i < points.size(); ++i) {
        farthest = std::max(farthest, (points[i] - points[subset[nearest[i]]]).norm());
    }
    EXPECT_LT(farthest, 1.3f * spacing);
}

TEST(Subsample, KeepsTheRequiredPointsAndDoesNotDependOnTheThreadCount)
{
    const std::vector<Eigen::Vector3f> points = randomSquare(30'000, 11);
    const std::vector<std::uint32_t> keep{0, 17, 29'999, 17};
    std::vector<std::uint32_t> subsets[2];
    for (int threads : {1, 2}) {
        tbb::global_control control(tbb::global_control::max_allowed_parallelism, threads);
        subsets[threads - 1] = subsampleEvenly(points, 2'000, keep);
    }
    EXPECT_EQ(subsets[0], subsets[1]);
    for (std::uint32_t k : keep) {
        EXPECT_TRUE(std::binary_search(subsets[0].begin(), subsets[0].end(), k)) << k;
    }
}

TEST(Subsample, ACloudNoLargerThanTheTargetIsKeptWhole)
{
    const std::vector<Eigen::Vector3f> points = randomSquare(500);
    const std::vector<std::uint32_t> subset = subsampleEvenly(points, 500);
    ASSERT_EQ(subset.size(), 500u);
    for (std::size_t i = 0; i < subset.size(); ++i) EXPECT_EQ(subset[i], i);
}

TEST(Subsample, NearestMemberMatchesABruteForceSearch)
{
    const std::vector<Eigen::Vector3f> points = randomSquare(3'000, 5);
    std::vector<std::uint32_t> subset;
    for (std::uint32_t i = 0; i < points.size(); i += 7) subset.push_back(i);
    const std::vector<std::uint32_t> nearest = nearestSubsetMember(points, subset);
    ASSERT_EQ(nearest.size(), points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        float best = std::numeric_limits<float>::max();
        for (std::uint32_t m : subset) best = std::min(best, (points[i] - points[m]).squaredNorm());
        EXPECT_FLOAT_EQ((points[i] - points[subset[nearest[i]]]).squaredNorm(), best) << i;
    }
    for (std::size_t m = 0; m < subset.size(); ++m) EXPECT_EQ(nearest[subset[m]], m);
}

TEST(Subsample, RejectsAZeroTargetAndIndicesOutOfRange)
{
    const std::vector<Eigen::Vector3f> points = randomSquare(100);
    EXPECT_THROW(subsampleEvenly(points, 0), ParameterError);
    EXPECT_THROW(subsampleEvenly(points, 10, {100}), ParameterError);
    EXPECT_THROW(nearestSubsetMember(points, {}), ParameterError);
    EXPECT_THROW(nearestSubsetMember(points, {3, 100}), ParameterError);
}

} // namespace
