// Tests of the synthetic shapes (Shapes.h) and of `vdb_segment generate`.
//
// The geometry is checked against an independent description written here
// from docs/shapes.md: per part an implicit function (negative in the
// material, zero on the part's surface), and per shape a function whose zero
// set is the whole outer surface. Normals and curvatures are compared with
// finite differences of those functions, so no formula of the generator is
// reused.
#include <vdbseg/Error.h>
#include <vdbseg/NeighborIndex.h>
#include <vdbseg/Shapes.h>

#include "TestSupport.h"

#include <Eigen/Eigenvalues>
#include <boost/math/distributions/chi_squared.hpp>
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

namespace {

using vdbseg::PointCloud;
using vdbseg::ShapeOptions;
using Vec3 = Eigen::Vector3d;
using Function = std::function<double(const Vec3&)>;

constexpr double kPi = 3.141592653589793238463;

// ---------------------------------------------------------------------------
// The documented geometry, as implicit functions (first-order signed distances)

Function sphere(const Vec3& centre, double radius)
{
    return [=](const Vec3& p) { return (p - centre).norm() - radius; };
}

Function plane(const Vec3& normal, double offset)
{
    return [=](const Vec3& p) { return normal.dot(p) - offset; };
}

/// Infinite cylinder around the line through @a point along @a axis;
/// @a material = +1 for a solid rod, -1 for the wall of a hole.
Function cylinder(const Vec3& point, const Vec3& axis, double radius, double material = 1.0)
{
    return [=](const Vec3& p) {
        const Vec3 offset = p - point;
        return material * ((offset - offset.dot(axis) * axis).norm() - radius);
    };
}

/// Finite solid cylinder: the rod above cut at |h| = halfLength.
Function rod(const Vec3& centre, const Vec3& axis, double radius, double halfLength)
{
    const Function side = cylinder(centre, axis, radius);
    return [=](const Vec3& p) {
        return std::max(side(p), std::abs((p - centre).dot(axis)) - halfLength);
    };
}

Function box(const Vec3& min, const Vec3& max)
{
    return [=](const Vec3& p) { return (min - p).cwiseMax(p - max).maxCoeff(); };
}

Function ellipsoid(const Vec3& centre, const Vec3& semiAxes)
{
    return [=](const Vec3& p) {
        const Vec3 q = (p - centre).cwiseQuotient(semiAxes);
        const Vec3 gradient = 2.0 * q.cwiseQuotient(semiAxes);
        return (q.squaredNorm() - 1.0) / gradient.norm();
    };
}

Function unite(std::vector<Function> parts)
{
    return [=](const Vec3& p) {
        double value = parts.front()(p);
        for (const Function& f : parts) value = std::min(value, f(p));
        return value;
    };
}

Function subtract(Function solid, Function hole)
{
    return [=](const Vec3& p) { return std::max(solid(p), -hole(p)); };
}

struct Truth
{
    std::vector<Function> parts; ///< by label: zero on that part's surface
    Function outerSurface;       ///< zero on the whole shape's outer surface
};

Truth truthOf(const std::string& name)
{
    const Vec3 x = Vec3::UnitX(), y = Vec3::UnitY(), z = Vec3::UnitZ(), o = Vec3::Zero();
    if (name == "sphere") return {{sphere(o, 1.0)}, sphere(o, 1.0)};
    if (name == "torus") {
        const Function torus = [](const Vec3& p) {
            return std::hypot(std::hypot(p.x(), p.y()) - 1.2, p.z()) - 0.5;
        };
        return {{torus}, torus};
    }
    if (name == "saddle") {
        const Function saddle = [](const Vec3& p) {
            return (p.z() - 0.5 * (p.x() * p.x() - p.y() * p.y())) /
                   std::sqrt(1.0 + p.x() * p.x() + p.y() * p.y());
        };
        return {{saddle}, saddle};
    }
    if (name == "cube") {
        return {{plane(-x, 1), plane(x, 1), plane(-y, 1), plane(y, 1), plane(-z, 1), plane(z, 1)},
                box(Vec3(-1, -1, -1), Vec3(1, 1, 1))};
    }
    if (name == "cylinder") {
        return {{cylinder(o, z, 0.8), plane(z, 1), plane(-z, 1)}, rod(o, z, 0.8, 1.0)};
    }
    if (name == "dumbbell") {
        const Function left = sphere(-1.2 * x, 0.8), right = sphere(1.2 * x, 0.8);
        return {{left, right, cylinder(o, x, 0.3)}, unite({left, right, rod(o, x, 0.3, 1.2)})};
    }
    if (name == "bracket") {
        const Function block = box(Vec3(-1.2, -0.8, -0.4), Vec3(1.2, 0.8, 0.4));
        const Function notch = box(Vec3(0.2, -0.9, 0.0), Vec3(1.3, 0.9, 0.5));
        const Vec3 hole(0.7, 0.0, 0.0), boss(-0.5, 0.0, 0.0);
        const Function drilled =
            subtract(subtract(block, notch), rod(hole - 0.2 * z, z, 0.25, 0.3));
        const Function solid = unite({drilled, rod(boss + 0.55 * z, z, 0.4, 0.25)});
        return {{plane(-z, 0.4), plane(z, 0.4), plane(z, 0.0), plane(x, 0.2), plane(-x, 1.2),
                 plane(x, 1.2), plane(-y, 0.8), plane(y, 0.8), cylinder(boss, z, 0.4),
                 plane(z, 0.8), cylinder(hole, z, 0.25, -1.0)},
                solid};
    }
    if (name == "creature") {
        const Vec3 leg(0.18, 0.18, 0.45);
        const std::vector<Function> parts = {
            ellipsoid(o, Vec3(1.2, 0.6, 0.5)),           sphere(Vec3(1.35, 0, 0.3), 0.42),
            ellipsoid(Vec3(0.7, 0.32, -0.6), leg),       ellipsoid(Vec3(0.7, -0.32, -0.6), leg),
            ellipsoid(Vec3(-0.7, 0.32, -0.6), leg),      ellipsoid(Vec3(-0.7, -0.32, -0.6), leg),
            ellipsoid(Vec3(-1.25, 0, 0.15), Vec3(0.4, 0.14, 0.14))};
        return {parts, unite(parts)};
    }
    ADD_FAILURE() << "no truth for shape " << name;
    return {};
}

// ---------------------------------------------------------------------------
// Finite differences

Vec3 gradientOf(const Function& f, const Vec3& p)
{
    constexpr double h = 1e-6;
    Vec3 gradient;
    for (int i = 0; i < 3; ++i) {
        const Vec3 step = h * Vec3::Unit(i);
        gradient[i] = (f(p + step) - f(p - step)) / (2.0 * h);
    }
    return gradient;
}

Eigen::Matrix3d hessianOf(const Function& f, const Vec3& p)
{
    constexpr double h = 1e-4;
    Eigen::Matrix3d hessian;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            const Vec3 a = h * Vec3::Unit(i), b = h * Vec3::Unit(j);
            hessian(i, j) =
                (f(p + a + b) - f(p + a - b) - f(p - a + b) + f(p - a - b)) / (4 * h * h);
        }
    }
    return hessian;
}

