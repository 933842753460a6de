#include <vdbseg/Neighborhoods.h>

#include "GeometryKernels.h"

#include <vdbseg/Error.h>
#include <vdbseg/PointCloud.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

namespace vdbseg {

namespace {

constexpr std::size_t kRadiusSampleSize = 10000;

void checkNeighborCount(std::size_t k, std::size_t n)
{
    if (k == 0) throw ParameterError("k must be at least 1");
    if (k >= n) {
        throw ParameterError("k = " + std::to_string(k) + " needs at least " +
                             std::to_string(k + 1) + " points; the cloud has " +
                             std::to_string(n));
    }
}

/// Points binned into cubic cells, sorted by the Morton code of their cell so
/// that each cell is one contiguous run; coordinates are copied in that
/// order, one array per axis, so that the distance tests stream through
/// memory and vectorise.
struct CellGrid
{
    Eigen::Vector3f origin;
    float cellSize = 0.f;
    std::vector<float> x, y, z;         ///< coordinates in cell order
    std::vector<std::uint32_t> indices; ///< point index of each entry
    std::vector<std::uint64_t> cellCodes;   ///< distinct codes, ascending
    std::vector<std::size_t> cellStarts;    ///< into positions; cells + 1

    Eigen::Vector3i cellOf(const Eigen::Vector3f& p) const
    {
        return ((p - origin) / cellSize).cast<int>();
    }

    std::uint64_t codeOf(const Eigen::Vector3i& c) const
    {
        return detail::mortonCode(std::uint64_t(c.x()), std::uint64_t(c.y()), std::uint64_t(c.z()));
    }

    /// Run of the cell at @a coordinates, empty when absent.
    std::pair<std::size_t, std::size_t> run(const Eigen::Vector3i& coordinates) const
    {
        const std::uint64_t code = codeOf(coordinates);
        const auto found = std::lower_bound(cellCodes.begin(), cellCodes.end(), code);
        if (found == cellCodes.end() || *found != code) return {0, 0};
        const auto cell = static_cast<std::size_t>(found - cellCodes.begin());
        return {cellStarts[cell], cellStarts[cell + 1]};
    }
};

CellGrid buildCellGrid(const std::vector<Eigen::Vector3f>& positions, float radius)
{
    constexpr float kMaxCells = float((1u << 21) - 2);
    const std::size_t n = positions.size();
    CellGrid grid;
    const BoundingBox bounds = computeBounds(positions);
    grid.origin = bounds.min;
    // Cells of side radius, unless that needs more than 21 bits per axis
    // (larger cells only add candidates).
    grid.cellSize = std::max(radius, (bounds.max - bounds.min).maxCoeff() / kMaxCells);
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keys(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
            keys[i] = {grid.codeOf(grid.cellOf(positions[i])), static_cast<std::uint32_t>(i)};
        }
    });
    // (code, index) pairs are a total order: the sort is deterministic.
    if (!std::is_sorted(keys.begin(), keys.end())) tbb::parallel_sort(keys.begin(), keys.end());
    grid.x.resize(n);
    grid.y.resize(n);
    grid.z.resize(n);
    grid.indices.resize(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t j = range.begin(); j < range.end(); ++j) {
            const Eigen::Vector3f& p = positions[keys[j].second];
            grid.indices[j] = keys[j].second;
            grid.x[j] = p.x(), grid.y[j] = p.y(), grid.z[j] = p.z();
        }
    });
    for (std::size_t j = 0; j < n; ++j) {
        if (j == 0 || keys[j].first != keys[j - 1].first) {
            grid.cellCodes.push_back(keys[j].first);
            grid.cellStarts.push_back(j);
        }
    }
    grid.cellStarts.push_back(n);
    return grid;
}

} // namespace

