// Tests of the point renderer (Render.h) and of `vdb_segment render`.
#include <vdbseg/Error.h>
#include <vdbseg/Render.h>
#include <vdbseg/SegmentationMetrics.h>

#include "SyntheticSurfaces.h"
#include "TestSupport.h"

#include <gtest/gtest.h>
#include <png.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

using vdbseg::Rgb;

/// Points spread evenly on a sphere (Fibonacci lattice) with outward normals.
struct Sphere
{
    std::vector<Eigen::Vector3f> positions;
    std::vector<Eigen::Vector3f> normals;
};

Sphere fibonacciSphere(std::size_t n, float radius = 1.f,
                       const Eigen::Vector3f& centre = Eigen::Vector3f::Zero())
{
    Sphere sphere;
    sphere.normals = vdbseg::test::sampleFibonacciSphere(n);
    for (const Eigen::Vector3f& normal : sphere.normals) sphere.positions.push_back(centre + radius * normal);
    return sphere;
}

vdbseg::RenderOptions flatOptions(int width, int height)
{
    vdbseg::RenderOptions options;
    options.width = width;
    options.height = height;
    options.ambient = 1.f; // flat colours: pixels are exactly the point colours
    options.supersampling = 1;
    return options;
}

bool isBackground(const vdbseg::RgbImage& image, int x, int y, const Rgb& background)
{
    return image.at(x, y) == background;
}

/// The sRGB transfer curve, written out independently of the library's.
double linearOfByte(std::uint8_t v)
{
    const double s = v / 255.0;
    return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
}

double srgbByte(double linear)
{
    const double s = linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1 / 2.4) - 0.055;
    return 255.0 * s;
}

/// Relative luminance (linear light).
double luminance(const Rgb& c)
{
    return 0.2126 * linearOfByte(c[0]) + 0.7152 * linearOfByte(c[1]) + 0.0722 * linearOfByte(c[2]);
}

/// Reads a PNG back with libpng's simplified API, as 8-bit RGB.
vdbseg::RgbImage readPng(const std::filesystem::path& path)
{
    png_image png{};
    png.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&png, path.c_str())) {
        throw std::runtime_error("cannot read " + path.string() + ": " + png.message);
    }
    png.format = PNG_FORMAT_RGB;
    vdbseg::RgbImage image;
    image.width = static_cast<int>(png.width);
    image.height = static_cast<int>(png.height);
    image.pixels.resize(PNG_IMAGE_SIZE(png));
    if (!png_image_finish_read(&png, nullptr, image.pixels.data(), 0, nullptr)) {
        throw std::runtime_error("cannot decode " + path.string() + ": " + png.message);
    }
    return image;
}

// ---------------------------------------------------------------------------
// Camera

TEST(Camera, AxesFollowTheViewConventions)
{
    const std::vector<Eigen::Vector3f> points{{-1, -1, -1}, {1, 1, 1}};
    vdbseg::View front{0.f, 0.f, vdbseg::UpAxis::Y};
    auto camera = vdbseg::frameCamera(points, 100, 100, front);
    EXPECT_TRUE(camera.right.isApprox(Eigen::Vector3f::UnitX()));
    EXPECT_TRUE(camera.up.isApprox(Eigen::Vector3f::UnitY()));
    EXPECT_TRUE(camera.towardViewer.isApprox(Eigen::Vector3f::UnitZ()));

    const vdbseg::View zUp{0.f, 0.f, vdbseg::UpAxis::Z};
    camera = vdbseg::frameCamera(points, 100, 100, zUp);
    EXPECT_TRUE(camera.towardViewer.isApprox(-Eigen::Vector3f::UnitY()));
    EXPECT_TRUE(camera.up.isApprox(Eigen::Vector3f::UnitZ()));

    const vdbseg::View side{90.f, 0.f, vdbseg::UpAxis::Y};
    camera = vdbseg::frameCamera(points, 100, 100, side);
    EXPECT_TRUE(camera.towardViewer.isApprox(Eigen::Vector3f::UnitX(), 1e-6f));

    // Straight from above the right axis stays defined.
    const vdbseg::View top{0.f, 90.f, vdbseg::UpAxis::Y};
    camera = vdbseg::frameCamera(points, 100, 100, top);
    EXPECT_TRUE(camera.towardViewer.isApprox(Eigen::Vector3f::UnitY(), 1e-6f));
    EXPECT_TRUE(camera.right.isApprox(Eigen::Vector3f::UnitX()));
    EXPECT_NEAR(camera.up.dot(camera.right), 0.f, 1e-6f);
}