/// Principal curvatures of the level set of @a f through @a p (outward
/// normal = grad f): eigenvalues of the Hessian over |grad f| restricted to
/// the tangent plane, largest first.
Eigen::Vector2d curvaturesOf(const Function& f, const Vec3& p)
{
    const Vec3 gradient = gradientOf(f, p);
    const Vec3 normal = gradient.normalized();
    const Eigen::Matrix3d shape = hessianOf(f, p) / gradient.norm();
    Eigen::Index least = 0;
    normal.cwiseAbs().minCoeff(&least);
    const Vec3 t1 = normal.cross(Vec3::Unit(least)).normalized(), t2 = normal.cross(t1);
    Eigen::Matrix2d tangent;
    tangent << t1.dot(shape * t1), t1.dot(shape * t2), t2.dot(shape * t1), t2.dot(shape * t2);
    const Eigen::Vector2d values =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(tangent).eigenvalues();
    return {values[1], values[0]};
}

// ---------------------------------------------------------------------------
// Cloud access and statistics

Vec3 position(const PointCloud& cloud, std::size_t i) { return cloud.positions[i].cast<double>(); }

Vec3 trueNormal(const PointCloud& cloud, std::size_t i)
{
    return {cloud.floatAttributes.at("nx_true")[i], cloud.floatAttributes.at("ny_true")[i],
            cloud.floatAttributes.at("nz_true")[i]};
}

int labelOf(const PointCloud& cloud, std::size_t i) { return cloud.intAttributes.at("label")[i]; }

PointCloud generate(const std::string& name, std::size_t n, std::uint64_t seed = 7,
                    double noise = 0.0, double densityRatio = 1.0)
{
    ShapeOptions options;
    options.pointCount = n;
    options.seed = seed;
    options.noise = noise;
    options.densityRatio = densityRatio;
    return vdbseg::generateShape(name, options);
}

/// Pearson's statistic of @a counts against @a areas (any unit: only the
/// proportions matter).
double chiSquare(const std::vector<double>& counts, const std::vector<double>& areas)
{
    const double total = std::accumulate(counts.begin(), counts.end(), 0.0);
    const double totalArea = std::accumulate(areas.begin(), areas.end(), 0.0);
    double statistic = 0.0;
    for (std::size_t i = 0; i < counts.size(); ++i) {
        const double expected = total * areas[i] / totalArea;
        statistic += (counts[i] - expected) * (counts[i] - expected) / expected;
    }
    return statistic;
}

/// The value a correct sampler exceeds with probability 1e-4: the bins have
/// hundreds of expected points each, where Pearson's statistic follows the
/// chi-square law with bins - 1 degrees of freedom. The seeds are fixed, so
/// each test is deterministic; a correct sampler would fail at one seed in
/// 10^4, and the DetectsNonUniformSampling test shows the check has power.
double chiSquareThreshold(std::size_t bins)
{
    const boost::math::chi_squared law(static_cast<double>(bins - 1));
    return boost::math::quantile(boost::math::complement(law, 1e-4));
}

