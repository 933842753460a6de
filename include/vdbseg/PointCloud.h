/// @file PointCloud.h
/// @brief The point-sampled surface every stage works on.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace vdbseg {

/// @brief N points sampling a surface, with optional per-point attributes.
///
/// Every attribute vector is either empty or holds exactly one entry per
/// point, in point order. validatePointCloud() checks that.
struct PointCloud
{
    /// N positions, in world units.
    std::vector<Eigen::Vector3f> positions;
    /// Empty, or N normals (unit length once a stage has set them).
    std::vector<Eigen::Vector3f> normals;
    /// Empty, or N colours (red, green, blue) in 0..255.
    std::vector<std::array<std::uint8_t, 3>> colors;
    /// Named per-point scalars, N values each (e.g. "k1_true", "mean_curvature").
    std::map<std::string, std::vector<float>> floatAttributes;
    /// Named per-point integers, N values each (e.g. "label").
    std::map<std::string, std::vector<std::int32_t>> intAttributes;

    /// @brief Number of points N.
    std::size_t size() const { return positions.size(); }
    /// @brief True when the cloud holds no point.
    bool empty() const { return positions.empty(); }
    /// @brief True when there is one normal per point.
    bool hasNormals() const { return !normals.empty() && normals.size() == positions.size(); }
    /// @brief True when there is one colour per point.
    bool hasColors() const { return !colors.empty() && colors.size() == positions.size(); }
};

/// @brief Axis-aligned bounding box of a set of points.
struct BoundingBox
{
    Eigen::Vector3f min = Eigen::Vector3f::Zero();
    Eigen::Vector3f max = Eigen::Vector3f::Zero();

    /// @brief Length of the box diagonal (world units); 0 for an empty box.
    float diagonal() const { return (max - min).norm(); }
};

/// @brief Bounds of @a positions; a zero box when there are none.
BoundingBox computeBounds(const std::vector<Eigen::Vector3f>& positions);

/// @brief Bounds of @a cloud's positions; a zero box when the cloud is empty.
BoundingBox computeBounds(const PointCloud& cloud);

/// @brief Checks that @a cloud is usable: at least one point, every coordinate
///        finite, every attribute of size N. Non-finite normals are allowed
///        here: the normal stage re-estimates them (see Normals.h).
/// @param source  names the cloud in the message, typically its file name
/// @throw InputError with a one-line message naming @a source and the first
///        problem found (e.g. "bunny.ply: point 17 has a non-finite coordinate")
void validatePointCloud(const PointCloud& cloud, const std::string& source);

/// @brief Largest coordinate magnitude validateCoordinateRange() accepts: the
///        squared distances of single-precision points stay finite below it.
inline constexpr double kMaxCoordinate = 1e15;

/// @brief Smallest non-zero bounding-box diagonal validateCoordinateRange()
///        accepts: below it the squared distances between neighbours
///        underflow single precision.
inline constexpr double kMinExtent = 1e-12;

/// @brief Checks that @a cloud's coordinates suit the geometry's
///        single-precision distances: every magnitude at most kMaxCoordinate,
///        and a bounding-box diagonal of 0 (one position; the stages that need
///        more say so) or at least kMinExtent. Reading and writing files do
///        not need it; the geometry and the segmentation check it first.
/// @param source  names the cloud in the message
/// @throw InputError naming @a source, the first point too far out or the extent
void validateCoordinateRange(const PointCloud& cloud, const std::string& source);

} // namespace vdbseg
