// Camera and rasterisation of Render.h.
#include <vdbseg/Render.h>

#include "ColorSpace.h"

#include <vdbseg/Error.h>
#include <vdbseg/PointCloud.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <Eigen/Dense>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

namespace vdbseg {

namespace {

/// The orbit's axes: the up axis, where the camera sits at azimuth 0
/// (forward) and the screen's right at azimuth 0 (up x forward).
struct OrbitAxes
{
    Eigen::Vector3f up, forward, right;
};

OrbitAxes orbitAxes(UpAxis up)
{
    using V = Eigen::Vector3f;
    switch (up) {
    case UpAxis::X: return {V::UnitX(), V::UnitY(), V::UnitZ()};
    case UpAxis::Z: return {V::UnitZ(), -V::UnitY(), V::UnitX()};
    case UpAxis::Y: break;
    }
    return {V::UnitY(), V::UnitZ(), V::UnitX()};
}

/// Neighbours per point that set its splat size: on a regular sampling the
/// third is as near as the first, where the sampling is uneven (decimated
/// meshes, random samples) it reaches across the gaps that the nearest one
/// would leave open.
constexpr int kSpacingNeighbor = 3;
constexpr std::size_t kMaxCandidates = 1024;

/// Per point, the distance to its kSpacingNeighbor-th nearest other point,
/// world units.
///
/// The points are bucketed in a grid of cells sorted by key (one parallel
/// sort; a k-d tree build is sequential in nanoflann 1.4 and took a third of
/// the time of a 1M-point render). Each cell gathers the points of the 27
/// cells around it once, which holds every neighbour within one cell size;
/// points with fewer neighbours that close get the mean of the others.
std::vector<float> localSpacing(const std::vector<Eigen::Vector3f>& positions)
{
    const std::size_t n = positions.size();
    if (n < 2) return std::vector<float>(n, 0.f);
    const BoundingBox bounds = computeBounds(positions);
    const float diagonal = bounds.diagonal();
    if (!(diagonal > 0.f)) return std::vector<float>(n, 0.f);
    // n points on a surface that spans the box lie about diagonal / sqrt(n)
    // apart: cells twice that hold a few neighbours of most points. 21 bits
    // per axis keep a cell's key in 64 bits.
    const float cell = std::max(2.f * diagonal / std::sqrt(static_cast<float>(n)),
                                (bounds.max - bounds.min).maxCoeff() / static_cast<float>(1 << 20));
    constexpr std::int64_t kCellsPerAxis = std::int64_t{1} << 21, kMask = kCellsPerAxis - 1;
    const auto keyOf = [](std::int64_t x, std::int64_t y, std::int64_t z) {
        return static_cast<std::uint64_t>((x << 42) | (y << 21) | z);
    };
    std::vector<std::pair<std::uint64_t, std::uint32_t>> entries(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 14),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
            const Eigen::Array3f c = ((positions[i] - bounds.min) / cell).array().floor();
            entries[i] = {keyOf(static_cast<std::int64_t>(c[0]), static_cast<std::int64_t>(c[1]),
                                static_cast<std::int64_t>(c[2])),
                          static_cast<std::uint32_t>(i)};
        }
    });
    tbb::parallel_sort(entries.begin(), entries.end());
    std::vector<std::uint64_t> cellKeys;
    std::vector<std::size_t> cellStarts;
    for (std::size_t e = 0; e < n; ++e) {
        if (e == 0 || entries[e].first != entries[e - 1].first) {
            cellKeys.push_back(entries[e].first);
            cellStarts.push_back(e);
        }
    }
    cellStarts.push_back(n);

    std::vector<float> spacing(n, -1.f); // -1: no kSpacingNeighbor-th neighbour within a cell
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cellKeys.size(), 64),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        std::vector<std::uint32_t> candidates;
        for (std::size_t c = range.begin(); c < range.end(); ++c) {
            const std::int64_t x = static_cast<std::int64_t>(cellKeys[c] >> 42) & kMask;
            const std::int64_t y = static_cast<std::int64_t>(cellKeys[c] >> 21) & kMask;
            const std::int64_t z = static_cast<std::int64_t>(cellKeys[c]) & kMask;
            // The cell's own points first, so that the candidate cap below
            // keeps the nearest cell.
            candidates.clear();
            for (std::size_t e = cellStarts[c]; e < cellStarts[c + 1]; ++e) {
                candidates.push_back(entries[e].second);
            }
            for (std::int64_t dz = -1; dz <= 1; ++dz) {
                for (std::int64_t dy = -1; dy <= 1; ++dy) {
                    for (std::int64_t dx = -1; dx <= 1; ++dx) {
                        if ((dx == 0 && dy == 0 && dz == 0) ||
                            std::min({x + dx, y + dy, z + dz}) < 0 ||
                            std::max({x + dx, y + dy, z + dz}) >= kCellsPerAxis) {
                            continue;
                        }
                        const std::uint64_t key = keyOf(x + dx, y + dy, z + dz);
                        const auto found = std::lower_bound(cellKeys.begin(), cellKeys.end(), key);
                        if (found == cellKeys.end() || *found != key) continue;
                        const std::size_t j = static_cast<std::size_t>(found - cellKeys.begin());
                        for (std::size_t e = cellStarts[j]; e < cellStarts[j + 1]; ++e) {
                            candidates.push_back(entries[e].second);
                        }
                    }
                }
            }
            for (std::size_t e = cellStarts[c]; e < cellStarts[c + 1]; ++e) {
                const std::uint32_t i = entries[e].second;
                // The kSpacingNeighbor smallest squared distances, ascending.
                std::array<float, kSpacingNeighbor> nearest;
                nearest.fill(cell * cell);
                int count = 0;
                // A few hundred candidates on ordinary clouds; the cap keeps
                // a dense cluster in a box stretched by a far outlier (most
                // points in one cell) from costing n^2, at the price of an
                // approximate spacing there.
                const std::size_t examined = std::min(candidates.size(), kMaxCandidates);
                for (std::size_t k = 0; k < examined; ++k) {
                    const std::uint32_t j = candidates[k];
                    if (j == i) continue;
                    float d2 = (positions[j] - positions[i]).squaredNorm();
                    if (d2 > nearest.back()) continue;
                    count += 1;
                    for (float& slot : nearest) {
                        if (d2 < slot) std::swap(d2, slot);
                    }
                }
                if (count >= kSpacingNeighbor) spacing[i] = std::sqrt(nearest.back());
            }
        }
    });

    double sum = 0.0;
    std::size_t measured = 0;
    for (const float d : spacing) {
        if (d >= 0.f) sum += d, ++measured;
    }
    const float fallback =
        measured > 0 ? static_cast<float>(sum / static_cast<double>(measured)) : cell;
    for (float& d : spacing) {
        if (d < 0.f) d = fallback;
    }
    return spacing;
}