/// Counts per (band, sector) bin of the unit sphere: @a bands equal bands of
/// z times @a sectors equal sectors of azimuth, all of equal area.
std::vector<double> sphereBinCounts(const PointCloud& cloud, int bands, int sectors)
{
    std::vector<double> counts(static_cast<std::size_t>(bands * sectors), 0.0);
    for (const Eigen::Vector3f& p : cloud.positions) {
        const int band = std::min(bands - 1, static_cast<int>((p.z() + 1.0) / 2.0 * bands));
        const double azimuth = std::atan2(p.y(), p.x()) + kPi;
        const int sector = std::min(sectors - 1, static_cast<int>(azimuth / (2 * kPi) * sectors));
        counts[static_cast<std::size_t>(band * sectors + sector)] += 1.0;
    }
    return counts;
}

std::vector<double> labelCounts(const PointCloud& cloud, int parts)
{
    std::vector<double> counts(static_cast<std::size_t>(parts), 0.0);
    for (std::int32_t label : cloud.intAttributes.at("label")) {
        counts[static_cast<std::size_t>(label)] += 1.0;
    }
    return counts;
}

const std::vector<std::string> kAllShapes = {"sphere",   "torus",    "saddle",  "cube",
                                             "cylinder", "dumbbell", "bracket", "creature"};

} // namespace

// ---------------------------------------------------------------------------
// Catalogue

TEST(Shapes, ListNamesEveryShapeWithItsPartsAndBounds)
{
    const std::map<std::string, int> expectedParts = {
        {"sphere", 1},   {"torus", 1},    {"saddle", 1},   {"cube", 6},
        {"cylinder", 3}, {"dumbbell", 3}, {"bracket", 11}, {"creature", 7}};
    ASSERT_EQ(vdbseg::listShapes().size(), expectedParts.size());
    for (const vdbseg::ShapeInfo& info : vdbseg::listShapes()) {
        ASSERT_TRUE(expectedParts.count(info.name)) << info.name;
        EXPECT_EQ(info.partCount, expectedParts.at(info.name)) << info.name;
        EXPECT_FALSE(info.description.empty());
        EXPECT_EQ(info.description.find('\n'), std::string::npos);
        // docs/shapes.md promises diagonals of 2 to 6 units.
        EXPECT_GE(info.bounds.diagonal(), 2.f) << info.name;
        EXPECT_LE(info.bounds.diagonal(), 6.f) << info.name;
    }
}

// ---------------------------------------------------------------------------
// Geometry at noise 0

class EveryShape : public ::testing::TestWithParam<std::string>
{
};

TEST_P(EveryShape, PointsLieOnTheirPartsOfTheOuterSurface)
{
    const std::string name = GetParam();
    const Truth truth = truthOf(name);
    const int parts = vdbseg::shapeInfo(name).partCount;
    ASSERT_EQ(truth.parts.size(), static_cast<std::size_t>(parts));
    const PointCloud cloud = generate(name, 20000);
    ASSERT_EQ(cloud.size(), 20000u);
    EXPECT_TRUE(cloud.normals.empty());

    // Float positions are off the surface by up to half an ulp per coordinate,
    // 1.2e-7 for |coordinate| < 4, so 2.1e-7 in all; the largest error
    // measured was 8e-8.
    constexpr double kSurfaceTolerance = 5e-7;
    double worstOuter = 0.0, worstPart = 0.0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        const int label = labelOf(cloud, i);
        ASSERT_GE(label, 0);
        ASSERT_LT(label, parts);
        const Vec3 p = position(cloud, i);
        worstOuter = std::max(worstOuter, std::abs(truth.outerSurface(p)));
        worstPart = std::max(worstPart, std::abs(truth.parts[static_cast<std::size_t>(label)](p)));
    }
    EXPECT_LE(worstOuter, kSurfaceTolerance) << name << ": a point is off the outer surface";
    EXPECT_LE(worstPart, kSurfaceTolerance) << name << ": a point is off its labelled part";
    if (name == "saddle") {
        for (const Eigen::Vector3f& p : cloud.positions) {
            ASSERT_LE(std::hypot(p.x(), p.y()), 1.5 + 1e-6);
        }
    }
}

TEST_P(EveryShape, NormalsAndCurvaturesMatchFiniteDifferences)
{
    const std::string name = GetParam();
    const Truth truth = truthOf(name);
    const PointCloud cloud = generate(name, 5000);
    const std::vector<float>& k1 = cloud.floatAttributes.at("k1_true");
    const std::vector<float>& k2 = cloud.floatAttributes.at("k2_true");
    // Central differences of step 1e-4 err by h^2 |f''''| / 12, up to ~4e-6
    // at the creature's leg tips (curvature 14), and the float position moves
    // the level set by up to 2e-7. The worst errors measured over all shapes
    // were 3.4e-7 for normals and 4.2e-6 (relative) for curvatures.
    double worstNormal = 0.0, worstCurvature = 0.0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        const Function& f = truth.parts[static_cast<std::size_t>(labelOf(cloud, i))];
        const Vec3 p = position(cloud, i);
        const Vec3 normal = trueNormal(cloud, i);
        ASSERT_NEAR(normal.norm(), 1.0, 1e-6);
        worstNormal = std::max(worstNormal, (gradientOf(f, p).normalized() - normal).norm());
        const Eigen::Vector2d expected = curvaturesOf(f, p);
        ASSERT_GE(k1[i], k2[i]);
        worstCurvature = std::max({worstCurvature,
                                   std::abs(k1[i] - expected[0]) / (1 + std::abs(expected[0])),
                                   std::abs(k2[i] - expected[1]) / (1 + std::abs(expected[1]))});
    }
    EXPECT_LE(worstNormal, 2e-6) << name;
    EXPECT_LE(worstCurvature, 3e-5) << name;
}

