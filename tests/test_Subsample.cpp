// The random subset and the nearest-member map that segmentPointCloud() uses on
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

TEST(Subsample, HoldsTheTargetAndIsAnUnbiasedSampleOfANoisySurface)
{
    // A noisy plane z = noise: a subset must keep the noise as it is. A
    // voxel-grid filter with cubes as thick as the noise keeps a point in
    // every cube that catches a tail of it: on a model of this cloud, 8,092
    // cubes of edge 0.02 (first point of each) had a z spread of 0.0164.
    std::mt19937 random(3);
    std::uniform_real_distribution<float> unit(0.f, 1.f);
    std::normal_distribution<float> noise(0.f, 0.01f);
    std::vector<Eigen::Vector3f> points(100'000);
    for (Eigen::Vector3f& p : points) p = {unit(random), unit(random), noise(random)};
    const std::size_t target = 10'000;
    const std::vector<std::uint32_t> subset = subsamplePoints(points.size(), target);
    ASSERT_EQ(subset.size(), target);
    EXPECT_TRUE(std::is_sorted(subset.begin(), subset.end()));
    EXPECT_EQ(std::adjacent_find(subset.begin(), subset.end()), subset.end());
    double sum2 = 0.0;
    std::size_t lowerHalf = 0;
    for (std::uint32_t i : subset) {
        sum2 += double(points[i].z()) * points[i].z();
        lowerHalf += points[i].x() < 0.5f;
    }
    EXPECT_NEAR(std::sqrt(sum2 / double(target)), 0.01, 0.0005);
    EXPECT_NEAR(double(lowerHalf) / double(target), 0.5, 0.02); // no part of the cloud preferred
}

TEST(Subsample, KeepsTheRequiredPointsAndDoesNotDependOnTheThreadCount)
{
    const std::vector<Eigen::Vector3f> points = randomSquare(30'000, 11);
    const std::vector<std::uint32_t> keep{0, 17, 29'999, 17};
    std::vector<std::uint32_t> subsets[2];
    for (int threads : {1, 2}) {
        tbb::global_control control(tbb::global_control::max_allowed_parallelism, threads);
        subsets[threads - 1] = subsamplePoints(points.size(), 2'000, keep);
    }
    EXPECT_LE(subsets[0].size(), 2'003u);
    EXPECT_EQ(subsets[0], subsets[1]);
    for (std::uint32_t k : keep) {
        EXPECT_TRUE(std::binary_search(subsets[0].begin(), subsets[0].end(), k)) << k;
    }
}

TEST(Subsample, ACloudNoLargerThanTheTargetIsKeptWhole)
{
    const std::vector<Eigen::Vector3f> points = randomSquare(500);
    const std::vector<std::uint32_t> subset = subsamplePoints(points.size(), 500);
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
    EXPECT_THROW(subsamplePoints(points.size(), 0), ParameterError);
    EXPECT_THROW(subsamplePoints(points.size(), 10, {100}), ParameterError);
    EXPECT_THROW(nearestSubsetMember(points, {}), ParameterError);
    EXPECT_THROW(nearestSubsetMember(points, {3, 100}), ParameterError);
}

} // namespace
