/// @file Subsample.h
/// @brief A random subset of a dense cloud, and the map that carries values
///        found on the subset back to every point: how segmentPointCloud()
///        bounds the work on clouds denser than the segmentation needs
///        (SegmentationOptions::workingPoints, docs/segmentation.md
///        "Working set").
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace vdbseg {

/// @brief @a target of the indices 0..N-1 (@a pointCount = N), each equally
///        likely (the lowest of a fixed pseudo-random rank per index), plus
///        those of @a keep.
///
/// A uniform subset of a sampled surface is a sampling of the same
/// surface at lower density with the same noise. A voxel-grid filter (one
/// point per occupied cube) spreads the points more evenly but is biased
/// where the noise is as thick as a cube: cubes that catch only the tails of
/// the noise keep a point each, and the subset comes out noisier than the
/// cloud (docs/segmentation.md, "Working set").
/// @param target  wanted size, >= 1
/// @param keep    indices that must be in the result (e.g. seeds); each < N
/// @return ascending indices without repeats: all of 0..N-1 when
///         N <= target, else target of them and those of @a keep.
///         Deterministic, whatever the thread count.
/// @throw ParameterError when @a target is 0 or an index of @a keep is >= N
std::vector<std::uint32_t> subsamplePoints(std::size_t pointCount, std::size_t target,
                                           const std::vector<std::uint32_t>& keep = {});

/// @brief For each of the N points, the position in @a subset of its nearest
///        member (a member maps to itself). Parallel.
/// @param subset  indices into @a positions, non-empty, each < N
/// @return N indices into @a subset
/// @throw ParameterError when @a subset is empty or holds an index >= N
std::vector<std::uint32_t> nearestSubsetMember(const std::vector<Eigen::Vector3f>& positions,
                                               const std::vector<std::uint32_t>& subset);

} // namespace vdbseg
