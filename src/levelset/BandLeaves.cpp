#include "BandLeaves.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace vdbseg::levelset {

static_assert(OPENVDB_ABI_VERSION_NUMBER >= 9,
              "BandLeaves keeps each leaf's list index in LeafNode::transientData (ABI 9 and later)");

void BandLeaves::rebuild(openvdb::FloatTree& tree, int scratchBuffers)
{
    mLeaves.clear();
    mLeaves.reserve(tree.leafCount());
    for (auto leaf = tree.beginLeaf(); leaf; ++leaf) mLeaves.push_back(leaf.getLeaf());

    // Each leaf carries its index in OpenVDB's per-leaf transient slot, so a
    // neighbour found by the accessor names its index without a lookup
    // table (every leaf of the tree is in the list). The engine owns that
    // slot of a front's leaves; it is valid until the tree's leaves change.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mLeaves.size(), 256),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t n = range.begin(); n < range.end(); ++n) {
            mLeaves[n]->setTransientData(static_cast<openvdb::Index32>(n));
        }
    });
    mNeighbours.resize(mLeaves.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mLeaves.size(), 64),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        openvdb::tree::ValueAccessor<const openvdb::FloatTree> accessor(tree);
        for (std::size_t n = range.begin(); n < range.end(); ++n) {
            const openvdb::Coord origin = mLeaves[n]->origin();
            for (std::size_t f = 0; f < 6; ++f) {
                const FloatLeaf* other = accessor.probeConstLeaf(neighbourLeafOrigin(origin, f));
                mNeighbours[n][f] = other ? static_cast<std::int32_t>(other->transientData()) : kNone;
            }
        }
    });
    const std::size_t needed =
        static_cast<std::size_t>(scratchBuffers) * mLeaves.size() * FloatLeaf::SIZE;
    if (mScratch.size() < needed) mScratch.resize(needed);
}

void BandLeaves::commit(int buffer)
{
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mLeaves.size(), 16),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t n = range.begin(); n < range.end(); ++n) {
            float* data = mLeaves[n]->buffer().data();
            const float* source = values(n, buffer);
            for (auto voxel = mLeaves[n]->getValueMask().beginOn(); voxel; ++voxel) {
                data[voxel.pos()] = source[voxel.pos()];
            }
        }
    });
}

} // namespace vdbseg::levelset