/// Per pixel, (depth bits << 32 | point index) of the nearest point: for
/// non-negative floats the bit patterns order like the values, so one atomic
/// minimum per pixel is the depth test, with ties going to the lower index
/// whatever the order of the threads.
constexpr std::uint64_t kNoPoint = std::numeric_limits<std::uint64_t>::max();

std::uint64_t depthKey(float normalizedDepth, std::uint32_t index)
{
    std::uint32_t bits = 0;
    std::memcpy(&bits, &normalizedDepth, sizeof bits);
    return (std::uint64_t{bits} << 32) | index;
}

float keyDepth(std::uint64_t key)
{
    const std::uint32_t bits = static_cast<std::uint32_t>(key >> 32);
    float depth = 0.f;
    std::memcpy(&depth, &bits, sizeof depth);
    return depth;
}

void keepNearest(std::atomic<std::uint64_t>& pixel, std::uint64_t key)
{
    std::uint64_t current = pixel.load(std::memory_order_relaxed);
    while (key < current && !pixel.compare_exchange_weak(current, key, std::memory_order_relaxed)) {
    }
}

/// What the shading pass needs to know of the depth buffer.
struct DepthBuffer
{
    int width = 0, height = 0;
    std::vector<std::uint32_t> point; ///< winning point per pixel, or kNone
    std::vector<float> depth;         ///< its depth, world units
    static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
};

