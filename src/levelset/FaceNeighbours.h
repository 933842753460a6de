// Internal: the finite differences the level-set engine and the eikonal
// oracle share. A voxel's face neighbour takes part only when it is active
// (in the front's band, inside the shell); a missing neighbour contributes a
// zero one-sided difference, which is the zero-flux boundary of the shell.
#pragma once

#include <openvdb/math/FiniteDifference.h>
#include <openvdb/openvdb.h>

#include <array>
#include <cmath>

namespace vdbseg::levelset {

/// The six face offsets in the order -x, +x, -y, +y, -z, +z.
inline const std::array<openvdb::Coord, 6> kFaceOffsets = {
    openvdb::Coord(-1, 0, 0), openvdb::Coord(1, 0, 0),  openvdb::Coord(0, -1, 0),
    openvdb::Coord(0, 1, 0),  openvdb::Coord(0, 0, -1), openvdb::Coord(0, 0, 1)};

/// Values of a voxel's six face neighbours (order of kFaceOffsets) and
/// whether each is active.
struct FaceNeighbours
{
    float value[6];
    bool present[6];
};

/// Godunov's upwind |grad phi|^2 in index units (differences, not divided by
/// the voxel size): @a outside selects the upwind side for information
/// travelling from smaller values (a growing front, or phi > 0 when
/// re-initializing).
inline float godunovNormSqrd(bool outside, float value, const FaceNeighbours& n)
{
    float backward[3], forward[3];
    for (int axis = 0; axis < 3; ++axis) {
        backward[axis] = n.present[2 * axis] ? value - n.value[2 * axis] : 0.f;
        forward[axis] = n.present[2 * axis + 1] ? n.value[2 * axis + 1] - value : 0.f;
    }
    return openvdb::math::GodunovsNormSqrd(outside, backward[0], forward[0], backward[1],
                                           forward[1], backward[2], forward[2]);
}

/// Russo-Smereka sub-voxel distance of a voxel next to the zero crossing
/// (world units, sign of @a value), or @a notInterface (with the sign of
/// @a value) when no present neighbour lies across the zero crossing.
inline float interfaceDistance(float value, const FaceNeighbours& n, float voxelSize,
                               float notInterface)
{
    // Most band voxels are not next to the crossing: decide that first.
    bool interface = value == 0.f;
    for (int face = 0; face < 6 && !interface; ++face) {
        interface = n.present[face] && n.value[face] * value < 0.f;
    }
    if (!interface) return value >= 0.f ? notInterface : -notInterface;
    float norm2 = 0.f;
    for (int axis = 0; axis < 3; ++axis) {
        const bool hasMinus = n.present[2 * axis], hasPlus = n.present[2 * axis + 1];
        const float minus = n.value[2 * axis], plus = n.value[2 * axis + 1];
        float difference = 0.f;
        if (hasMinus && hasPlus) difference = 0.5f * std::fabs(plus - minus);
        if (hasPlus) difference = std::max(difference, std::fabs(plus - value));
        if (hasMinus) difference = std::max(difference, std::fabs(value - minus));
        norm2 += difference * difference;
    }
    const float norm = std::sqrt(norm2);
    return norm > 1e-6f * voxelSize ? value * voxelSize / norm : value;
}

} // namespace vdbseg::levelset