TEST(Camera, FramesThePointsWithTheMargin)
{
    const std::vector<Eigen::Vector3f> points{{2, 5, 0}, {6, 7, 0}};
    const auto camera = vdbseg::frameCamera(points, 200, 100, vdbseg::View{0.f, 0.f}, 0.1f);
    // 4 x 2 units into 160 x 80 pixels.
    EXPECT_FLOAT_EQ(camera.pixelsPerUnit, 40.f);
    EXPECT_TRUE(camera.project({2, 5, 0}).isApprox(Eigen::Vector2f(20, 90)));
    EXPECT_TRUE(camera.project({6, 7, 0}).isApprox(Eigen::Vector2f(180, 10)));
    EXPECT_LT(camera.depth({4, 6, 1}), camera.depth({4, 6, 0})); // +Z is nearer
}

TEST(Camera, RejectsBadViews)
{
    const std::vector<Eigen::Vector3f> points{{0, 0, 0}};
    EXPECT_THROW(vdbseg::frameCamera(points, 0, 10, {}), vdbseg::ParameterError);
    EXPECT_THROW(vdbseg::frameCamera(points, 10, 10, vdbseg::View{0.f, 91.f}),
                 vdbseg::ParameterError);
    EXPECT_THROW(vdbseg::frameCamera(points, 10, 10, {}, 0.5f), vdbseg::ParameterError);
}

// ---------------------------------------------------------------------------
// Colours

TEST(Colors, PaletteIsFixedAndWellSeparated)
{
    EXPECT_EQ(vdbseg::labelColor(-1), vdbseg::kUnlabeledColor);
    EXPECT_EQ(vdbseg::labelColor(64), vdbseg::labelColor(0));
    const auto distance = [](const Rgb& a, const Rgb& b) {
        return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    };
    for (int i = 0; i < 16; ++i) {
        const Rgb c = vdbseg::labelColor(i);
        EXPECT_GT(distance(c, vdbseg::kUnlabeledColor), 60) << i;
        EXPECT_GT(distance(c, Rgb{255, 255, 255}), 60) << i;
        EXPECT_GT(distance(c, Rgb{0, 0, 0}), 60) << i;
        for (int j = 0; j < i; ++j) {
            // The first 16 labels, the ones neighbouring parts mostly get,
            // differ clearly from each other and from the fixed colours
            // (measured minimum: 65).
            EXPECT_GT(distance(c, vdbseg::labelColor(j)), 60) << i << " vs " << j;
        }
    }
}

TEST(Colors, SequentialMapRisesInLightnessFromVioletToYellow)
{
    double previous = -1;
    for (int i = 0; i <= 255; ++i) {
        const double y = luminance(vdbseg::sequentialColor(i / 255.f));
        // Rounding to 8 bits may flatten a step, never reverse one much.
        EXPECT_GT(y, previous - 1e-3) << i;
        previous = std::max(previous, y);
    }
    const Rgb low = vdbseg::sequentialColor(0.f), high = vdbseg::sequentialColor(1.f);
    EXPECT_LT(luminance(low), 0.06);
    EXPECT_GT(luminance(high), 0.7);
    EXPECT_GT(low[2], low[1]);  // violet-blue: more blue than green
    EXPECT_GT(high[0], high[2]); // yellow: red and green over blue
    EXPECT_GT(high[1], high[2]);
    EXPECT_EQ(vdbseg::sequentialColor(std::nanf("")), vdbseg::kUnlabeledColor);
    EXPECT_EQ(vdbseg::sequentialColor(-3.f), low);
    EXPECT_EQ(vdbseg::sequentialColor(7.f), high);
}

