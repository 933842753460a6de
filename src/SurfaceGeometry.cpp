#include <vdbseg/SurfaceGeometry.h>

#include "CurvatureDetail.h"
#include "GeometryKernels.h"

#include <vdbseg/Error.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <utility>

namespace vdbseg {

namespace {

template <typename Body>
void forEachPoint(std::size_t n, const Body& body)
{
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t j = range.begin(); j < range.end(); ++j) body(j);
    });
}

/// Mean of the positive entries of @a values (0 when none), summed in order.
float meanOfPositive(const std::vector<float>& values)
{
    double sum = 0.0;
    std::size_t count = 0;
    for (float v : values) {
        if (v > 0.f) sum += v, ++count;
    }
    return count == 0 ? 0.f : static_cast<float>(sum / double(count));
}

/// values[order[j]] for every j: a per-point vector taken into spatial order.
template <typename T>
std::vector<T> gather(const std::vector<T>& values, const std::vector<std::uint32_t>& order)
{
    if (values.empty()) return {};
    std::vector<T> result(order.size());
    forEachPoint(order.size(), [&](std::size_t j) { result[j] = values[order[j]]; });
    return result;
}

/// The inverse of gather(): a per-point vector taken back to the cloud's order.
template <typename T>
void scatter(std::vector<T>& values, const std::vector<std::uint32_t>& order)
{
    if (values.empty()) return;
    std::vector<T> result(order.size());
    forEachPoint(order.size(), [&](std::size_t j) { result[order[j]] = values[j]; });
    values = std::move(result);
}

/// The graph of spatially ordered points renumbered to the cloud's order.
NeighborGraph scatterGraph(const NeighborGraph& sorted, const std::vector<std::uint32_t>& order)
{
    const std::size_t n = order.size();
    std::vector<std::uint32_t> place(n);
    forEachPoint(n, [&](std::size_t j) { place[order[j]] = static_cast<std::uint32_t>(j); });
    NeighborGraph graph;
    graph.offsets.resize(n + 1);
    graph.offsets[0] = 0;
    for (std::size_t i = 0; i < n; ++i) graph.offsets[i + 1] = graph.offsets[i] + sorted.degree(place[i]);
    graph.indices.resize(sorted.indices.size());
    graph.distances.resize(sorted.distances.size());
    forEachPoint(n, [&](std::size_t i) {
        std::size_t out = graph.offsets[i];
        for (std::size_t e = sorted.offsets[place[i]]; e < sorted.offsets[place[i] + 1]; ++e, ++out) {
            graph.indices[out] = order[sorted.indices[e]];
            graph.distances[out] = sorted.distances[e];
        }
    });
    return graph;
}

void scatterGeometry(SurfaceGeometry& geometry, const std::vector<std::uint32_t>& order)
{
    NormalField& normals = geometry.normals;
    scatter(normals.normals, order);
    scatter(normals.degenerate, order);
    scatter(normals.surfaceVariation, order);
    PrincipalCurvatures& curvatures = geometry.curvatures;
    scatter(curvatures.k1, order);
    scatter(curvatures.k2, order);
    scatter(curvatures.gaussian, order);
    scatter(curvatures.mean, order);
    scatter(curvatures.direction1, order);
    scatter(curvatures.direction2, order);
    scatter(curvatures.degenerate, order);
}

/// Where the fit succeeded, replaces the estimated @a normal of point @a i by
/// the fitted one (curvatures.fittedNormals); a kept input normal stays, and
/// the principal directions (tangent to the fitted normal) are turned into
/// its tangent plane.
void adoptFittedNormal(PrincipalCurvatures& curvatures, std::size_t i, bool inputNormal,
                       Eigen::Vector3f& normal)
{
    if (curvatures.degenerate[i]) return;
    if (!inputNormal) {
        normal = curvatures.fittedNormals[i];
        return;
    }
    if (curvatures.direction1.empty()) return;
    const Eigen::Vector3f d1 = curvatures.direction1[i];
    curvatures.direction1[i] = (d1 - d1.dot(normal) * normal).normalized();
    curvatures.direction2[i] = normal.cross(curvatures.direction1[i]);
}

