/// @file Neighborhoods.h
/// @brief The neighbourhood of every point, from which normals and curvatures
///        are estimated: a fixed number of nearest neighbours, all points
///        within a radius, or the paper's adaptive count.
///
/// The paper chooses each point's neighbour count k "so that the local
/// sampling density rho = k / r^2 is a constant", r being the radius of the
/// sphere enclosing the k nearest neighbours. vdbseg reads that as: every
/// neighbourhood has the same radius R, so that k is proportional to the
/// local density (see docs/geometry.md for why the literal reading cannot
/// hold on a non-uniform cloud). R is the median, over the cloud, of the
/// radius enclosing the k nearest neighbours: a point at the median density
/// gets k neighbours, a point sampled ten times more densely about 10 k.
#pragma once

#include <vdbseg/Interrupter.h>
#include <vdbseg/NeighborIndex.h>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace vdbseg {

/// @brief How the neighbourhood of each point is chosen.
struct NeighborhoodOptions
{
    /// Neighbours per point (fixed), or of a point at the cloud's median
    /// density (adaptive). At least 1 and less than the number of points.
    std::size_t k = 40;
    /// True: the paper's adaptive rule (one radius for the whole cloud).
    /// False: the k nearest neighbours of every point.
    bool adaptive = true;
    /// Adaptive only: a point with fewer neighbours within the radius gets
    /// its minNeighbors nearest ones instead (sparse regions, boundaries),
    /// which bounds the noise of its estimates; 0 means k / 2.
    std::size_t minNeighbors = 0;
    /// Adaptive only: a point with more neighbours within the radius keeps
    /// only its maxNeighbors nearest ones (bounds the cost); 0 means 4 k.
    std::size_t maxNeighbors = 0;
};

/// @brief The neighbourhoods of a cloud and the radius that chose them.
struct Neighborhoods
{
    NeighborGraph graph; ///< N rows, closest first, never the point itself
    float radius = 0.f;  ///< adaptive rule: the radius R (world units); fixed k: 0
};

/// @brief Neighbourhoods of every point as chosen by @a options. Parallel;
///        the result does not depend on the thread count.
/// @param index      built over @a positions
/// @param positions  N points, world units
/// @throw ParameterError when k is 0 or not less than N, or the clamps are
///        inconsistent (minNeighbors > maxNeighbors)
/// @throw InputError when the adaptive radius is 0 (most points have at
///        least k exact duplicates)
Neighborhoods computeNeighborhoods(const NeighborIndex& index,
                                   const std::vector<Eigen::Vector3f>& positions,
                                   const NeighborhoodOptions& options,
                                   Interrupter* interrupter = nullptr);

/// @brief The radius R of the adaptive rule: the median, over a fixed sample
///        of at most 10,000 points, of the distance from a point to its k-th
///        nearest other point (world units).
/// @param k  at least 1 and less than N
/// @throw ParameterError when k is out of range
float estimateNeighborhoodRadius(const NeighborIndex& index,
                                 const std::vector<Eigen::Vector3f>& positions, std::size_t k,
                                 Interrupter* interrupter = nullptr);

/// @brief Every point within @a radius of each point (world units), clamped
///        to between @a minNeighbors and @a maxNeighbors of the nearest ones;
///        closest first, never the point itself. Parallel and deterministic.
/// @param minNeighbors  at most N - 1 (the fewer-points case is clamped)
/// @param maxNeighbors  at least minNeighbors
NeighborGraph computeRadiusGraph(const NeighborIndex& index,
                                 const std::vector<Eigen::Vector3f>& positions, float radius,
                                 std::size_t minNeighbors, std::size_t maxNeighbors,
                                 Interrupter* interrupter = nullptr);

/// @brief What forEachRadiusNeighborhood() hands over for one point: the
///        indices of the points closer than the radius (the point itself and
///        its duplicates included) and their squared distances (world units
///        squared), @a count of each, in an order that depends only on the
///        positions.
using RadiusNeighborhoodVisitor =
    std::function<void(std::size_t point, const std::uint32_t* indices,
                       const float* squaredDistances, std::size_t count)>;

/// @brief Calls @a visit once for every point with all points closer than
///        @a radius to it. The batch form of NeighborIndex::radius(), several
///        times faster when every point is queried: points are binned into
///        cubic cells of side @a radius and each cell looks up its 27
///        neighbouring cells once for all its points. @a visit is called
///        concurrently from several threads (each call must write only what
///        belongs to its point); what it receives does not depend on the
///        thread count.
/// @param positions  N points, world units; spatially sorted points
///                   (computeSpatialOrder()) run fastest
/// @param radius     world units, > 0
/// @throw ParameterError when @a radius is not positive and finite
void forEachRadiusNeighborhood(const std::vector<Eigen::Vector3f>& positions, float radius,
                               const RadiusNeighborhoodVisitor& visit,
                               Interrupter* interrupter = nullptr);

} // namespace vdbseg