TEST(Colors, ScalarColoursFollowTheMapWithinOneLevel)
{
    std::vector<float> values;
    for (int i = 0; i <= 100; ++i) values.push_back(10.f + i / 10.f);
    values.push_back(std::nanf(""));
    const auto colors = vdbseg::colorsFromScalars(values, {10.f, 20.f});
    for (int i = 0; i <= 100; ++i) {
        const Rgb expected = vdbseg::sequentialColor(i / 100.f);
        for (int c = 0; c < 3; ++c) EXPECT_LE(std::abs(colors[i][c] - expected[c]), 1) << i;
    }
    EXPECT_EQ(colors.back(), vdbseg::kUnlabeledColor);
    const auto constant = vdbseg::colorsFromScalars({3.f, 3.f}, {3.f, 3.f});
    EXPECT_EQ(constant[0], constant[1]);
}

TEST(Colors, PercentileRangeIgnoresOutliersAndNonFiniteValues)
{
    std::vector<float> values;
    for (int i = 0; i <= 99; ++i) values.push_back(static_cast<float>(i));
    values.push_back(1e9f);
    values.push_back(std::numeric_limits<float>::infinity());
    values.push_back(std::nanf(""));
    // 101 finite values: nearest ranks ceil(2.02) = 3 and ceil(98.98) = 99.
    const vdbseg::ScalarRange range = vdbseg::percentileRange(values);
    EXPECT_EQ(range.low, 2.f);
    EXPECT_EQ(range.high, 98.f);
    const vdbseg::ScalarRange all = vdbseg::percentileRange(values, 0.f, 100.f);
    EXPECT_EQ(all.low, 0.f);
    EXPECT_EQ(all.high, 1e9f);
    EXPECT_THROW(vdbseg::percentileRange(values, 50.f, 50.f), vdbseg::ParameterError);
}

// ---------------------------------------------------------------------------
// Rendering

// Unit sphere of 40000 points, spacing ~0.018: the splats (radius one local
// spacing, about 2.5 pixels here; measured spill over the outline: 2.8
// pixels) must close the disc without a hole and spill over its outline by
// at most their radius and a pixel.
TEST(Render, SphereCoversTheExpectedDisc)
{
    const Sphere sphere = fibonacciSphere(40000);
    const vdbseg::RenderOptions options = flatOptions(400, 300);
    const vdbseg::OrthographicCamera camera =
        vdbseg::frameCamera(sphere.positions, 400, 300, options.view);
    const vdbseg::RgbImage image = vdbseg::renderPointCloud(
        sphere.positions, std::vector<Rgb>(sphere.positions.size(), Rgb{200, 30, 30}), {},
        options);
    ASSERT_EQ(image.width, 400);
    ASSERT_EQ(image.height, 300);

    const Eigen::Vector2f centre = camera.project(Eigen::Vector3f::Zero());
    const float radius = camera.pixelsPerUnit; // the sphere's outline, pixels
    const float splat = 0.0177f * camera.pixelsPerUnit; // sqrt(4 pi / 40000)
    std::size_t covered = 0, holes = 0, spills = 0;
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            const float r = (Eigen::Vector2f(x + 0.5f, y + 0.5f) - centre).norm();
            const bool background = isBackground(image, x, y, options.background);
            covered += background ? 0 : 1;
            holes += background && r < radius - 1.f ? 1 : 0;
            spills += !background && r > radius + splat + 1.f ? 1 : 0;
        }
    }
    EXPECT_EQ(holes, 0u);
    EXPECT_EQ(spills, 0u);
    const double disc = M_PI * radius * radius;
    EXPECT_GT(covered, disc);
    EXPECT_LT(covered, M_PI * (radius + splat + 1) * (radius + splat + 1));
}