/// Normal (view coordinates) of the surface the depth buffer shows at
/// (x, y): a least-squares plane through the depths of the covered pixels
/// within @a window, leaving out those more than @a maxJump away in depth
/// (another surface behind or in front).
Eigen::Vector3f depthBufferNormal(const DepthBuffer& buffer, int x, int y, int window,
                                  float maxJump, float unitsPerPixel)
{
    const float centre = buffer.depth[static_cast<std::size_t>(y) * buffer.width + x];
    double n = 0, sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, syy = 0, sxz = 0, syz = 0;
    for (int j = std::max(0, y - window); j <= std::min(buffer.height - 1, y + window); ++j) {
        for (int i = std::max(0, x - window); i <= std::min(buffer.width - 1, x + window); ++i) {
            const std::size_t k = static_cast<std::size_t>(j) * buffer.width + i;
            if (buffer.point[k] == DepthBuffer::kNone) continue;
            const double dz = buffer.depth[k] - centre;
            if (std::abs(dz) > maxJump) continue;
            // World units along the screen's right and up axes.
            const double dx = (i - x) * unitsPerPixel, dy = (y - j) * unitsPerPixel;
            n += 1;
            sx += dx, sy += dy, sz += dz;
            sxx += dx * dx, sxy += dx * dy, syy += dy * dy, sxz += dx * dz, syz += dy * dz;
        }
    }
    const double cxx = sxx - sx * sx / n, cxy = sxy - sx * sy / n, cyy = syy - sy * sy / n;
    const double cxz = sxz - sx * sz / n, cyz = syz - sy * sz / n;
    const double determinant = cxx * cyy - cxy * cxy;
    // Too few pixels to span a plane: face the viewer.
    if (!(determinant > 1e-6 * (cxx + cyy) * (cxx + cyy))) return Eigen::Vector3f::UnitZ();
    // depth = a x + b y: the surface z = -depth has the normal (a, b, 1).
    const double a = (cyy * cxz - cxy * cyz) / determinant;
    const double b = (cxx * cyz - cxy * cxz) / determinant;
    return Eigen::Vector3d(a, b, 1.0).normalized().cast<float>();
}

void checkRenderOptions(const RenderOptions& options, std::size_t n, std::size_t colorCount,
                        std::size_t normalCount)
{
    const auto fail = [](const std::string& message) { throw ParameterError(message); };
    const auto outside = [](int size) { return size < 1 || size > kMaxImageSide; };
    if (outside(options.width) || outside(options.height)) {
        fail("image size " + std::to_string(options.width) + "x" + std::to_string(options.height) +
             ": width and height must be in 1.." + std::to_string(kMaxImageSide));
    }
    if (options.supersampling < 1 || options.supersampling > 4) {
        fail("supersampling " + std::to_string(options.supersampling) + ": must be in 1..4");
    }
    if (!(options.ambient >= 0.f && options.ambient <= 1.f)) {
        fail("ambient " + std::to_string(options.ambient) + ": must be in [0, 1]");
    }
    if (!(options.pointRadius >= 0.f && std::isfinite(options.pointRadius))) {
        fail("point radius " + std::to_string(options.pointRadius) + ": must be >= 0");
    }
    if (!(options.lightDirection.allFinite() && options.lightDirection.norm() > 0.f)) {
        fail("light direction: must be a finite, non-zero vector");
    }
    if (!(options.pointScale > 0.f && std::isfinite(options.pointScale))) {
        fail("point scale " + std::to_string(options.pointScale) + ": must be > 0");
    }
    if (colorCount != 0 && colorCount != n) {
        fail(std::to_string(colorCount) + " colours for " + std::to_string(n) + " points");
    }
    if (normalCount != 0 && normalCount != n) {
        fail(std::to_string(normalCount) + " normals for " + std::to_string(n) + " points");
    }
}

} // namespace

Eigen::Vector2f OrthographicCamera::project(const Eigen::Vector3f& p) const
{
    const Eigen::Vector3f offset = p - target;
    const Eigen::Vector2f plane(offset.dot(right), offset.dot(up));
    const Eigen::Vector2f fromCentre = (plane - planeCenter) * pixelsPerUnit;
    return {0.5f * width + fromCentre.x(), 0.5f * height - fromCentre.y()};
}

