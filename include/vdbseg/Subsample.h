/// @file Subsample.h
/// @brief A spatially even subset of a dense cloud (one point per cell of a
///        uniform grid, as a voxel-grid filter), and the map that carries
///        values found on the subset back to every point: how
///        segmentPointCloud() bounds the work on clouds denser than the
///        segmentation needs (SegmentationOptions::workingPoints,
///        docs/segmentation.md "Working set").
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vdbseg {

/// @brief About @a target points of @a positions, spread evenly: the cubes
///        of a uniform grid, with the edge chosen so that about @a target of
///        them hold a point, each keep the point nearest to their centre
///        (the lowest index among equally near ones).
/// @param positions  N points, world units, finite
/// @param target     wanted size, >= 1; the result holds between 0.9 and
///                   1.1 x target points unless the cloud's shape forbids it
///                   (e.g. fewer distinct positions)
/// @param keep       indices that must be in the result (e.g. seeds); each < N
/// @return indices into @a positions, ascending, without repeats; all of
///         them when N <= target. Deterministic, whatever the thread count.
/// @throw ParameterError when @a target is 0 or an index of @a keep is >= N
std::vector<std::uint32_t> subsampleEvenly(const std::vector<Eigen::Vector3f>& positions,
                                           std::size_t target,
                                           const std::vector<std::uint32_t>& keep = {});

/// @brief For each of the N points, the position in @a subset of its nearest
///        member (a member maps to itself). Parallel.
/// @param subset  indices into @a positions, non-empty, each < N
/// @return N indices into @a subset
/// @throw ParameterError when @a subset is empty or holds an index >= N
std::vector<std::uint32_t> nearestSubsetMember(const std::vector<Eigen::Vector3f>& positions,
                                               const std::vector<std::uint32_t>& subset);

} // namespace vdbseg