TEST_P(EveryShape, EveryPartIsSampledAndConnected)
{
    const std::string name = GetParam();
    const int parts = vdbseg::shapeInfo(name).partCount;
    const PointCloud cloud = generate(name, 20000);
    for (int part = 0; part < parts; ++part) {
        std::vector<Eigen::Vector3f> points;
        for (std::size_t i = 0; i < cloud.size(); ++i) {
            if (labelOf(cloud, i) == part) points.push_back(cloud.positions[i]);
        }
        ASSERT_GE(points.size(), 100u) << name << " part " << part;
        // Flood fill over neighbours within 8 mean spacings d = 0.5 / sqrt(density):
        // a uniform random point has no other that close, even on a rim where
        // only half the disc is surface, with probability exp(-8 pi) = 1e-11,
        // so a split means a disconnected part.
        const vdbseg::NeighborIndex index(points);
        const float radius = 8.f * vdbseg::meanNearestNeighborDistance(index, points);
        std::vector<bool> reached(points.size(), false);
        std::vector<std::uint32_t> stack = {0}, neighbours;
        std::vector<float> distances;
        reached[0] = true;
        std::size_t reachedCount = 1;
        while (!stack.empty()) {
            const std::uint32_t current = stack.back();
            stack.pop_back();
            index.radius(points[current], radius, neighbours, distances);
            for (std::uint32_t next : neighbours) {
                if (!reached[next]) {
                    reached[next] = true;
                    ++reachedCount;
                    stack.push_back(next);
                }
            }
        }
        EXPECT_EQ(reachedCount, points.size()) << name << " part " << part << " is not connected";
    }
}

TEST_P(EveryShape, BoundsAreTheSampledSurfacesBounds)
{
    const std::string name = GetParam();
    const vdbseg::BoundingBox declared = vdbseg::shapeInfo(name).bounds;
    const vdbseg::BoundingBox sampled = vdbseg::computeBounds(generate(name, 50000));
    // With 50000 points the farthest side of the sampled box was 0.046% of
    // the diagonal short of the declared one (the creature's tail tip).
    const float slack = 0.005f * declared.diagonal();
    for (int axis = 0; axis < 3; ++axis) {
        EXPECT_GE(sampled.min[axis], declared.min[axis] - 1e-6f) << name;
        EXPECT_LE(sampled.max[axis], declared.max[axis] + 1e-6f) << name;
        EXPECT_LE(sampled.min[axis], declared.min[axis] + slack) << name;
        EXPECT_GE(sampled.max[axis], declared.max[axis] - slack) << name;
    }
}

TEST_P(EveryShape, HighestDensityRatioStillFinishes)
{
    const PointCloud cloud = generate(GetParam(), 2000, 7, 0.0, vdbseg::kMaxShapeDensityRatio);
    EXPECT_EQ(cloud.size(), 2000u);
}

INSTANTIATE_TEST_SUITE_P(Shapes, EveryShape, ::testing::ValuesIn(kAllShapes));

// ---------------------------------------------------------------------------
// Uniformity by area

TEST(Shapes, SphereIsUniformByArea)
{
    const std::vector<double> counts = sphereBinCounts(generate("sphere", 120000), 10, 12);
    const std::vector<double> areas(counts.size(), 1.0);
    EXPECT_LT(chiSquare(counts, areas), chiSquareThreshold(counts.size()));
}

TEST(Shapes, DetectsNonUniformSampling)
{
    // The check above must be able to fail: a density varying by 30% across
    // the sphere (a mild version of --density-ratio) is far over the threshold.
    const PointCloud graded = generate("sphere", 120000, 7, 0.0, 1.3);
    const std::vector<double> counts = sphereBinCounts(graded, 10, 12);
    const std::vector<double> areas(counts.size(), 1.0);
    EXPECT_GT(chiSquare(counts, areas), chiSquareThreshold(counts.size()));
}