TEST(Render, DepthTestKeepsTheNearSide)
{
    const Sphere sphere = fibonacciSphere(40000);
    vdbseg::RenderOptions options = flatOptions(300, 300);
    options.view = {40.f, 25.f, vdbseg::UpAxis::Y};
    const auto camera = vdbseg::frameCamera(sphere.positions, 300, 300, options.view);
    const Rgb nearColor{0, 160, 0}, farColor{0, 0, 220};
    std::vector<Rgb> colors;
    for (const auto& p : sphere.positions) {
        colors.push_back(p.dot(camera.towardViewer) > 0 ? nearColor : farColor);
    }
    const vdbseg::RgbImage image = vdbseg::renderPointCloud(sphere.positions, colors, {}, options);

    const Eigen::Vector2f centre = camera.project(Eigen::Vector3f::Zero());
    std::size_t nearPixels = 0, farPixels = 0;
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            const Rgb c = image.at(x, y);
            if (c == nearColor) ++nearPixels;
            if (c == farColor) {
                ++farPixels;
                // Only along the outline can a far point be the front one.
                EXPECT_GT((Eigen::Vector2f(x + 0.5f, y + 0.5f) - centre).norm(),
                          camera.pixelsPerUnit - 3.f);
            }
        }
    }
    EXPECT_GT(nearPixels, 50000u);
    EXPECT_LT(farPixels, nearPixels / 100);

    // The same points in reverse order: the same picture.
    std::vector<Eigen::Vector3f> reversed(sphere.positions.rbegin(), sphere.positions.rend());
    std::vector<Rgb> reversedColors(colors.rbegin(), colors.rend());
    EXPECT_EQ(vdbseg::renderPointCloud(reversed, reversedColors, {}, options).pixels, image.pixels);
}

TEST(Render, LabelImageHoldsExactlyThePaletteColours)
{
    const Sphere sphere = fibonacciSphere(30000);
    std::vector<std::int32_t> labels;
    for (const auto& p : sphere.positions) {
        labels.push_back(std::abs(p.y()) < 0.1f ? vdbseg::kUnlabeled
                                                : (p.x() > 0) + 2 * (p.y() > 0) + 4 * (p.z() > 0));
    }
    vdbseg::RenderOptions options = flatOptions(240, 240);
    options.view = {45.f, 30.f, vdbseg::UpAxis::Y};
    const vdbseg::RgbImage image = vdbseg::renderPointCloud(
        sphere.positions, vdbseg::colorsFromLabels(labels), sphere.normals, options);

    // From (45, 30) the camera sees the octants x > 0, z > 0, both y.
    std::set<Rgb> expected{options.background, vdbseg::kUnlabeledColor};
    for (int octant : {5, 7}) expected.insert(vdbseg::labelColor(octant));
    std::set<Rgb> found;
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) found.insert(image.at(x, y));
    }
    for (const Rgb& c : expected) EXPECT_EQ(found.count(c), 1u);
    // Side octants show near the outline; no colour outside the palette.
    for (const Rgb& c : found) {
        bool known = expected.count(c) != 0;
        for (int octant = 0; octant < 8; ++octant) known = known || c == vdbseg::labelColor(octant);
        EXPECT_TRUE(known) << int(c[0]) << "," << int(c[1]) << "," << int(c[2]);
    }
}

/// Mean luminance of the pixels within @a radius (in units of the outline
/// radius) of where the sphere point @a p (on the unit sphere, seen along
/// -Z) projects.
double discLuminance(const vdbseg::RgbImage& image, const vdbseg::OrthographicCamera& camera,
                     const Eigen::Vector3f& p, float radius)
{
    const Eigen::Vector2f centre = camera.project(p);
    double sum = 0;
    std::size_t count = 0;
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            if ((Eigen::Vector2f(x + 0.5f, y + 0.5f) - centre).norm() > radius * camera.pixelsPerUnit) continue;
            sum += luminance(image.at(x, y));
            ++count;
        }
    }
    return sum / static_cast<double>(count);
}