OrthographicCamera frameCamera(const std::vector<Eigen::Vector3f>& positions, int width,
                               int height, const View& view, float margin)
{
    if (width < 1 || height < 1) {
        throw ParameterError("image size " + std::to_string(width) + "x" +
                             std::to_string(height) + ": must be positive");
    }
    if (!(margin >= 0.f && margin < 0.5f)) {
        throw ParameterError("margin " + std::to_string(margin) + ": must be in [0, 0.5)");
    }
    if (!(std::abs(view.elevationDegrees) <= 90.f) || !std::isfinite(view.azimuthDegrees)) {
        throw ParameterError("view " + std::to_string(view.azimuthDegrees) + "," +
                             std::to_string(view.elevationDegrees) +
                             ": the elevation must be in [-90, 90] degrees");
    }
    const OrbitAxes axes = orbitAxes(view.up);
    const float azimuth = view.azimuthDegrees * static_cast<float>(M_PI) / 180.f;
    const float elevation = view.elevationDegrees * static_cast<float>(M_PI) / 180.f;

    OrthographicCamera camera;
    camera.width = width;
    camera.height = height;
    // up x (camera direction) is cos(elevation) times this, so the right
    // axis stays defined from straight above or below.
    camera.right = (std::cos(azimuth) * axes.right - std::sin(azimuth) * axes.forward).normalized();
    camera.towardViewer = (std::cos(elevation) * (std::cos(azimuth) * axes.forward +
                                                  std::sin(azimuth) * axes.right) +
                           std::sin(elevation) * axes.up)
                              .normalized();
    camera.up = camera.towardViewer.cross(camera.right).normalized();
    if (positions.empty()) return camera;

    const BoundingBox bounds = computeBounds(positions);
    camera.target = (bounds.min + bounds.max) / 2;
    Eigen::Vector2f planeLow = Eigen::Vector2f::Constant(std::numeric_limits<float>::max());
    Eigen::Vector2f planeHigh = -planeLow;
    for (const Eigen::Vector3f& p : positions) {
        const Eigen::Vector3f offset = p - camera.target;
        const Eigen::Vector2f plane(offset.dot(camera.right), offset.dot(camera.up));
        planeLow = planeLow.cwiseMin(plane);
        planeHigh = planeHigh.cwiseMax(plane);
    }
    camera.planeCenter = (planeLow + planeHigh) / 2;
    const Eigen::Vector2f extent = planeHigh - planeLow;
    const float fitX = extent.x() > 0.f ? width * (1 - 2 * margin) / extent.x()
                                        : std::numeric_limits<float>::infinity();
    const float fitY = extent.y() > 0.f ? height * (1 - 2 * margin) / extent.y()
                                        : std::numeric_limits<float>::infinity();
    camera.pixelsPerUnit = std::min(fitX, fitY);
    if (!std::isfinite(camera.pixelsPerUnit)) {
        // A single point, or points in one line of sight.
        const float diagonal = bounds.diagonal();
        camera.pixelsPerUnit = diagonal > 0.f ? std::min(width, height) / diagonal : 1.f;
    }
    return camera;
}