TEST(Shapes, TorusIsUniformByArea)
{
    // Bins of tube angle theta times azimuth; the area of a bin grows with
    // the distance to the axis: integral of r (R + r cos theta) dtheta dphi.
    constexpr double major = 1.2, minor = 0.5;
    constexpr int tubeBins = 12, azimuthBins = 8;
    const PointCloud cloud = generate("torus", 120000);
    std::vector<double> counts(tubeBins * azimuthBins, 0.0), areas(counts.size());
    for (const Eigen::Vector3f& p : cloud.positions) {
        const double theta = std::atan2(p.z(), std::hypot(p.x(), p.y()) - major) + kPi;
        const double phi = std::atan2(p.y(), p.x()) + kPi;
        const int t = std::min(tubeBins - 1, static_cast<int>(theta / (2 * kPi) * tubeBins));
        const int a = std::min(azimuthBins - 1, static_cast<int>(phi / (2 * kPi) * azimuthBins));
        counts[static_cast<std::size_t>(t * azimuthBins + a)] += 1.0;
    }
    for (int t = 0; t < tubeBins; ++t) {
        // theta was shifted by pi above: the true tube angle is theta - pi.
        const double from = 2 * kPi * t / tubeBins - kPi, to = 2 * kPi * (t + 1) / tubeBins - kPi;
        const double area = major * (to - from) + minor * (std::sin(to) - std::sin(from));
        std::fill_n(areas.begin() + t * azimuthBins, azimuthBins, area);
    }
    EXPECT_LT(chiSquare(counts, areas), chiSquareThreshold(counts.size()));
}

TEST(Shapes, SaddleIsUniformByArea)
{
    // Rings of the disc times sectors; the area of the graph over a ring
    // r1..r2 is (2 pi / 3) ((1 + r2^2)^1.5 - (1 + r1^2)^1.5).
    constexpr double radius = 1.5;
    constexpr int rings = 6, sectors = 8;
    const PointCloud cloud = generate("saddle", 100000);
    std::vector<double> counts(rings * sectors, 0.0), areas(counts.size());
    for (const Eigen::Vector3f& p : cloud.positions) {
        const double r = std::hypot(p.x(), p.y());
        const int ring = std::min(rings - 1, static_cast<int>(r / radius * rings));
        const double phi = std::atan2(p.y(), p.x()) + kPi;
        const int sector = std::min(sectors - 1, static_cast<int>(phi / (2 * kPi) * sectors));
        counts[static_cast<std::size_t>(ring * sectors + sector)] += 1.0;
    }
    for (int ring = 0; ring < rings; ++ring) {
        const double r1 = radius * ring / rings, r2 = radius * (ring + 1) / rings;
        const double area = std::pow(1 + r2 * r2, 1.5) - std::pow(1 + r1 * r1, 1.5);
        std::fill_n(areas.begin() + ring * sectors, sectors, area);
    }
    EXPECT_LT(chiSquare(counts, areas), chiSquareThreshold(counts.size()));
}

TEST(Shapes, DiscCapsAreUniformByArea)
{
    // The cylinder's top cap, in rings of equal width: area ~ r2^2 - r1^2.
    constexpr int rings = 8;
    const PointCloud cloud = generate("cylinder", 100000);
    std::vector<double> counts(rings, 0.0), areas(rings);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        if (labelOf(cloud, i) != 1) continue;
        const double r = std::hypot(cloud.positions[i].x(), cloud.positions[i].y());
        const int ring = std::min(rings - 1, static_cast<int>(r / 0.8 * rings));
        counts[static_cast<std::size_t>(ring)] += 1.0;
    }
    for (int ring = 0; ring < rings; ++ring) areas[static_cast<std::size_t>(ring)] = 2 * ring + 1;
    EXPECT_LT(chiSquare(counts, areas), chiSquareThreshold(counts.size()));
}

TEST(Shapes, EllipsoidIsUniformByArea)
{
    // The creature's body (semi-axes a, b, c) above z = 0.7 c, a cap no other
    // part touches, in bins of (w, phi): the point is (a u, b v, c w) with
    // (u, v, w) = (s cos phi, s sin phi, w) on the unit sphere, s = sqrt(1 - w^2).
    // A bin's area is the integral over it of |(bc u, ca v, ab w)| dw dphi,
    // computed here by the midpoint rule on a 64 x 64 grid per bin.
    const Vec3 axes(1.2, 0.6, 0.5);
    constexpr double lowest = 0.7;
    constexpr int bands = 3, sectors = 8, grid = 64;
    const PointCloud cloud = generate("creature", 300000);
    std::vector<double> counts(bands * sectors, 0.0), areas(counts.size(), 0.0);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        const Vec3 q = position(cloud, i).cwiseQuotient(axes);
        if (labelOf(cloud, i) != 0 || q.z() <= lowest) continue;
        const double height = (q.z() - lowest) / (1 - lowest);
        const int band = std::min(bands - 1, static_cast<int>(height * bands));
        const double phi = std::atan2(q.y(), q.x()) + kPi;
        const int sector = std::min(sectors - 1, static_cast<int>(phi / (2 * kPi) * sectors));
        counts[static_cast<std::size_t>(band * sectors + sector)] += 1.0;
    }
    const Vec3 stretch(axes.y() * axes.z(), axes.z() * axes.x(), axes.x() * axes.y());
    for (int band = 0; band < bands; ++band) {
        for (int sector = 0; sector < sectors; ++sector) {
            double& area = areas[static_cast<std::size_t>(band * sectors + sector)];
            for (int i = 0; i < grid; ++i) {
                for (int j = 0; j < grid; ++j) {
                    const double w = lowest + (1 - lowest) * (band + (i + 0.5) / grid) / bands;
                    const double phi = 2 * kPi * (sector + (j + 0.5) / grid) / sectors - kPi;
                    const double ring = std::sqrt(1 - w * w);
                    const Vec3 u(ring * std::cos(phi), ring * std::sin(phi), w);
                    area += stretch.cwiseProduct(u).norm();
                }
            }
        }
    }
    EXPECT_GT(std::accumulate(counts.begin(), counts.end(), 0.0), 10000.0);
    EXPECT_LT(chiSquare(counts, areas), chiSquareThreshold(counts.size()));
}