TEST(Render, DepthBufferShadingMatchesNormalShading)
{
    const Sphere sphere = fibonacciSphere(60000);
    vdbseg::RenderOptions options;
    options.width = options.height = 300;
    options.view = {0.f, 0.f, vdbseg::UpAxis::Y};
    const vdbseg::RgbImage withNormals =
        vdbseg::renderPointCloud(sphere.positions, {}, sphere.normals, options);
    const vdbseg::RgbImage fromDepth = vdbseg::renderPointCloud(sphere.positions, {}, {}, options);

    // Lambert: brightest where the normal points at the light, dimmest
    // where it is square to it (here the mirror point: n.l = 0.02), with
    // normals and from depth alike (measured ratio: 3.35 for both).
    const vdbseg::OrthographicCamera output = vdbseg::frameCamera(sphere.positions, 300, 300, options.view);
    const Eigen::Vector3f light = options.lightDirection.normalized();
    const Eigen::Vector3f lit(light.x(), light.y(), 0.f), dim(-light.x(), -light.y(), 0.f);
    for (const auto* image : {&withNormals, &fromDepth}) {
        EXPECT_GT(discLuminance(*image, output, lit, 0.1f), 2.5 * discLuminance(*image, output, dim, 0.1f));
    }
    // At the centre (normal toward the viewer) the light is exactly
    // ambient + (1 - ambient) l.z times the uniform grey (200 in sRGB).
    const double expected = srgbByte((options.ambient + (1 - options.ambient) * light.z()) *
                                     linearOfByte(200));
    const Eigen::Vector2f middle = output.project(Eigen::Vector3f::Zero());
    EXPECT_NEAR(withNormals.at(static_cast<int>(middle.x()), static_cast<int>(middle.y()))[1],
                expected, 1.0);
    // Pixel by pixel, inside the outline, the depth-buffer normals give
    // nearly the same light (measured: mean difference 0.40 levels of 255,
    // at most 4).
    double difference = 0;
    std::size_t count = 0;
    const Eigen::Vector2f centre = output.project(Eigen::Vector3f::Zero());
    for (int y = 0; y < 300; ++y) {
        for (int x = 0; x < 300; ++x) {
            if ((Eigen::Vector2f(x + 0.5f, y + 0.5f) - centre).norm() > 0.95f * output.pixelsPerUnit) continue;
            difference += std::abs(withNormals.at(x, y)[1] - fromDepth.at(x, y)[1]);
            ++count;
        }
    }
    EXPECT_LT(difference / count, 1.0);
}

TEST(Render, DoesNotDependOnTheThreadCount)
{
    const Sphere sphere = fibonacciSphere(50000);
    std::vector<Rgb> colors;
    for (std::size_t i = 0; i < sphere.positions.size(); ++i) colors.push_back(vdbseg::labelColor(i % 7));
    vdbseg::RenderOptions options;
    options.width = 320;
    options.height = 200;
    const vdbseg::RgbImage parallel = vdbseg::renderPointCloud(sphere.positions, colors, {}, options);
    const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    EXPECT_EQ(vdbseg::renderPointCloud(sphere.positions, colors, {}, options).pixels, parallel.pixels);
}

TEST(Render, HandlesTinyAndDegenerateClouds)
{
    const vdbseg::RenderOptions options = flatOptions(20, 10);
    const vdbseg::RgbImage empty = vdbseg::renderPointCloud({}, {}, {}, options);
    EXPECT_EQ(empty.pixels, std::vector<std::uint8_t>(600, 255));
    const vdbseg::RgbImage one = vdbseg::renderPointCloud({{1.f, 2.f, 3.f}}, {Rgb{1, 2, 3}}, {}, options);
    EXPECT_EQ(one.at(10, 5), (Rgb{1, 2, 3}));
}

// 200000 points within 0.001 of each other and one point 1000 away: the
// splat-size grid puts the cluster in one cell; the candidate cap must keep
// this from taking 200000^2 distance evaluations (it would run for minutes).
TEST(Render, HandlesADenseClusterFarFromAnOutlier)
{
    std::vector<Eigen::Vector3f> points = fibonacciSphere(200000, 0.001f).positions;
    points.emplace_back(1000.f, 0.f, 0.f);
    const vdbseg::RgbImage image = vdbseg::renderPointCloud(points, {}, {}, flatOptions(200, 100));
    std::size_t covered = 0;
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) covered += image.at(x, y) == Rgb{255, 255, 255} ? 0 : 1;
    }
    EXPECT_GE(covered, 2u); // the cluster and the outlier, a pixel or more each
}

