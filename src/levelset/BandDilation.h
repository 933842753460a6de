// Internal: growing and pruning a front's narrow band inside the shell.
#pragma once

#include "BandLeaves.h"

#include <openvdb/openvdb.h>

namespace vdbseg::levelset {

/// Activates every inactive face neighbour of an active voxel of @a band with
/// |value| < @a sourceLimit that is active in @a shell; @a leaves must
/// describe @a band's current topology (it is stale afterwards). Newly active
/// voxels keep the value they had (the +-background of the trimmed band, or
/// the tile value of a new leaf).
///
/// OpenVDB's tools::dilateActiveValues() does the same without the shell
/// clip, but builds a whole mask tree per call (a 32^3-entry root table that
/// is zeroed each time): for the small bands of many fronts advanced step by
/// step, that fixed cost was ~10x the work of the advection itself. This one
/// works on the leaves' 64-bit mask words and touches nothing else.
void dilateWithinShell(openvdb::FloatTree& band, const BandLeaves& leaves,
                       const openvdb::MaskTree& shell, float sourceLimit);

/// Replaces every leaf of @a band without active voxels by an inactive tile
/// of value -background when its shell voxels are all inside (negative),
/// +background when all are outside; leaves whose shell voxels disagree stay.
///
/// OpenVDB's tools::pruneLevelSet() takes the sign of a leaf's first voxel,
/// which in a shell is often a voxel outside the shell that never held a
/// distance: the tile would then flip a region the front already covered
/// back to "outside".
void pruneBandWithinShell(openvdb::FloatTree& band, const BandLeaves& leaves,
                          const openvdb::MaskTree& shell);

} // namespace vdbseg::levelset