TEST(Shapes, PartsGetPointsInProportionToTheirVisibleAreas)
{
    // Exact visible areas (docs/shapes.md): a wrong patch choice, a wrong
    // proposal area or a wrong visibility test changes these proportions.
    const double ballCap = 2 * kPi * 0.8 * (0.8 - std::sqrt(0.8 * 0.8 - 0.3 * 0.3));
    const double neckLength = 2 * (1.2 - std::sqrt(0.8 * 0.8 - 0.3 * 0.3));
    const std::map<std::string, std::vector<double>> areas = {
        {"cube", std::vector<double>(6, 4.0)},
        {"cylinder", {2 * kPi * 0.8 * 2.0, kPi * 0.64, kPi * 0.64}},
        {"dumbbell",
         {4 * kPi * 0.64 - ballCap, 4 * kPi * 0.64 - ballCap, 2 * kPi * 0.3 * neckLength}},
        {"bracket",
         {2.4 * 1.6 - kPi * 0.0625, 1.4 * 1.6 - kPi * 0.16, 1.0 * 1.6 - kPi * 0.0625, 1.6 * 0.4,
          1.6 * 0.8, 1.6 * 0.4, 2.4 * 0.8 - 1.0 * 0.4, 2.4 * 0.8 - 1.0 * 0.4, 2 * kPi * 0.4 * 0.4,
          kPi * 0.16, 2 * kPi * 0.25 * 0.4}},
    };
    for (const auto& [name, partAreas] : areas) {
        const int parts = vdbseg::shapeInfo(name).partCount;
        const std::vector<double> counts = labelCounts(generate(name, 100000), parts);
        EXPECT_LT(chiSquare(counts, partAreas), chiSquareThreshold(counts.size())) << name;
    }
}

// ---------------------------------------------------------------------------
// Noise and density

TEST(Shapes, NoiseIsGaussianAlongTheNormalWithTheRequestedSigma)
{
    constexpr std::size_t n = 100000;
    constexpr double noise = 0.01;
    std::uint64_t seed = 3;
    for (const std::string name : {"sphere", "torus", "cube"}) {
        const Truth truth = truthOf(name);
        const double sigma = noise * vdbseg::shapeInfo(name).bounds.diagonal();
        const PointCloud cloud = generate(name, n, seed++, noise);
        // These parts' functions are exact signed distances, so they return the
        // displacement itself.
        double sum = 0.0, sumSquares = 0.0;
        std::size_t withinOneSigma = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const Function& part = truth.parts[static_cast<std::size_t>(labelOf(cloud, i))];
            const double d = part(position(cloud, i));
            sum += d;
            sumSquares += d * d;
            if (std::abs(d) < sigma) ++withinOneSigma;
        }
        const double mean = sum / n, deviation = std::sqrt(sumSquares / n - mean * mean);
        // Four standard errors: sigma / sqrt(n) for the mean, sigma / sqrt(2n)
        // for the deviation, sqrt(p (1 - p) / n) for the fraction in one sigma.
        EXPECT_NEAR(mean, 0.0, 4 * sigma / std::sqrt(n)) << name;
        EXPECT_NEAR(deviation / sigma, 1.0, 4 / std::sqrt(2.0 * n)) << name;
        EXPECT_NEAR(static_cast<double>(withinOneSigma) / n, 0.682689, 4 * std::sqrt(0.2166 / n))
            << name;
    }
    // On the sphere the displacement is radial: along the true normal.
    const PointCloud cloud = generate("sphere", 1000, 3, noise);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        EXPECT_LT((position(cloud, i).normalized() - trueNormal(cloud, i)).norm(), 1e-6);
    }
}

TEST(Shapes, DensityRatioIsRealisedOnTheSphere)
{
    // Slabs |x| > 0.8 of the unit sphere have equal areas (Archimedes), and the
    // density is proportional to R^t, t = (x + 1) / 2: the counts' ratio is
    // integral_0.9^1 R^t dt / integral_0^0.1 R^t dt = R^0.9.
    constexpr double ratio = 10.0;
    const PointCloud cloud = generate("sphere", 200000, 5, 0.0, ratio);
    double sparse = 0, dense = 0;
    for (const Eigen::Vector3f& p : cloud.positions) {
        if (p.x() < -0.8f) sparse += 1;
        if (p.x() > 0.8f) dense += 1;
    }
    // Five standard errors of a ratio of two Poisson counts.
    const double expected = std::pow(ratio, 0.9);
    EXPECT_NEAR(dense / sparse, expected, 5 * expected * std::sqrt(1 / dense + 1 / sparse));
}