namespace detail {

void forEachPointWithin(const std::vector<Eigen::Vector3f>& positions, float radius,
                        bool includeSelf, const RadiusNeighborhoodVisitor& visit,
                        Interrupter* interrupter)
{
    if (!(radius > 0.f) || !std::isfinite(radius)) {
        throw ParameterError("neighbourhood radius must be positive and finite");
    }
    if (positions.empty()) return;
    const CellGrid grid = buildCellGrid(positions, radius);
    const float radius2 = radius * radius;
    const std::size_t cells = grid.cellCodes.size();

    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cells, 16),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        checkInterrupt(interrupter, static_cast<int>(100 * range.begin() / cells));
        std::vector<std::pair<std::size_t, std::size_t>> runs;
        std::vector<std::uint32_t> found;
        std::vector<float> found2, candidate2;
        for (std::size_t cell = range.begin(); cell < range.end(); ++cell) {
            const std::size_t begin = grid.cellStarts[cell], end = grid.cellStarts[cell + 1];
            const Eigen::Vector3i centre =
                grid.cellOf(Eigen::Vector3f(grid.x[begin], grid.y[begin], grid.z[begin]));
            runs.clear();
            std::size_t candidates = 0;
            for (int dz = -1; dz <= 1; ++dz) {
                for (int dy = -1; dy <= 1; ++dy) {
                    for (int dx = -1; dx <= 1; ++dx) {
                        const Eigen::Vector3i c = centre + Eigen::Vector3i(dx, dy, dz);
                        if ((c.array() < 0).any()) continue;
                        const auto run = grid.run(c);
                        if (run.first == run.second) continue;
                        runs.push_back(run);
                        candidates += run.second - run.first;
                    }
                }
            }
            found.resize(candidates);
            found2.resize(candidates);
            candidate2.resize(candidates);
            for (std::size_t j = begin; j < end; ++j) {
                const float px = grid.x[j], py = grid.y[j], pz = grid.z[j];
                const std::uint32_t self = includeSelf ? std::uint32_t(-1) : grid.indices[j];
                // Distances first, in a loop the compiler vectorises; then
                // the candidates inside are kept, without branches.
                std::size_t slot = 0;
                for (const auto& [first, last] : runs) {
                    const float* xs = grid.x.data() + first;
                    const float* ys = grid.y.data() + first;
                    const float* zs = grid.z.data() + first;
                    float* out = candidate2.data() + slot;
                    const std::size_t length = last - first;
                    for (std::size_t t = 0; t < length; ++t) {
                        const float dx = xs[t] - px, dy = ys[t] - py, dz = zs[t] - pz;
                        out[t] = dx * dx + dy * dy + dz * dz;
                    }
                    slot += length;
                }
                std::size_t count = 0;
                slot = 0;
                for (const auto& [first, last] : runs) {
                    for (std::size_t t = first; t < last; ++t, ++slot) {
                        found[count] = grid.indices[t];
                        found2[count] = candidate2[slot];
                        count += (candidate2[slot] < radius2) & (grid.indices[t] != self);
                    }
                }
                visit(grid.indices[j], found.data(), found2.data(), count);
            }
        }
    });
}

} // namespace detail

void forEachRadiusNeighborhood(const std::vector<Eigen::Vector3f>& positions, float radius,
                               const RadiusNeighborhoodVisitor& visit, Interrupter* interrupter)
{
    detail::forEachPointWithin(positions, radius, true, visit, interrupter);
}

float estimateNeighborhoodRadius(const NeighborIndex& index,
                                 const std::vector<Eigen::Vector3f>& positions, std::size_t k,
                                 Interrupter* interrupter)
{
    ScopedOperation operation(interrupter, "neighbourhood radius");
    const std::size_t n = positions.size();
    checkNeighborCount(k, n);
    // A regular sample: on spatially sorted points it covers the whole cloud.
    const std::size_t stride = (n + kRadiusSampleSize - 1) / kRadiusSampleSize;
    const std::size_t samples = (n + stride - 1) / stride;
    std::vector<float> radii(samples);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, samples, 256),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        checkInterrupt(interrupter);
        std::vector<std::uint32_t> found;
        std::vector<float> found2;
        for (std::size_t s = range.begin(); s < range.end(); ++s) {
            // The point itself comes back at distance 0 and is counted out
            // by asking for one more.
            index.knn(positions[s * stride], k + 1, found, found2);
            radii[s] = std::sqrt(found2.back());
        }
    });
    const auto median = radii.begin() + static_cast<std::ptrdiff_t>(samples / 2);
    std::nth_element(radii.begin(), median, radii.end());
    return *median;
}

