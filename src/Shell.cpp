#include <vdbseg/Shell.h>

#include <vdbseg/Error.h>

#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/PointsToMask.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include <unistd.h>

namespace vdbseg {

namespace {

/// OpenVDB's point-list concept over our positions.
struct PointListAdaptor
{
    const std::vector<Eigen::Vector3f>& positions;
    std::size_t size() const { return positions.size(); }
    void getPos(std::size_t i, openvdb::Vec3R& xyz) const
    {
        xyz = openvdb::Vec3R(positions[i].x(), positions[i].y(), positions[i].z());
    }
};

// Measured on generated shapes and the bunny (docs/levelset.md): dilating
// the occupied voxels of a surface by t layers multiplies their count by
// about 1 + 2t (a little more on curved or slanted surfaces).
constexpr double kDilationGrowthPerLayer = 2.3;
// Bytes per shell voxel of the fixed grids (shell mask, nearest sample,
// curvature, speed, owner) and of one front's band with its scratch
// buffers, leaf overhead included. The scratch is lent only to the fronts
// that move at once (FrontPropagation.cpp); the estimate still counts one
// list per front, each the size of its own band.
constexpr double kBytesPerShellVoxel = 20.0;
constexpr double kBytesPerBandVoxel = 24.0;
// Bands of different fronts overlap only near their common boundaries, so
// all bands together never cover the shell more than about three times.
constexpr double kMaxBandCoverage = 3.0;

std::string formatBytes(double bytes)
{
    std::ostringstream text;
    text.precision(3);
    if (bytes >= 1024.0 * 1024.0 * 1024.0) {
        text << bytes / (1024.0 * 1024.0 * 1024.0) << " GiB";
    } else {
        text << bytes / (1024.0 * 1024.0) << " MiB";
    }
    return text.str();
}

} // namespace

float resolveVoxelSize(const VoxelSizeOptions& options, float boundsDiagonal, float meanSpacing)
{
    if (!(boundsDiagonal > 0.f) || !std::isfinite(boundsDiagonal)) {
        throw ParameterError("the cloud's bounding box is degenerate (diagonal " +
                             std::to_string(boundsDiagonal) + ")");
    }
    float voxelSize = 0.f;
    if (options.voxelSize != 0.f) {
        if (!(options.voxelSize > 0.f) || !std::isfinite(options.voxelSize)) {
            throw ParameterError("--voxel-size must be a positive number");
        }
        voxelSize = options.voxelSize;
    } else if (options.resolution != 0) {
        if (options.resolution < 8 || options.resolution > 100000) {
            throw ParameterError("--resolution must be between 8 and 100000 voxels");
        }
        voxelSize = boundsDiagonal / static_cast<float>(options.resolution);
    } else {
        if (!(options.spacingFactor > 0.f) || !std::isfinite(options.spacingFactor)) {
            throw ParameterError("the voxel size factor must be a positive number");
        }
        if (!(meanSpacing > 0.f) || !std::isfinite(meanSpacing)) {
            throw ParameterError("the mean point spacing is zero: all points coincide");
        }
        voxelSize = options.spacingFactor * meanSpacing;
    }
    if (boundsDiagonal / voxelSize < 8.f) {
        throw ParameterError("voxel size " + std::to_string(voxelSize) +
                             " gives fewer than 8 voxels along the bounding-box diagonal " +
                             std::to_string(boundsDiagonal));
    }
    return voxelSize;
}

ShellEstimate estimateShell(std::size_t occupiedVoxels, const ShellOptions& options)
{
    ShellEstimate estimate;
    estimate.occupiedVoxels = occupiedVoxels;
    const double shell = static_cast<double>(occupiedVoxels) *
                         (1.0 + kDilationGrowthPerLayer * options.thickness);
    estimate.shellVoxels = static_cast<std::size_t>(shell);
    const double coverage = std::min(static_cast<double>(options.fronts), kMaxBandCoverage);
    estimate.bytes =
        static_cast<std::size_t>(shell * (kBytesPerShellVoxel + coverage * kBytesPerBandVoxel));
    return estimate;
}

openvdb::MaskGrid::Ptr buildShell(const std::vector<Eigen::Vector3f>& positions,
                                  const ShellOptions& options, Interrupter* interrupter)
{
    ScopedOperation operation(interrupter, "voxel shell");
    if (!(options.voxelSize > 0.f) || !std::isfinite(options.voxelSize)) {
        throw ParameterError("the voxel size must be a positive number");
    }
    if (options.thickness < 1 || options.thickness > 8) {
        throw ParameterError("--shell-thickness must be between 1 and 8 voxels");
    }
    // OpenVDB refuses a transform whose scale determinant is below 3e-15
    // (math/Maps.h); say so in our terms rather than as an ArithmeticError.
    const double volume = std::pow(double(options.voxelSize), 3);
    if (volume < 3.0 * openvdb::math::Tolerance<double>::value()) {
        std::ostringstream message;
        message << "voxel size " << options.voxelSize
                << " is below OpenVDB's smallest (about 1.5e-5 world units); scale the cloud up";
        throw ParameterError(message.str());
    }
    const openvdb::math::Transform::Ptr transform =
        openvdb::math::Transform::createLinearTransform(options.voxelSize);

    // The occupied voxels are at most one per point, so this allocation is
    // bounded by the input; the dilated shell is what the budget guards.
    openvdb::MaskGrid::Ptr shell =
        openvdb::tools::createPointMask(PointListAdaptor{positions}, *transform);
    checkInterrupt(interrupter);

    const ShellEstimate estimate = estimateShell(shell->activeVoxelCount(), options);
    if (options.maxMemoryBytes != 0 && estimate.bytes > options.maxMemoryBytes) {
        throw ParameterError(
            "the voxel grid would need about " + formatBytes(static_cast<double>(estimate.bytes)) +
            " (" + std::to_string(estimate.shellVoxels) + " shell voxels at voxel size " +
            std::to_string(options.voxelSize) + "), more than --max-memory " +
            formatBytes(static_cast<double>(options.maxMemoryBytes)) +
            "; use a larger --voxel-size or a smaller --resolution");
    }

    openvdb::tools::dilateActiveValues(shell->tree(), options.thickness,
                                       openvdb::tools::NN_FACE_EDGE_VERTEX,
                                       openvdb::tools::IGNORE_TILES);
    shell->setName("shell");
    return shell;
}

std::size_t resolveMemoryBudget(std::size_t maxMemoryBytes)
{
    return maxMemoryBytes != 0 ? maxMemoryBytes : defaultMemoryBudget();
}

std::size_t defaultMemoryBudget()
{
    const long pages = ::sysconf(_SC_PHYS_PAGES);
    const long pageSize = ::sysconf(_SC_PAGESIZE);
    if (pages <= 0 || pageSize <= 0) return std::size_t(4) << 30;
    return static_cast<std::size_t>(pages) * static_cast<std::size_t>(pageSize) / 2;
}

} // namespace vdbseg
