/// @file GraphSearch.h
/// @brief Internal: searches over a symmetric NeighborGraph shared by the
///        boundary cut and the seed placement (not installed).
#pragma once

#include <vdbseg/NeighborIndex.h>

#include <cstdint>
#include <limits>
#include <vector>

namespace vdbseg::detail {

/// @brief symmetrizeNeighborGraph() restricted to some rows: row i is filled
///        only when @a rows[i] is set (other rows are empty), so that the
///        neighbourhoods of a few points cost memory in proportion to them.
/// @param rows       N flags
/// @param maxDegree  only the first maxDegree entries of each row of
///                   @a graph count (its nearest, in a graph listed closest
///                   first)
/// @throw InputError when @a graph is malformed
NeighborGraph symmetricRows(const NeighborGraph& graph, const std::vector<char>& rows,
                            std::size_t maxDegree = std::numeric_limits<std::size_t>::max());

/// @brief Connected components of the points whose @a member flag is set,
///        using only edges between two members.
struct Components
{
    /// N entries: the component of each member point, -1 for the others.
    /// Components are numbered by their lowest point index, in increasing
    /// order, so the numbering does not depend on anything but the data.
    std::vector<std::int32_t> componentOf;
    /// Points of each component, in increasing index order.
    std::vector<std::vector<std::uint32_t>> points;
};

/// @param graph   symmetric in the rows of members (see symmetricRows())
/// @param member  N flags
Components findComponents(const NeighborGraph& graph, const std::vector<char>& member);

/// @brief Unreached distance in geodesicDistances().
constexpr float kUnreached = std::numeric_limits<float>::infinity();

/// @brief Lowers @a distance (N entries, world units) to the shortest-path
///        distance over @a graph from the nearest of @a sources, where that is
///        shorter (Dijkstra, edge lengths = graph distances).
///
/// Start from all kUnreached for a plain multi-source run; calling it again
/// with new sources only visits the points that get closer, which makes
/// farthest-point sampling cheap.
/// @param graph  symmetric (see symmetrizeNeighborGraph())
/// @param owner  optional, N entries: the caller sets the sources' entries;
///               every point reached takes the entry of the source it is
///               nearest to (a geodesic Voronoi partition)
void lowerGeodesicDistances(const NeighborGraph& graph, const std::vector<std::uint32_t>& sources,
                            std::vector<float>& distance, std::vector<std::int32_t>* owner = nullptr);

} // namespace vdbseg::detail