RgbImage renderPointCloud(const std::vector<Eigen::Vector3f>& positions,
                          const std::vector<Rgb>& colors,
                          const std::vector<Eigen::Vector3f>& normals,
                          const RenderOptions& options, Interrupter* interrupter)
{
    ScopedOperation operation(interrupter, "render");
    const std::size_t n = positions.size();
    checkRenderOptions(options, n, colors.size(), normals.size());
    if (n > DepthBuffer::kNone) throw ParameterError("too many points to render");

    const int ss = options.supersampling;
    DepthBuffer buffer;
    buffer.width = options.width * ss;
    buffer.height = options.height * ss;
    const std::size_t pixelCount = static_cast<std::size_t>(buffer.width) * buffer.height;
    const OrthographicCamera camera =
        frameCamera(positions, buffer.width, buffer.height, options.view);

    // Splat radii in pixels: at least the pixel a point falls in, at most a
    // size that keeps one splat from costing more than a few thousand pixels.
    std::vector<float> radii = options.pointRadius > 0.f
                                   ? std::vector<float>(n, options.pointRadius)
                                   : localSpacing(positions);
    const float scale = options.pointRadius > 0.f ? 1.f : options.pointScale;
    double radiusSum = 0.0;
    for (float& r : radii) {
        r = std::clamp(scale * r * camera.pixelsPerUnit, 0.5f * ss, 32.f * ss);
        radiusSum += r;
    }
    const float meanRadiusPixels = n > 0 ? static_cast<float>(radiusSum / n) : 0.5f * ss;

    float nearest = std::numeric_limits<float>::max(), farthest = -nearest;
    for (const Eigen::Vector3f& p : positions) {
        nearest = std::min(nearest, camera.depth(p));
        farthest = std::max(farthest, camera.depth(p));
    }
    const float depthSpan = farthest > nearest ? farthest - nearest : 1.f;

    // Depth pass.
    std::vector<std::atomic<std::uint64_t>> keys(pixelCount);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pixelCount, 1 << 16),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t k = range.begin(); k < range.end(); ++k) {
            keys[k].store(kNoPoint, std::memory_order_relaxed);
        }
    });
    const auto pixelOf = [](float coordinate) { return static_cast<int>(std::floor(coordinate)); };
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        checkInterrupt(interrupter, static_cast<int>(50 * range.begin() / n));
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
            const float radiusPixels = radii[i], r2 = radiusPixels * radiusPixels;
            const Eigen::Vector2f centre = camera.project(positions[i]);
            const std::uint64_t key = depthKey(
                std::clamp((camera.depth(positions[i]) - nearest) / depthSpan, 0.f, 1.f),
                static_cast<std::uint32_t>(i));
            const int x0 = std::max(0, pixelOf(centre.x() - radiusPixels));
            const int x1 = std::min(buffer.width - 1, pixelOf(centre.x() + radiusPixels));
            const int y0 = std::max(0, pixelOf(centre.y() - radiusPixels));
            const int y1 = std::min(buffer.height - 1, pixelOf(centre.y() + radiusPixels));
            const int ownX = pixelOf(centre.x()), ownY = pixelOf(centre.y());
            for (int y = y0; y <= y1; ++y) {
                for (int x = x0; x <= x1; ++x) {
                    const float dx = x + 0.5f - centre.x(), dy = y + 0.5f - centre.y();
                    if (dx * dx + dy * dy <= r2 || (x == ownX && y == ownY)) {
                        keepNearest(keys[static_cast<std::size_t>(y) * buffer.width + x], key);
                    }
                }
            }
        }
    });

    buffer.point.resize(pixelCount);
    buffer.depth.resize(pixelCount);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pixelCount, 1 << 16),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t k = range.begin(); k < range.end(); ++k) {
            const std::uint64_t key = keys[k].load(std::memory_order_relaxed);
            const bool empty = key == kNoPoint;
            buffer.point[k] = empty ? DepthBuffer::kNone : static_cast<std::uint32_t>(key);
            buffer.depth[k] = empty ? 0.f : nearest + keyDepth(key) * depthSpan;
        }
    });
    std::vector<std::atomic<std::uint64_t>>().swap(keys);

    // Shading, in linear light, fused with the supersampling average: each
    // output pixel is the mean of its ss x ss shaded samples.
    const float unitsPerPixel = 1.f / camera.pixelsPerUnit;
    const int window = std::clamp(static_cast<int>(std::lround(1.5f * meanRadiusPixels)), 2, 12);
    // A slope up to about 70 degrees, plus the steps between flat splats.
    const float maxJump = (3.f * window + 2.f * meanRadiusPixels) * unitsPerPixel;
    const Eigen::Vector3f light = options.lightDirection.normalized();
    const Eigen::Vector3f background = color::toLinear(options.background);
    const Eigen::Vector3f uniform = color::toLinear(Rgb{200, 200, 200});
    const auto shade = [&](int x, int y) -> Eigen::Vector3f {
        const std::uint32_t i = buffer.point[static_cast<std::size_t>(y) * buffer.width + x];
        if (i == DepthBuffer::kNone) return background;
        Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
        if (normals.empty()) {
            normal = depthBufferNormal(buffer, x, y, window, maxJump, unitsPerPixel);
        } else {
            const Eigen::Vector3f& world = normals[i];
            const Eigen::Vector3f view(world.dot(camera.right), world.dot(camera.up),
                                       world.dot(camera.towardViewer));
            if (view.allFinite() && view.norm() > 1e-20f) normal = view.normalized();
        }
        const float brightness =
            options.ambient + (1 - options.ambient) * std::abs(normal.dot(light));
        return brightness * (colors.empty() ? uniform : color::toLinear(colors[i]));
    };

    RgbImage image;
    image.width = options.width;
    image.height = options.height;
    image.pixels.resize(3 * static_cast<std::size_t>(image.width) * image.height);
    tbb::parallel_for(tbb::blocked_range<int>(0, image.height, 4),
                      [&](const tbb::blocked_range<int>& rows) {
        checkInterrupt(interrupter, 50 + 50 * rows.begin() / image.height);
        for (int y = rows.begin(); y < rows.end(); ++y) {
            for (int x = 0; x < image.width; ++x) {
                Eigen::Vector3f sum = Eigen::Vector3f::Zero();
                for (int j = 0; j < ss; ++j) {
                    for (int i = 0; i < ss; ++i) sum += shade(x * ss + i, y * ss + j);
                }
                const Rgb pixel = color::fromLinear(sum / static_cast<float>(ss * ss));
                const std::ptrdiff_t offset = 3 * (static_cast<std::ptrdiff_t>(y) * image.width + x);
                std::copy(pixel.begin(), pixel.end(), image.pixels.begin() + offset);
            }
        }
    });
    return image;
}

} // namespace vdbseg
