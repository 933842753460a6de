// Internal: the leaves of a front's narrow band, each with its six face
// neighbour leaves, and scratch buffers for Jacobi-style passes.
//
// The engine's passes read a voxel's six face neighbours many times per step.
// Looking neighbours up through a ValueAccessor costs a tree descent whenever
// the neighbour is in another leaf (more than half of the voxels of an 8^3
// leaf touch a face), so the neighbour leaves are resolved once per leaf and
// topology change instead, as indices, so that a pass can read its input from
// the leaves' own buffers or from any scratch buffer alike.
#pragma once

#include "FaceNeighbours.h"

#include <openvdb/openvdb.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace vdbseg::levelset {

using FloatLeaf = openvdb::FloatTree::LeafNodeType;
using MaskLeaf = openvdb::MaskTree::LeafNodeType;

/// Origin of the leaf across face @a face of the leaf at @a origin.
inline openvdb::Coord neighbourLeafOrigin(const openvdb::Coord& origin, std::size_t face)
{
    const openvdb::Coord& step = kFaceOffsets[face];
    constexpr int dim = static_cast<int>(FloatLeaf::DIM);
    return origin.offsetBy(step.x() * dim, step.y() * dim, step.z() * dim);
}

/// Origin of the leaf that holds @a voxel.
inline openvdb::Coord leafOrigin(const openvdb::Coord& voxel)
{
    return voxel & ~static_cast<openvdb::Int32>(FloatLeaf::DIM - 1);
}

/// Where the face neighbour of an 8^3 leaf's voxel lies: in the leaf itself
/// (slot 0) or in the neighbour leaf across that face (slot 1 + face), and
/// its offset there.
struct FaceNeighbourVoxel
{
    int slot;
    openvdb::Index offset;
};

/// The face neighbour across face @a face (order of kFaceOffsets) of voxel
/// offset @a i (x in bits 6-8, y in 3-5, z in 0-2).
inline FaceNeighbourVoxel faceNeighbourVoxel(openvdb::Index i, int face)
{
    static_assert(FloatLeaf::LOG2DIM == 3, "the strides below assume 8^3 leaves");
    const int shift = 6 - 3 * (face >> 1);
    const bool plus = face & 1;
    const openvdb::Index stride = openvdb::Index(1) << shift;
    const openvdb::Index coordinate = (i >> shift) & 7;
    if (plus ? coordinate < 7 : coordinate > 0) return {0, plus ? i + stride : i - stride};
    return {1 + face, plus ? i - 7 * stride : i + 7 * stride};
}

/// The value buffers of the leaf of a tree that holds a voxel and of its six
/// face neighbour leaves (slots as in FaceNeighbourVoxel; null where a leaf
/// is missing), for passes that read a fixed-topology grid (the owners, the
/// path records) around each voxel of a leaf. Reading the buffers directly
/// skips the per-value check of OpenVDB's delayed loading and the tree
/// descent an accessor needs across a leaf face.
template <typename TreeT>
struct NeighbourLeafValues
{
    using ValueType = typename TreeT::ValueType;
    const ValueType* values[7] = {};

    /// Looks up the leaves around @a voxel (any voxel of its leaf).
    void moveTo(openvdb::tree::ValueAccessor<const TreeT>& accessor, const openvdb::Coord& voxel)
    {
        static_assert(TreeT::LeafNodeType::DIM == FloatLeaf::DIM, "leaves of one size");
        const auto* leaf = accessor.probeConstLeaf(voxel);
        values[0] = leaf ? leaf->buffer().data() : nullptr;
        const openvdb::Coord origin = leafOrigin(voxel);
        for (std::size_t f = 0; f < 6; ++f) {
            const auto* other = accessor.probeConstLeaf(neighbourLeafOrigin(origin, f));
            values[f + 1] = other ? other->buffer().data() : nullptr;
        }
    }
};