TEST(Render, RejectsMismatchedInputs)
{
    const std::vector<Eigen::Vector3f> points{{0, 0, 0}, {1, 0, 0}};
    vdbseg::RenderOptions options = flatOptions(10, 10);
    EXPECT_THROW(vdbseg::renderPointCloud(points, {Rgb{}}, {}, options), vdbseg::ParameterError);
    EXPECT_THROW(vdbseg::renderPointCloud(points, {}, {{0, 0, 1}}, options), vdbseg::ParameterError);
    options.supersampling = 5;
    EXPECT_THROW(vdbseg::renderPointCloud(points, {}, {}, options), vdbseg::ParameterError);
    options = flatOptions(0, 10);
    EXPECT_THROW(vdbseg::renderPointCloud(points, {}, {}, options), vdbseg::ParameterError);
}

// ---------------------------------------------------------------------------
// PNG

TEST(Png, RoundTripsThroughLibpng)
{
    vdbseg::RgbImage image;
    image.width = 37;
    image.height = 23;
    for (int i = 0; i < 37 * 23 * 3; ++i) image.pixels.push_back(static_cast<std::uint8_t>(i * 7));
    const vdbseg::test::TempDir dir;
    vdbseg::writePng(image, dir.file("picture.png"));
    const vdbseg::RgbImage back = readPng(dir.file("picture.png"));
    EXPECT_EQ(back.width, 37);
    EXPECT_EQ(back.height, 23);
    EXPECT_EQ(back.pixels, image.pixels);
    // No time stamp: the same image, the same bytes.
    vdbseg::writePng(image, dir.file("again.png"));
    EXPECT_EQ(vdbseg::test::readFileBytes(dir.file("again.png")),
              vdbseg::test::readFileBytes(dir.file("picture.png")));
}