TEST(Shapes, DensityRatioIsRealisedOnTheNonUniformTestShapes)
{
    // The local density at each end of the x range, measured as the count in
    // a slab of 10% of the range divided by the count of a uniform cloud in
    // the same slab, must follow the density law R^t; the expected ratio
    // weighs R^t over the uniform cloud's points in the slabs.
    constexpr double ratio = 10.0;
    constexpr std::size_t n = 200000;
    for (const std::string name : {"sphere", "torus", "saddle", "cylinder"}) {
        const vdbseg::BoundingBox bounds = vdbseg::shapeInfo(name).bounds;
        const auto slabParameter = [&](const Eigen::Vector3f& p) {
            return (p.x() - bounds.min.x()) / (bounds.max.x() - bounds.min.x());
        };
        double uniformLow = 0, uniformHigh = 0, weightLow = 0, weightHigh = 0;
        for (const Eigen::Vector3f& p : generate(name, n, 11).positions) {
            const double t = slabParameter(p);
            if (t < 0.1) uniformLow += 1, weightLow += std::pow(ratio, t);
            if (t > 0.9) uniformHigh += 1, weightHigh += std::pow(ratio, t);
        }
        double low = 0, high = 0;
        for (const Eigen::Vector3f& p : generate(name, n, 12, 0.0, ratio).positions) {
            const double t = slabParameter(p);
            if (t < 0.1) low += 1;
            if (t > 0.9) high += 1;
        }
        const double measured = (high / uniformHigh) / (low / uniformLow);
        const double expected = (weightHigh / uniformHigh) / (weightLow / uniformLow);
        EXPECT_GT(expected, std::pow(ratio, 0.8)) << name;
        EXPECT_NEAR(measured, expected,
                    5 * expected * std::sqrt(1 / low + 1 / high + 1 / uniformLow + 1 / uniformHigh))
            << name;
    }
}

// ---------------------------------------------------------------------------
// Determinism and options

TEST(Shapes, SameOptionsGiveTheSameCloudOnAnyThreadCount)
{
    ShapeOptions options;
    options.pointCount = 50000; // 13 blocks: several run in parallel
    options.noise = 0.005;
    options.densityRatio = 3.0;
    options.seed = 42;
    const PointCloud parallel = vdbseg::generateShape("dumbbell", options);
    PointCloud serial;
    tbb::task_arena(1).execute([&] { serial = vdbseg::generateShape("dumbbell", options); });
    EXPECT_EQ(parallel.positions, serial.positions);
    EXPECT_EQ(parallel.floatAttributes, serial.floatAttributes);
    EXPECT_EQ(parallel.intAttributes, serial.intAttributes);
    EXPECT_EQ(vdbseg::generateShape("dumbbell", options).positions, parallel.positions);

    options.seed = 43;
    EXPECT_NE(vdbseg::generateShape("dumbbell", options).positions, parallel.positions);
}

TEST(Shapes, SmallerCloudIsAPrefixOfALargerOne)
{
    const PointCloud small = generate("torus", 5000, 9, 0.002, 2.0);
    const PointCloud large = generate("torus", 12000, 9, 0.002, 2.0);
    ASSERT_EQ(small.size(), 5000u);
    EXPECT_TRUE(
        std::equal(small.positions.begin(), small.positions.end(), large.positions.begin()));
}

TEST(Shapes, NormalsOnlyOnRequest)
{
    ShapeOptions options;
    options.pointCount = 1000;
    EXPECT_TRUE(vdbseg::generateShape("cube", options).normals.empty());
    options.withNormals = true;
    const PointCloud cloud = vdbseg::generateShape("cube", options);
    ASSERT_TRUE(cloud.hasNormals());
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        EXPECT_EQ(cloud.normals[i].cast<double>(), trueNormal(cloud, i));
    }
    vdbseg::validatePointCloud(cloud, "cube");
}

TEST(Shapes, ShapeInfoFindsEveryListedShape)
{
    for (const vdbseg::ShapeInfo& info : vdbseg::listShapes()) {
        EXPECT_EQ(&vdbseg::shapeInfo(info.name), &info);
    }
    EXPECT_THROW(vdbseg::shapeInfo("teapot"), vdbseg::ParameterError);
}

