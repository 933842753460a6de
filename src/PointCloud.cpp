#include <vdbseg/PointCloud.h>

#include <vdbseg/Error.h>

#include <algorithm>
#include <cstdio>

namespace vdbseg {

BoundingBox computeBounds(const std::vector<Eigen::Vector3f>& positions)
{
    BoundingBox box;
    if (positions.empty()) return box;
    box.min = box.max = positions.front();
    for (const Eigen::Vector3f& p : positions) {
        box.min = box.min.cwiseMin(p);
        box.max = box.max.cwiseMax(p);
    }
    return box;
}

BoundingBox computeBounds(const PointCloud& cloud) { return computeBounds(cloud.positions); }

namespace {

template <typename Attributes>
void checkAttributeSizes(const Attributes& attributes, std::size_t n, const std::string& source)
{
    for (const auto& [name, values] : attributes) {
        if (values.size() != n) {
            throw InputError(source + ": attribute '" + name + "' has " +
                             std::to_string(values.size()) + " values for " +
                             std::to_string(n) + " points");
        }
    }
}

} // namespace

void validatePointCloud(const PointCloud& cloud, const std::string& source)
{
    const std::size_t n = cloud.size();
    if (n == 0) throw InputError(source + ": the point cloud is empty");
    for (std::size_t i = 0; i < n; ++i) {
        if (!cloud.positions[i].allFinite()) {
            throw InputError(source + ": point " + std::to_string(i) +
                             " has a non-finite coordinate");
        }
    }
    if (!cloud.normals.empty()) {
        if (cloud.normals.size() != n) {
            throw InputError(source + ": " + std::to_string(cloud.normals.size()) +
                             " normals for " + std::to_string(n) + " points");
        }
    }
    if (!cloud.colors.empty() && cloud.colors.size() != n) {
        throw InputError(source + ": " + std::to_string(cloud.colors.size()) +
                         " colours for " + std::to_string(n) + " points");
    }
    checkAttributeSizes(cloud.floatAttributes, n, source);
    checkAttributeSizes(cloud.intAttributes, n, source);
}

void validateCoordinateRange(const PointCloud& cloud, const std::string& source)
{
    // One pass over the points, for the bounds; the point to name is looked
    // for only when they are too wide.
    const BoundingBox bounds = computeBounds(cloud.positions);
    if (std::max(bounds.min.cwiseAbs().maxCoeff(), bounds.max.cwiseAbs().maxCoeff()) > kMaxCoordinate) {
        for (std::size_t i = 0; i < cloud.size(); ++i) {
            const double magnitude = cloud.positions[i].cwiseAbs().maxCoeff();
            if (magnitude <= kMaxCoordinate) continue;
            char message[160];
            std::snprintf(message, sizeof message,
                          ": point %zu has a coordinate of magnitude %g, beyond %g", i, magnitude,
                          kMaxCoordinate);
            throw InputError(source + message +
                             ": squared distances would overflow single precision; rescale or "
                             "remove the outlier");
        }
    }
    // In double: the float extent of a wide cloud could round, of a tiny one
    // underflow when squared.
    const double diagonal = (bounds.max.cast<double>() - bounds.min.cast<double>()).norm();
    if (diagonal > 0.0 && diagonal < kMinExtent) {
        char message[160];
        std::snprintf(message, sizeof message,
                      ": the points span only %g (bounding-box diagonal), below %g", diagonal,
                      kMinExtent);
        throw InputError(source + message +
                         ": squared distances between them would underflow single precision; "
                         "rescale the cloud");
    }
}

} // namespace vdbseg