/// Normals and raw curvatures of spatially ordered points through the public
/// sub-stages, keeping the neighbour graph.
void estimateThroughGraph(const NeighborIndex& index, const std::vector<Eigen::Vector3f>& positions,
                          const std::vector<Eigen::Vector3f>& inputNormals,
                          const detail::NeighborhoodRule& rule, const GeometryOptions& options,
                          const CurvatureOptions& curvatureOptions, SurfaceGeometry& geometry,
                          Interrupter* interrupter)
{
    geometry.neighbors = detail::computeRuleGraph(index, positions, rule, interrupter);
    std::vector<float> nearestDistance(positions.size(), 0.f);
    forEachPoint(positions.size(), [&](std::size_t i) {
        const NeighborGraph& graph = geometry.neighbors;
        const auto first = graph.distances.begin() + std::ptrdiff_t(graph.offsets[i]);
        const auto last = graph.distances.begin() + std::ptrdiff_t(graph.offsets[i + 1]);
        const auto distinct = std::find_if(first, last, [](float d) { return d > 0.f; });
        if (distinct != last) nearestDistance[i] = *distinct;
    });
    geometry.meanSpacing = meanOfPositive(nearestDistance);
    geometry.normals =
        estimateNormals(positions, geometry.neighbors, inputNormals, options.normals, interrupter);
    geometry.curvatures =
        estimatePrincipalCurvatures(positions, geometry.normals.normals, geometry.neighbors,
                                    geometry.normals.degenerate, curvatureOptions, interrupter);
    if (geometry.curvatures.fittedNormals.empty()) return;
    forEachPoint(positions.size(), [&](std::size_t i) {
        Eigen::Vector3f input;
        const bool kept = options.normals.keepInputNormals && !inputNormals.empty() &&
                          detail::usableNormal(inputNormals[i], input);
        adoptFittedNormal(geometry.curvatures, i, kept, geometry.normals.normals[i]);
    });
}

/// The orientation edges of point @a i: its @a perPoint nearest neighbours
/// (ties by index), at stride perPoint; their count in offsets[i + 1].
/// Returns the distances to the nearest neighbour at another position and to
/// the farthest neighbour (0 for none).
std::pair<float, float> writeNearestEdges(std::size_t i, const std::uint32_t* found, const float* found2,
                        std::size_t count, std::size_t perPoint, detail::OrientationEdges& edges)
{
    // Keys (squared distance bits, index) order like (distance, index);
    // insertion into a short sorted list beats a general selection here.
    thread_local std::vector<std::uint64_t> nearest;
    nearest.clear();
    float farthest2 = 0.f, nearestDistinct2 = std::numeric_limits<float>::infinity();
    for (std::size_t j = 0; j < count; ++j) {
        farthest2 = std::max(farthest2, found2[j]);
        if (found2[j] > 0.f) nearestDistinct2 = std::min(nearestDistinct2, found2[j]);
        std::uint32_t bits = 0;
        std::memcpy(&bits, &found2[j], sizeof bits);
        const std::uint64_t key = std::uint64_t(bits) << 32 | found[j];
        if (nearest.size() == perPoint && key >= nearest.back()) continue;
        if (nearest.size() < perPoint) nearest.push_back(key);
        auto slot = nearest.end() - 1;
        for (; slot != nearest.begin() && *(slot - 1) > key; --slot) *slot = *(slot - 1);
        *slot = key;
    }
    std::uint32_t* row = edges.indices.data() + i * perPoint;
    for (std::size_t j = 0; j < nearest.size(); ++j) row[j] = static_cast<std::uint32_t>(nearest[j]);
    edges.offsets[i + 1] = nearest.size();
    if (!std::isfinite(nearestDistinct2)) nearestDistinct2 = 0.f;
    return {std::sqrt(nearestDistinct2), std::sqrt(farthest2)};
}