namespace detail {

namespace {

/// Drops the point itself from a query result, keeping the order.
void removePoint(std::size_t i, std::vector<std::uint32_t>& indices, std::vector<float>& squared)
{
    std::size_t out = 0;
    for (std::size_t j = 0; j < indices.size(); ++j) {
        if (indices[j] == i) continue;
        indices[out] = indices[j];
        squared[out] = squared[j];
        ++out;
    }
    indices.resize(out);
    squared.resize(out);
}

} // namespace

void forEachNeighborhood(const NeighborIndex& index, const std::vector<Eigen::Vector3f>& positions,
                         const NeighborhoodRule& rule, bool sorted,
                         const RadiusNeighborhoodVisitor& visit, Interrupter* interrupter)
{
    const std::size_t n = positions.size();
    const std::size_t atLeast = std::min(rule.minNeighbors, n > 0 ? n - 1 : 0);
    // The k nearest other points: the point itself (or one of its
    // duplicates) comes back too.
    const auto nearest = [&](std::size_t i, std::size_t k, std::vector<std::uint32_t>& indices,
                             std::vector<float>& squared) {
        index.knn(positions[i], k + 1, indices, squared);
        removePoint(i, indices, squared);
        if (indices.size() > k) {
            indices.resize(k);
            squared.resize(k);
        }
    };
    if (!(rule.radius > 0.f)) {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                          [&](const tbb::blocked_range<std::size_t>& range) {
            checkInterrupt(interrupter, static_cast<int>(100 * range.begin() / n));
            std::vector<std::uint32_t> found;
            std::vector<float> found2;
            for (std::size_t i = range.begin(); i < range.end(); ++i) {
                nearest(i, atLeast, found, found2);
                visit(i, found.data(), found2.data(), found.size());
            }
        });
        return;
    }
    detail::forEachPointWithin(
        positions, rule.radius, false,
        [&](std::size_t i, const std::uint32_t* indices, const float* squared, std::size_t count) {
            if (count >= atLeast && count <= rule.maxNeighbors && !sorted) {
                visit(i, indices, squared, count);
                return;
            }
            thread_local std::vector<std::uint32_t> found;
            thread_local std::vector<float> found2;
            if (count < atLeast) {
                nearest(i, atLeast, found, found2);
            } else {
                found.assign(indices, indices + count);
                found2.assign(squared, squared + count);
                detail::keepNearest(rule.maxNeighbors, found, found2);
            }
            visit(i, found.data(), found2.data(), found.size());
        },
        interrupter);
}

void keepNearest(std::size_t count, std::vector<std::uint32_t>& indices, std::vector<float>& squared)
{
    // Non-negative floats order like their bit patterns, so one integer key
    // orders by distance and breaks ties by index.
    thread_local std::vector<std::uint64_t> keys;
    keys.resize(indices.size());
    for (std::size_t j = 0; j < indices.size(); ++j) {
        std::uint32_t bits = 0;
        std::memcpy(&bits, &squared[j], sizeof bits);
        keys[j] = std::uint64_t(bits) << 32 | indices[j];
    }
    count = std::min(count, keys.size());
    const auto kept = keys.begin() + std::ptrdiff_t(count);
    if (kept != keys.end()) std::nth_element(keys.begin(), kept, keys.end());
    std::sort(keys.begin(), kept);
    indices.resize(count);
    squared.resize(count);
    for (std::size_t j = 0; j < count; ++j) {
        const auto bits = static_cast<std::uint32_t>(keys[j] >> 32);
        std::memcpy(&squared[j], &bits, sizeof bits);
        indices[j] = static_cast<std::uint32_t>(keys[j]);
    }
}

} // namespace detail

