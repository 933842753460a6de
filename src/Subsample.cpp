#include <vdbseg/Subsample.h>

#include <vdbseg/Error.h>
#include <vdbseg/NeighborIndex.h>
#include <vdbseg/PointCloud.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

namespace vdbseg {

namespace {

/// Cells per axis stay below 2^21 so that a cell's three coordinates pack
/// into one 64-bit key.
constexpr double kMaxCellsPerAxis = double((1u << 21) - 2);

struct CellGrid
{
    Eigen::Vector3d origin;
    double edge = 0.0;

    Eigen::Vector3d coordinates(const Eigen::Vector3f& p) const
    {
        return ((p.cast<double>() - origin) / edge).array().floor().matrix();
    }
    std::uint64_t key(const Eigen::Vector3f& p) const
    {
        const Eigen::Vector3d c = coordinates(p);
        return static_cast<std::uint64_t>(c.x()) << 42 | static_cast<std::uint64_t>(c.y()) << 21 |
               static_cast<std::uint64_t>(c.z());
    }
    /// Squared distance from @a p to the centre of its cell, in cell edges.
    double centreDistance2(const Eigen::Vector3f& p) const
    {
        const Eigen::Vector3d local = (p.cast<double>() - origin) / edge;
        return (local - local.array().floor().matrix() - Eigen::Vector3d::Constant(0.5))
            .squaredNorm();
    }
};

std::vector<std::uint64_t> cellKeys(const std::vector<Eigen::Vector3f>& positions,
                                    const CellGrid& grid)
{
    std::vector<std::uint64_t> keys(positions.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, positions.size(), 4096),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t i = range.begin(); i < range.end(); ++i) keys[i] = grid.key(positions[i]);
    });
    return keys;
}

std::size_t occupiedCells(const std::vector<Eigen::Vector3f>& positions, const CellGrid& grid)
{
    std::vector<std::uint64_t> keys = cellKeys(positions, grid);
    tbb::parallel_sort(keys.begin(), keys.end());
    return static_cast<std::size_t>(std::unique(keys.begin(), keys.end()) - keys.begin());
}

} // namespace

std::vector<std::uint32_t> subsampleEvenly(const std::vector<Eigen::Vector3f>& positions,
                                           std::size_t target,
                                           const std::vector<std::uint32_t>& keep)
{
    if (target == 0) throw ParameterError("the subsample size must be at least 1");
    const std::size_t n = positions.size();
    for (std::uint32_t k : keep) {
        if (k >= n) {
            throw ParameterError("subsample: point " + std::to_string(k) + " to keep is not below " +
                                 std::to_string(n));
        }
    }
    std::vector<std::uint32_t> subset;
    if (n <= target) {
        subset.resize(n);
        for (std::size_t i = 0; i < n; ++i) subset[i] = static_cast<std::uint32_t>(i);
        return subset;
    }

    const BoundingBox bounds = computeBounds(positions);
    const Eigen::Vector3d extent = (bounds.max - bounds.min).cast<double>();
    CellGrid grid;
    grid.origin = bounds.min.cast<double>();
    const double smallestEdge = std::max(extent.maxCoeff() / kMaxCellsPerAxis, 1e-30);
    // A surface fills cells in proportion to edge^-2; a few corrections of
    // the edge by sqrt(count / target) land within 10% of the target.
    grid.edge = std::max(extent.norm() / std::sqrt(double(target)), smallestEdge);
    std::size_t cells = occupiedCells(positions, grid);
    for (int attempt = 0; attempt < 8; ++attempt) {
        const double ratio = double(cells) / double(target);
        if (ratio >= 0.9 && ratio <= 1.1) break;
        const double edge = std::max(grid.edge * std::sqrt(ratio), smallestEdge);
        if (edge == grid.edge) break;
        grid.edge = edge;
        cells = occupiedCells(positions, grid);
    }

    // Per cell, the point nearest to its centre: sort by (cell, distance,
    // index) and keep each cell's first.
    const std::vector<std::uint64_t> keys = cellKeys(positions, grid);
    std::vector<std::tuple<std::uint64_t, double, std::uint32_t>> order(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
            order[i] = {keys[i], grid.centreDistance2(positions[i]), static_cast<std::uint32_t>(i)};
        }
    });
    tbb::parallel_sort(order.begin(), order.end());
    subset.reserve(cells + keep.size());
    for (std::size_t i = 0; i < n; ++i) {
        if (i == 0 || std::get<0>(order[i]) != std::get<0>(order[i - 1])) {
            subset.push_back(std::get<2>(order[i]));
        }
    }
    subset.insert(subset.end(), keep.begin(), keep.end());
    std::sort(subset.begin(), subset.end());
    subset.erase(std::unique(subset.begin(), subset.end()), subset.end());
    return subset;
}

std::vector<std::uint32_t> nearestSubsetMember(const std::vector<Eigen::Vector3f>& positions,
                                               const std::vector<std::uint32_t>& subset)
{
    if (subset.empty()) throw ParameterError("nearestSubsetMember: the subset is empty");
    std::vector<Eigen::Vector3f> members;
    members.reserve(subset.size());
    for (std::uint32_t i : subset) {
        if (i >= positions.size()) {
            throw ParameterError("nearestSubsetMember: subset index " + std::to_string(i) +
                                 " is not below " + std::to_string(positions.size()));
        }
        members.push_back(positions[i]);
    }
    const NeighborIndex index(members);
    std::vector<std::uint32_t> nearest(positions.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, positions.size(), 2048),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
            nearest[i] = index.nearest(positions[i]);
        }
    });
    // A member that coincides with another maps to itself, not to its twin.
    for (std::size_t m = 0; m < subset.size(); ++m) nearest[subset[m]] = static_cast<std::uint32_t>(m);
    return nearest;
}

} // namespace vdbseg