/// The same in one pass over neighbourhood queries, without the graph: per
/// point, its neighbourhood, PCA normal and curvatures (with the normal's
/// arbitrary PCA sign); then the orientation, which flips the curvatures of
/// the normals it flips.
void estimateInOnePass(const NeighborIndex& index, const std::vector<Eigen::Vector3f>& positions,
                       const std::vector<Eigen::Vector3f>& inputNormals,
                       const detail::NeighborhoodRule& rule, const GeometryOptions& options,
                       const CurvatureOptions& curvatureOptions, SurfaceGeometry& geometry,
                       Interrupter* interrupter)
{
    const std::size_t n = positions.size();
    const NormalOptions& normalOptions = options.normals;
    const std::size_t edgesPerPoint = normalOptions.orientationNeighbors;
    if (edgesPerPoint == 0) throw ParameterError("orientation neighbour count must be at least 1");
    const bool useInput = normalOptions.keepInputNormals && !inputNormals.empty();

    NormalField& field = geometry.normals;
    field.normals.resize(n);
    field.degenerate.resize(n);
    field.surfaceVariation.resize(n);
    std::vector<std::uint8_t> fixed(useInput ? n : 0, 0);
    CurvatureOptions withoutArrays = curvatureOptions;
    withoutArrays.fittedNormals = false; // written straight into the normals
    geometry.curvatures = detail::makeZeroCurvatures(n, withoutArrays);
    PrincipalCurvatures& curvatures = geometry.curvatures;
    detail::OrientationEdges edges;
    edges.offsets.resize(n + 1);
    edges.indices.resize(n * edgesPerPoint);
    edges.areas.resize(n);
    std::vector<float> nearestDistance(n);

    {
        ScopedOperation pass(interrupter, "neighbourhoods, normals and curvatures");
        // One curvature kernel per thread; the kernels only hold scratch
        // space, so which thread uses which does not change any result.
        tbb::enumerable_thread_specific<detail::CurvatureKernel> kernels(curvatureOptions);
        detail::forEachNeighborhood(
            index, positions, rule, false,
            [&](std::size_t i, const std::uint32_t* found, const float* found2, std::size_t count) {
                const auto [nearest, farthest] =
                    writeNearestEdges(i, found, found2, count, edgesPerPoint, edges);
                nearestDistance[i] = nearest;
                edges.areas[i] = detail::neighborhoodArea(farthest, count);

                const detail::PcaResult pca = detail::pcaNormal(positions, i, found, count, normalOptions);
                field.surfaceVariation[i] = pca.surfaceVariation;
                field.normals[i] = pca.normal;
                bool degenerate = pca.degenerate;
                if (useInput && detail::usableNormal(inputNormals[i], field.normals[i])) {
                    fixed[i] = 1;
                    degenerate = false;
                }
                field.degenerate[i] = degenerate ? 1 : 0;
                // An estimated normal is replaced by the fitted one in
                // place; a kept input normal stays.
                Eigen::Vector3f* fitted =
                    options.fittedNormals && !(useInput && fixed[i]) ? &field.normals[i] : nullptr;
                if (degenerate || !kernels.local().estimate(positions, i, field.normals[i], found,
                                                            count, curvatures, i, fitted)) {
                    curvatures.degenerate[i] = 1;
                }
            },
            interrupter);
    }

    // Rows of the edge list were written at stride edgesPerPoint; close the
    // gaps of the points with fewer neighbours.
    edges.offsets[0] = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t count = edges.offsets[i + 1];
        edges.offsets[i + 1] = edges.offsets[i] + count;
        std::copy_n(edges.indices.begin() + std::ptrdiff_t(i * edgesPerPoint), count,
                    edges.indices.begin() + std::ptrdiff_t(edges.offsets[i]));
    }
    edges.indices.resize(edges.offsets[n]);

    geometry.meanSpacing = meanOfPositive(nearestDistance);
    for (std::size_t i = 0; i < n; ++i) field.keptInputNormals += useInput && fixed[i];
    field.reestimatedInputNormals = useInput ? n - field.keptInputNormals : 0;
    field.degenerateCount = static_cast<std::size_t>(
        std::count(field.degenerate.begin(), field.degenerate.end(), std::uint8_t(1)));
    curvatures.degenerateCount = static_cast<std::size_t>(
        std::count(curvatures.degenerate.begin(), curvatures.degenerate.end(), std::uint8_t(1)));

    if (normalOptions.orient && (field.keptInputNormals < n || normalOptions.outward)) {
        std::vector<std::uint8_t> flipped;
        detail::orientNormalsOnEdges(positions, edges, field, fixed, normalOptions, &flipped,
                                     interrupter);
        forEachPoint(n, [&](std::size_t i) {
            if (!curvatures.degenerate[i] && flipped[i]) {
                detail::flipCurvatureSide(curvatures, i, field.normals[i], curvatureOptions.method);
            }
        });
    }
}

} // namespace