NeighborGraph computeRadiusGraph(const NeighborIndex& index,
                                 const std::vector<Eigen::Vector3f>& positions, float radius,
                                 std::size_t minNeighbors, std::size_t maxNeighbors,
                                 Interrupter* interrupter)
{
    ScopedOperation operation(interrupter, "radius neighbourhoods");
    const std::size_t n = positions.size();
    if (!(radius > 0.f) || !std::isfinite(radius)) {
        throw ParameterError("neighbourhood radius must be positive and finite");
    }
    if (minNeighbors > maxNeighbors) {
        throw ParameterError("minimum neighbour count " + std::to_string(minNeighbors) +
                             " exceeds the maximum " + std::to_string(maxNeighbors));
    }
    const detail::NeighborhoodRule rule{radius, minNeighbors, maxNeighbors};
    // Two passes (sizes, then rows) cost less than gathering rows of unknown
    // sizes and copying them: the cell grid makes each pass cheap.
    NeighborGraph graph;
    graph.offsets.assign(n + 1, 0);
    detail::forEachNeighborhood(index, positions, rule, false,
                                [&](std::size_t i, const std::uint32_t*, const float*,
                                    std::size_t count) { graph.offsets[i + 1] = count; },
                                interrupter);
    for (std::size_t i = 0; i < n; ++i) graph.offsets[i + 1] += graph.offsets[i];
    graph.indices.resize(graph.offsets[n]);
    graph.distances.resize(graph.offsets[n]);
    detail::forEachNeighborhood(
        index, positions, rule, true,
        [&](std::size_t i, const std::uint32_t* indices, const float* squared, std::size_t count) {
            const std::size_t first = graph.offsets[i];
            for (std::size_t j = 0; j < count; ++j) {
                graph.indices[first + j] = indices[j];
                graph.distances[first + j] = std::sqrt(squared[j]);
            }
        },
        interrupter);
    return graph;
}

namespace detail {

NeighborhoodRule resolveNeighborhoodRule(const NeighborIndex& index,
                                         const std::vector<Eigen::Vector3f>& positions,
                                         const NeighborhoodOptions& options,
                                         Interrupter* interrupter)
{
    checkNeighborCount(options.k, positions.size());
    NeighborhoodRule rule;
    if (!options.adaptive) {
        rule.minNeighbors = rule.maxNeighbors = options.k;
        return rule;
    }
    const std::size_t minNeighbors = options.minNeighbors == 0 ? std::max<std::size_t>(1, options.k / 2)
                                                               : options.minNeighbors;
    rule.minNeighbors = std::min(minNeighbors, positions.size() - 1);
    rule.maxNeighbors = options.maxNeighbors == 0 ? 4 * options.k : options.maxNeighbors;
    if (rule.minNeighbors > rule.maxNeighbors) {
        throw ParameterError("minimum neighbour count " + std::to_string(options.minNeighbors) +
                             " exceeds the maximum " + std::to_string(rule.maxNeighbors));
    }
    rule.radius = estimateNeighborhoodRadius(index, positions, options.k, interrupter);
    if (!(rule.radius > 0.f)) {
        throw InputError("the median distance to the " + std::to_string(options.k) +
                         "th nearest point is 0: most points have at least k exact duplicates");
    }
    return rule;
}

NeighborGraph computeRuleGraph(const NeighborIndex& index,
                               const std::vector<Eigen::Vector3f>& positions,
                               const NeighborhoodRule& rule, Interrupter* interrupter)
{
    return rule.radius > 0.f ? computeRadiusGraph(index, positions, rule.radius, rule.minNeighbors,
                                                  rule.maxNeighbors, interrupter)
                             : computeKNearestGraph(index, positions, rule.minNeighbors, interrupter);
}

} // namespace detail

Neighborhoods computeNeighborhoods(const NeighborIndex& index,
                                   const std::vector<Eigen::Vector3f>& positions,
                                   const NeighborhoodOptions& options, Interrupter* interrupter)
{
    const detail::NeighborhoodRule rule =
        detail::resolveNeighborhoodRule(index, positions, options, interrupter);
    Neighborhoods result;
    result.radius = rule.radius;
    result.graph = detail::computeRuleGraph(index, positions, rule, interrupter);
    return result;
}

} // namespace vdbseg
