/// @file Shell.h
/// @brief The sparse voxel shell around a point-sampled surface: the domain in
///        which the segmentation's fronts live.
///
/// The shell is the set of voxels that hold a sample, dilated by a few layers
/// (26-neighbourhood). Fronts propagate inside it only, so their distance
/// stays close to the geodesic one along the surface and a front cannot cross
/// the inside of the object. The voxel size sets the cost of everything that
/// follows: the grids and fronts scale with the number of shell voxels, not
/// with the number of points.
#pragma once

#include <vdbseg/Interrupter.h>

#include <Eigen/Core>
#include <openvdb/openvdb.h>

#include <cstddef>
#include <vector>

namespace vdbseg {

/// @brief How the voxel size is chosen. The first non-zero entry wins:
///        voxelSize, then resolution, then spacingFactor x mean spacing.
struct VoxelSizeOptions
{
    float voxelSize = 0.f;       ///< world units; 0: not given
    int resolution = 0;          ///< voxels along the bounding-box diagonal; 0: not given
    float spacingFactor = 1.5f;  ///< voxel size in mean point spacings (the default rule)
};

/// @brief Resolves @a options to a voxel size (world units).
/// @param boundsDiagonal  bounding-box diagonal of the cloud, world units, > 0
/// @param meanSpacing     mean nearest-neighbour distance of the cloud, world units, > 0
/// @throw ParameterError for non-finite or non-positive values, or a voxel size
///        giving fewer than 8 voxels along the diagonal
float resolveVoxelSize(const VoxelSizeOptions& options, float boundsDiagonal, float meanSpacing);

/// @brief Options of buildShell().
struct ShellOptions
{
    float voxelSize = 0.f; ///< world units, > 0 (see resolveVoxelSize())
    int thickness = 1;     ///< layers added on each side of the voxels that hold samples, 1..8
    /// Refuse, before allocating, when the estimated memory of the shell's
    /// grids and of @a fronts fronts exceeds this (bytes; 0: no limit).
    std::size_t maxMemoryBytes = 0;
    std::size_t fronts = 1; ///< number of fronts the memory estimate accounts for
};

/// @brief What a shell will cost, known before it is allocated.
struct ShellEstimate
{
    std::size_t occupiedVoxels = 0; ///< voxels holding at least one sample
    std::size_t shellVoxels = 0;    ///< estimated voxels after dilation
    std::size_t bytes = 0;          ///< estimated peak bytes of the grids and fronts
};

/// @brief Estimates the shell of @a positions without building it.
/// @param occupiedVoxels  number of distinct voxels holding samples
ShellEstimate estimateShell(std::size_t occupiedVoxels, const ShellOptions& options);

/// @brief A mask grid whose active voxels are the shell of @a positions.
///
/// The grid's transform has voxel size options.voxelSize with voxel centres at
/// integer multiples of it. Parallel (OpenVDB's PointsToMask and dilation).
/// @param positions  N points, world units, all finite
/// @throw ParameterError for an invalid voxel size (also one below the
///        smallest OpenVDB's transforms take, about 1.5e-5) or thickness, or
///        when the memory estimate exceeds options.maxMemoryBytes (the message gives
///        both figures and how to lower the cost)
openvdb::MaskGrid::Ptr buildShell(const std::vector<Eigen::Vector3f>& positions,
                                  const ShellOptions& options, Interrupter* interrupter = nullptr);

/// @brief A default memory budget: half of the machine's physical memory.
std::size_t defaultMemoryBudget();

/// @brief The budget of a limit given in bytes: @a maxMemoryBytes, or
///        defaultMemoryBudget() when it is 0 (not given).
std::size_t resolveMemoryBudget(std::size_t maxMemoryBytes);

} // namespace vdbseg