TEST(Png, FailsCleanlyWhereItCannotWrite)
{
    vdbseg::RgbImage image;
    image.width = image.height = 2;
    image.pixels.assign(12, 0);
    const vdbseg::test::TempDir dir;
    EXPECT_THROW(vdbseg::writePng(image, dir.file("missing/picture.png")), vdbseg::Error);
    image.pixels.pop_back();
    EXPECT_THROW(vdbseg::writePng(image, dir.file("picture.png")), vdbseg::ParameterError);
    EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

// ---------------------------------------------------------------------------
// The `render` command.

/// An ASCII PLY sphere with normals and an integer "label" (by octant).
std::string spherePly(std::size_t n)
{
    const Sphere sphere = fibonacciSphere(n);
    std::ostringstream ply;
    ply << "ply\nformat ascii 1.0\nelement vertex " << n
        << "\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\n"
           "property float ny\nproperty float nz\nproperty int label\nproperty float height\n"
           "end_header\n";
    for (std::size_t i = 0; i < n; ++i) {
        const auto& p = sphere.positions[i];
        ply << p.x() << ' ' << p.y() << ' ' << p.z() << ' ' << p.x() << ' ' << p.y() << ' '
            << p.z() << ' ' << (p.x() > 0) + 2 * (p.y() > 0) << ' ' << p.y() << '\n';
    }
    return ply.str();
}

class RenderCommand : public ::testing::Test
{
protected:
    void SetUp() override { vdbseg::test::writeFileBytes(mInput, spherePly(5000)); }
    vdbseg::test::TempDir mDir;
    std::filesystem::path mInput = mDir.file("sphere.ply");
};

TEST_F(RenderCommand, WritesAPngOfTheRequestedSize)
{
    const auto output = mDir.file("sphere.png");
    const auto run = vdbseg::test::runCli({"render", mInput.string(), "-o", output.string(),
                                           "--size", "64x48", "--view", "10,-20", "--quiet"});
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const vdbseg::RgbImage image = readPng(output);
    EXPECT_EQ(image.width, 64);
    EXPECT_EQ(image.height, 48);
    EXPECT_EQ(image.at(0, 0), (Rgb{255, 255, 255}));
    EXPECT_NE(image.at(32, 24), (Rgb{255, 255, 255}));

    const auto byHeight = vdbseg::test::runCli({"render", mInput.string(), "-o", output.string(),
                                                "--color", "height", "--background", "black",
                                                "--size", "64x48", "--quiet"});
    ASSERT_EQ(byHeight.exitCode, 0) << byHeight.err;
    EXPECT_EQ(readPng(output).at(0, 0), (Rgb{0, 0, 0}));
}

TEST_F(RenderCommand, ReportsBadPropertiesAndOptions)
{
    const auto output = mDir.file("out.png");
    const auto missing = vdbseg::test::runCli(
        {"render", mInput.string(), "-o", output.string(), "--color", "curvature"});
    EXPECT_EQ(missing.exitCode, 1);
    EXPECT_NE(missing.err.find("curvature"), std::string::npos) << missing.err;
    EXPECT_NE(missing.err.find("sphere.ply"), std::string::npos) << missing.err;

    const auto badView = vdbseg::test::runCli(
        {"render", mInput.string(), "-o", output.string(), "--view", "30"});
    EXPECT_EQ(badView.exitCode, 2);
    EXPECT_NE(badView.err.find("--view"), std::string::npos) << badView.err;

    const auto badSize = vdbseg::test::runCli(
        {"render", mInput.string(), "-o", output.string(), "--size", "0x10"});
    EXPECT_EQ(badSize.exitCode, 2);
    EXPECT_FALSE(std::filesystem::exists(output));
    // Beyond int: named as typed, not as the wrapped number a cast gives.
    const auto hugeSize = vdbseg::test::runCli(
        {"render", mInput.string(), "-o", output.string(), "--size", "99999999999999999999x1"});
    EXPECT_EQ(hugeSize.exitCode, 2);
    EXPECT_NE(hugeSize.err.find("--size '99999999999999999999x1'"), std::string::npos) << hugeSize.err;
    EXPECT_FALSE(std::filesystem::exists(output));

    // The colour map's options are checked whatever --color draws: the
    // default here colours by label, which needs neither.
    for (const std::vector<std::string>& bad :
         {std::vector<std::string>{"--range", "1,0"}, {"--range", "x"}, {"--percentiles", "50,20"},
          {"--percentiles", "0,101"}, {"--percentiles", "nan,50"}}) {
        std::vector<std::string> args = {"render", mInput.string(), "-o", output.string()};
        args.insert(args.end(), bad.begin(), bad.end());
        const auto run = vdbseg::test::runCli(args);
        EXPECT_EQ(run.exitCode, 2) << bad[0] << ' ' << bad[1] << ": " << run.err;
        EXPECT_NE(run.err.find(bad[0]), std::string::npos) << run.err;
        EXPECT_FALSE(std::filesystem::exists(output)) << bad[0] << ' ' << bad[1];
    }

    const std::string before = vdbseg::test::readFileBytes(mInput);
    const auto overInput = vdbseg::test::runCli({"render", mInput.string(), "-o", mInput.string()});
    EXPECT_EQ(overInput.exitCode, 2);
    EXPECT_NE(overInput.err.find("is the input file"), std::string::npos) << overInput.err;
    EXPECT_EQ(vdbseg::test::readFileBytes(mInput), before);
}

TEST_F(RenderCommand, HelpDescribesEveryOption)
{
    const auto run = vdbseg::test::runCli({"render", "--help"});
    EXPECT_EQ(run.exitCode, 0);
    for (const char* option : {"--color", "--view", "--size", "--background", "--up", "--range",
                               "--percentiles", "--point-scale", "--point-radius", "--ambient",
                               "--supersampling", "--threads"}) {
        EXPECT_NE(run.out.find(option), std::string::npos) << option;
    }
}

} // namespace