SurfaceGeometry estimateSurfaceGeometry(const PointCloud& cloud, const GeometryOptions& options,
                                        Interrupter* interrupter)
{
    ScopedOperation operation(interrupter, "surface geometry");
    validatePointCloud(cloud, "point cloud");
    validateCoordinateRange(cloud, "point cloud");
    const std::size_t n = cloud.size();

    std::vector<std::uint32_t> order;
    std::vector<Eigen::Vector3f> positions, inputNormals;
    {
        ScopedOperation sorting(interrupter, "spatial sort");
        order = computeSpatialOrder(cloud.positions);
        positions = gather(cloud.positions, order);
        if (options.normals.keepInputNormals) inputNormals = gather(cloud.normals, order);
    }
    checkInterrupt(interrupter);
    std::optional<NeighborIndex> index;
    {
        ScopedOperation building(interrupter, "k-d tree");
        index.emplace(positions);
    }
    checkInterrupt(interrupter);

    SurfaceGeometry geometry;
    const detail::NeighborhoodRule rule =
        detail::resolveNeighborhoodRule(*index, positions, options.neighborhoods, interrupter);
    geometry.neighborhoodRadius = rule.radius;
    CurvatureOptions curvatureOptions = options.curvature;
    curvatureOptions.principalDirections = options.curvature.principalDirections || options.smooth;
    curvatureOptions.fittedNormals = options.fittedNormals;
    if (options.keepNeighborGraph) {
        estimateThroughGraph(*index, positions, inputNormals, rule, options, curvatureOptions,
                             geometry, interrupter);
    } else {
        estimateInOnePass(*index, positions, inputNormals, rule, options, curvatureOptions,
                          geometry, interrupter);
    }
    if (geometry.normals.degenerateCount == n) {
        throw InputError("point cloud: none of the " + std::to_string(n) +
                         " points has a neighbourhood that spans a plane (all coincident or on "
                         "one line)");
    }

    if (options.smooth && geometry.meanSpacing > 0.f) {
        SmoothingOptions smoothing = options.smoothing;
        if (smoothing.meanSpacing == 0.f) smoothing.meanSpacing = geometry.meanSpacing;
        geometry.smoothingSigma = smoothingSigma(positions, smoothing);
        detail::smoothCurvaturesInPlace(positions, geometry.normals.normals, geometry.curvatures,
                                        smoothing, interrupter);
    }
    if (!options.curvature.principalDirections) {
        geometry.curvatures.direction1 = {};
        geometry.curvatures.direction2 = {};
    }
    // They are the normals now (where estimated).
    geometry.curvatures.fittedNormals = {};

    {
        ScopedOperation restoring(interrupter, "restore point order");
        scatterGeometry(geometry, order);
        if (options.keepNeighborGraph) geometry.neighbors = scatterGraph(geometry.neighbors, order);
    }
    return geometry;
}

void storeSurfaceGeometry(const SurfaceGeometry& geometry, PointCloud& cloud)
{
    const std::size_t n = cloud.size();
    const PrincipalCurvatures& curvatures = geometry.curvatures;
    if (geometry.normals.normals.size() != n || curvatures.k1.size() != n) {
        throw ParameterError("surface geometry of " + std::to_string(curvatures.k1.size()) +
                             " points stored into a cloud of " + std::to_string(n));
    }
    cloud.normals = geometry.normals.normals;
    cloud.floatAttributes["k1"] = curvatures.k1;
    cloud.floatAttributes["k2"] = curvatures.k2;
    cloud.floatAttributes["gaussian_curvature"] = curvatures.gaussian;
    cloud.floatAttributes["mean_curvature"] = curvatures.mean;
    if (curvatures.direction1.size() == n && curvatures.direction2.size() == n) {
        const char* names[2][3] = {{"d1x", "d1y", "d1z"}, {"d2x", "d2y", "d2z"}};
        const std::vector<Eigen::Vector3f>* directions[2] = {&curvatures.direction1,
                                                              &curvatures.direction2};
        for (int d = 0; d < 2; ++d) {
            for (int axis = 0; axis < 3; ++axis) {
                std::vector<float>& values = cloud.floatAttributes[names[d][axis]];
                values.resize(n);
                for (std::size_t i = 0; i < n; ++i) values[i] = (*directions[d])[i][axis];
            }
        }
    }
    std::vector<std::int32_t>& degenerate = cloud.intAttributes["degenerate"];
    degenerate.assign(curvatures.degenerate.begin(), curvatures.degenerate.end());
}

} // namespace vdbseg