class BandLeaves
{
public:
    static constexpr std::int32_t kNone = -1;
    /// Neighbour leaf indices in the face order of kFaceOffsets (or kNone).
    using Neighbours = std::array<std::int32_t, 6>;
    /// Where a pass reads values: the leaves' buffers or a scratch buffer.
    static constexpr int kLeafValues = -1;

    /// Collects the leaves of @a tree and their face neighbours, and makes
    /// room for @a scratchBuffers scratch values per voxel.
    void rebuild(openvdb::FloatTree& tree, int scratchBuffers);

    std::size_t size() const { return mLeaves.size(); }
    FloatLeaf& leaf(std::size_t n) const { return *mLeaves[n]; }
    const Neighbours& neighbours(std::size_t n) const { return mNeighbours[n]; }
    /// Neighbour leaf across @a face of leaf @a n, or null.
    FloatLeaf* neighbourLeaf(std::size_t n, std::size_t face) const
    {
        const std::int32_t m = mNeighbours[n][face];
        return m == kNone ? nullptr : mLeaves[static_cast<std::size_t>(m)];
    }
    /// 512 values of leaf @a n in @a buffer (a scratch index or kLeafValues).
    float* values(std::size_t n, int buffer)
    {
        if (buffer == kLeafValues) return mLeaves[n]->buffer().data();
        return mScratch.data() + scratchOffset(n, buffer);
    }
    const float* values(std::size_t n, int buffer) const
    {
        if (buffer == kLeafValues) return mLeaves[n]->buffer().data();
        return mScratch.data() + scratchOffset(n, buffer);
    }

    /// Copies scratch buffer @a buffer into the leaves' values, active voxels
    /// only (inactive values keep the sign information of the band). Parallel.
    void commit(int buffer);

    /// Pointers to the values (in @a buffer) and active masks of leaf @a n
    /// and of its six face neighbours, for LeafView::gather().
    struct LeafView view(std::size_t n, int buffer) const;

private:
    std::size_t scratchOffset(std::size_t n, int buffer) const
    {
        return (static_cast<std::size_t>(buffer) * mLeaves.size() + n) * FloatLeaf::SIZE;
    }

    std::vector<FloatLeaf*> mLeaves;
    std::vector<Neighbours> mNeighbours;
    std::vector<float> mScratch;
};

/// A leaf and its six face neighbours (slot 0 the leaf, 1 + face the
/// neighbour across that face, in the order of kFaceOffsets): where a pass
/// reads values and active states.
struct LeafView
{
    const float* values[7];
    const FloatLeaf::NodeMaskType* masks[7]; ///< null where there is no neighbour leaf

    /// The six face neighbours of voxel offset @a i; an inactive or missing
    /// neighbour is marked absent (its one-sided difference is then zero, the
    /// zero-flux boundary).
    void gather(openvdb::Index i, FaceNeighbours& out) const
    {
        for (int face = 0; face < 6; ++face) {
            const FaceNeighbourVoxel next = faceNeighbourVoxel(i, face);
            const FloatLeaf::NodeMaskType* mask = masks[next.slot];
            const bool on = mask != nullptr && mask->isOn(next.offset);
            out.present[face] = on;
            out.value[face] = on ? values[next.slot][next.offset] : 0.f;
        }
    }
};

inline LeafView BandLeaves::view(std::size_t n, int buffer) const
{
    LeafView view;
    view.values[0] = values(n, buffer);
    view.masks[0] = &mLeaves[n]->getValueMask();
    for (std::size_t f = 0; f < 6; ++f) {
        const std::int32_t m = mNeighbours[n][f];
        view.values[f + 1] = m == kNone ? nullptr : values(static_cast<std::size_t>(m), buffer);
        view.masks[f + 1] = m == kNone ? nullptr : &mLeaves[static_cast<std::size_t>(m)]->getValueMask();
    }
    return view;
}

} // namespace vdbseg::levelset
