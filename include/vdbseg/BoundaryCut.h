/// @file BoundaryCut.h
/// @brief Completes a partial segmentation: the points no front reached (the
///        high-curvature "medial" zones where fronts stopped) are assigned by
///        a minimum cut on the neighbour graph (paper Eq. 15).
///
/// A zone is a connected component of unlabeled points. Its rim is the set of
/// labeled points next to it, and its segments are the labels on the rim.
/// The cut minimizes, over the labels of the zone's points,
///
///     E = sum over graph edges (p, q) with at least one end in the zone and
///         different labels at its two ends of C(p, q),
///     C(p, q) = 1 / (1 + d(p, q) / avg d),   d(p, q) = 1 - cos(n_p, n_q),
///
/// with the rim points held at their own labels, so that zone boundaries fall
/// where normals turn most. avg d is the mean of d over every edge the
/// neighbour graph lists, over the whole cloud (for a k-NN graph: each point
/// with each of its k neighbours). A zone with one segment takes it; a
/// zone with two is solved exactly by one Boykov-Kolmogorov max-flow; a zone
/// with three or more by alpha-expansion on the same max-flow (a multiway cut,
/// NP-hard for three terminals or more; alpha-expansion's local minimum costs
/// at most twice the optimum). See docs/boundary-cut.md.
#pragma once

#include <vdbseg/Interrupter.h>
#include <vdbseg/NeighborIndex.h>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vdbseg {

/// @brief What to do with a zone whose rim is empty: a connected piece of the
///        cloud with no labeled point at all (e.g. a separate object nobody
///        seeded).
enum class IsolatedZonePolicy {
    NewSegment,     ///< each such zone becomes a segment of its own (default)
    NearestSegment, ///< the label of the labeled point nearest to the zone
                    ///< (Euclidean; there is no graph path); a new segment
                    ///< when nothing is labeled
    KeepUnlabeled   ///< its points stay -1
};

/// @brief Options of completeLabelsByMinCut().
struct BoundaryCutOptions
{
    /// Skip the stage: labels are returned unchanged (the zones are still
    /// found and reported in the statistics).
    bool keepUnlabeled = false;
    IsolatedZonePolicy isolatedZones = IsolatedZonePolicy::NewSegment;
    /// Alpha-expansion stops after this many cycles over the labels even if
    /// an expansion still lowers the energy (it converges in a few cycles in
    /// practice; this only bounds the run time). Must be >= 1.
    int maxExpansionCycles = 50;
    /// The cut's graph: each point with the first this many entries of its
    /// row of the neighbour graph (its nearest, for the library's graphs,
    /// which list closest first), symmetrized; 0: the whole rows. Fewer
    /// edges make each max-flow cheaper: on the generated shapes 8
    /// neighbours cut 6 to 12 times faster than the about 40 of the default
    /// neighbourhoods where the cut has work, and up to 1.9 times faster than
    /// 12, with Rand index errors within 0.0008 of 12's (docs/boundary-cut.md,
    /// "Neighbours of the cut").
    std::size_t neighbors = 8;
};

/// @brief How a zone was resolved.
enum class ZoneResolution {
    SingleSegment,  ///< one segment on the rim: every point takes it
    MinCut,         ///< two segments: one exact s-t minimum cut
    AlphaExpansion, ///< three or more segments: alpha-expansion
    NewSegment,     ///< isolated zone given a new label
    NearestSegment, ///< isolated zone given the nearest segment's label
    Unresolved      ///< left unlabeled (keepUnlabeled, or an isolated zone
                    ///< under IsolatedZonePolicy::KeepUnlabeled)
};

/// @brief Number of points of one zone that received one label.
struct LabelShare
{
    std::int32_t label = -1;
    std::size_t points = 0;
};

/// @brief Report on one zone.
struct BoundaryZone
{
    std::uint32_t firstPoint = 0;              ///< lowest point index in the zone (names it)
    std::size_t pointCount = 0;                ///< unlabeled points in the zone
    std::vector<std::int32_t> touchingSegments; ///< labels on its rim, increasing
    ZoneResolution resolution = ZoneResolution::Unresolved;
    /// Energy E of the final labels of the zone (sum of C over its cut edges,
    /// dimensionless; 0 when nothing was cut or the zone is unresolved).
    double cutCost = 0.0;
    /// Cycles over the labels alpha-expansion ran (0 for other resolutions).
    int expansionCycles = 0;
    /// Max-flow problems of the zone's sequential order: 1 for a min cut,
    /// one per expansion move for alpha-expansion, as on one thread (moves
    /// solved ahead by other threads and then dropped do not count).
    int maxFlows = 0;
    /// False when alpha-expansion hit maxExpansionCycles before converging.
    bool converged = true;
    /// Labels given to the zone's points, increasing label order.
    std::vector<LabelShare> assigned;
};

/// @brief Report on the whole stage.
struct BoundaryCutStatistics
{
    /// Every zone, by increasing firstPoint.
    std::vector<BoundaryZone> zones;
    /// Entry k: how many zones touch exactly k segments (size = 1 + the
    /// largest such k; entry 0 counts the isolated zones).
    std::vector<std::size_t> zonesByTouchingCount;
    double totalCutCost = 0.0;           ///< sum of the zones' cutCost
    double meanNormalDeviation = 0.0;    ///< avg d of Eq. 15, in [0, 2]
    std::size_t unlabeledBefore = 0;     ///< points with label -1 on input
    std::size_t unlabeledAfter = 0;      ///< points with label -1 on output
    std::size_t newSegments = 0;         ///< labels created for isolated zones
};

/// @brief Labels and report of completeLabelsByMinCut().
struct BoundaryCutResult
{
    std::vector<std::int32_t> labels; ///< N labels
    BoundaryCutStatistics statistics;
};

/// @brief Gives every unlabeled point a label by minimum cuts (see the file
///        comment).
///
/// Zones are independent and run in parallel (TBB); the result does not
/// depend on the thread count. Labels of labeled points never change. New
/// segments for isolated zones are numbered from 1 + the largest input label
/// (0 when there is none), in increasing firstPoint order.
///
/// @param positions  N points, world units (used only to find the nearest
///                   segment of isolated zones)
/// @param normals    N outward normals (unit length; they are normalized
///                   again here, so any non-zero finite vector works)
/// @param neighbors  neighbour graph over the N points, e.g. the k-NN graph
///                   of NeighborIndex.h; symmetrized here
/// @param labels     N labels: -1 = unlabeled, otherwise >= 0 (e.g. the
///                   index of the front that reached the point)
/// @throw ParameterError when the sizes disagree or an option is invalid
/// @throw InputError when a label is below -1, a normal is zero or not
///        finite, or the graph is malformed
/// @throw InterruptedError when @a interrupter asks to stop
BoundaryCutResult completeLabelsByMinCut(const std::vector<Eigen::Vector3f>& positions,
                                         const std::vector<Eigen::Vector3f>& normals,
                                         const NeighborGraph& neighbors,
                                         const std::vector<std::int32_t>& labels,
                                         const BoundaryCutOptions& options = {},
                                         Interrupter* interrupter = nullptr);

/// @brief Short name of @a resolution ("min-cut", "alpha-expansion"...), for
///        reports.
const char* zoneResolutionName(ZoneResolution resolution);

} // namespace vdbseg