TEST(Shapes, BadNamesAndOptionsAreParameterErrors)
{
    const auto expectError = [](const std::string& name, const ShapeOptions& options,
                                const std::string& mentioned) {
        try {
            vdbseg::generateShape(name, options);
            ADD_FAILURE() << "no error for " << mentioned;
        } catch (const vdbseg::ParameterError& e) {
            const std::string message = e.what();
            EXPECT_NE(message.find(mentioned), std::string::npos) << message;
            EXPECT_EQ(message.find('\n'), std::string::npos) << message;
        }
    };
    const ShapeOptions good;
    expectError("teapot", good, "teapot");
    const double nan = std::nan("");
    const std::vector<std::pair<std::function<void(ShapeOptions&)>, std::string>> cases = {
        {[](ShapeOptions& o) { o.pointCount = 0; }, "points"},
        {[](ShapeOptions& o) { o.pointCount = vdbseg::kMaxShapePoints + 1; }, "points"},
        {[](ShapeOptions& o) { o.noise = -0.01; }, "noise"},
        {[&](ShapeOptions& o) { o.noise = nan; }, "noise"},
        {[](ShapeOptions& o) { o.noise = 0.5; }, "noise"},
        {[](ShapeOptions& o) { o.densityRatio = 0.5; }, "density ratio"},
        {[&](ShapeOptions& o) { o.densityRatio = nan; }, "density ratio"},
        {[](ShapeOptions& o) { o.densityRatio = HUGE_VAL; }, "density ratio"},
    };
    for (const auto& [spoil, mentioned] : cases) {
        ShapeOptions options;
        spoil(options);
        expectError("sphere", options, mentioned);
    }
}

TEST(Shapes, InterrupterStopsGeneration)
{
    struct StopAtOnce : vdbseg::Interrupter
    {
        bool wasInterrupted(int) override { return true; }
    } stop;
    ShapeOptions options;
    options.pointCount = 100000;
    EXPECT_THROW(vdbseg::generateShape("sphere", options, &stop), vdbseg::InterruptedError);
}

// ---------------------------------------------------------------------------
// vdb_segment generate

TEST(GenerateCommand, ListsEveryShapeWithItsPartCount)
{
    const vdbseg::test::ProcessResult result = vdbseg::test::runCli({"generate", "--list"});
    ASSERT_EQ(result.exitCode, 0) << result.err;
    std::istringstream lines(result.out);
    std::string line;
    std::size_t count = 0;
    while (std::getline(lines, line)) {
        std::istringstream fields(line);
        std::string name;
        int parts = 0;
        fields >> name >> parts;
        ASSERT_LT(count, vdbseg::listShapes().size());
        EXPECT_EQ(name, vdbseg::listShapes()[count].name);
        EXPECT_EQ(parts, vdbseg::listShapes()[count].partCount);
        ++count;
    }
    EXPECT_EQ(count, vdbseg::listShapes().size());
}

TEST(GenerateCommand, SameSeedGivesTheSameBytes)
{
    const vdbseg::test::TempDir dir;
    const auto run = [&](const std::string& file, const std::vector<std::string>& extra) {
        std::vector<std::string> args = {"generate", "dumbbell", "-o", dir.file(file).string(),
                                         "--points", "20000", "--noise", "0.002", "--quiet"};
        args.insert(args.end(), extra.begin(), extra.end());
        const vdbseg::test::ProcessResult result = vdbseg::test::runCli(args);
        EXPECT_EQ(result.exitCode, 0) << result.err;
        return vdbseg::test::readFileBytes(dir.file(file));
    };
    const std::string first = run("a.ply", {"--seed", "5"});
    EXPECT_EQ(first.rfind("ply\n", 0), 0u);
    EXPECT_EQ(run("b.ply", {"--seed", "5", "--threads", "1"}), first);
    EXPECT_NE(run("c.ply", {"--seed", "6"}), first);
    const std::string ascii = run("d.ply", {"--seed", "5", "--ascii", "--normals"});
    EXPECT_EQ(ascii.rfind("ply\nformat ascii", 0), 0u);
}

TEST(GenerateCommand, BadUsageExitsWithTwo)
{
    const vdbseg::test::TempDir dir;
    const std::string out = dir.file("out.ply").string();
    const std::vector<std::vector<std::string>> bad = {
        {"generate", "teapot", "-o", out},
        {"generate", "sphere", "-o", out, "--points", "0"},
        {"generate", "sphere", "-o", out, "--noise", "-1"},
        {"generate", "sphere", "-o", out, "--density-ratio", "0.5"},
        {"generate", "sphere"},
        {"generate", "-o", out},
        {"generate", "--list", "sphere"},
        {"generate", "sphere", "-o", out, "--seed", "-1"},
        {"generate", "sphere", "-o", out, "--seed", "99999999999999999999999"},
        {"generate", "sphere", "-o", out, "--noise", "nan"},
        {"generate", "sphere", "-o", ""},
    };
    for (const auto& args : bad) {
        const vdbseg::test::ProcessResult result = vdbseg::test::runCli(args);
        EXPECT_EQ(result.exitCode, 2) << args[1] << ": " << result.err;
        EXPECT_FALSE(result.err.empty());
    }
    EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(GenerateCommand, HelpDescribesEveryOption)
{
    const vdbseg::test::ProcessResult result = vdbseg::test::runCli({"generate", "--help"});
    ASSERT_EQ(result.exitCode, 0);
    for (const char* option : {"--output", "--points", "--noise", "--seed", "--density-ratio",
                               "--normals", "--ascii", "--list", "--threads", "--quiet"}) {
        EXPECT_NE(result.out.find(option), std::string::npos) << option;
    }
}
