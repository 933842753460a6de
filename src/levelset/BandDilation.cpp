#include "BandDilation.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <vector>

namespace vdbseg::levelset {

namespace {

// An 8^3 leaf mask as eight 64-bit words: word x holds the voxels of slab x,
// bit 8 y + z.
using Word = std::uint64_t;
using Words = std::array<Word, 8>;
constexpr Word kZ0 = 0x0101010101010101ull; // bits with z = 0
constexpr Word kZ7 = 0x8080808080808080ull; // bits with z = 7

template <typename LeafT>
Words wordsOf(const LeafT& leaf)
{
    Words words;
    for (openvdb::Index x = 0; x < 8; ++x) words[x] = leaf.getValueMask().template getWord<Word>(x);
    return words;
}

/// Face-neighbour dilation of @a m inside its own leaf.
Words dilateInside(const Words& m)
{
    Words out;
    for (int x = 0; x < 8; ++x) {
        const Word w = m[x];
        Word d = w | ((w << 1) & ~kZ0) | ((w >> 1) & ~kZ7) | (w << 8) | (w >> 8);
        if (x > 0) d |= m[x - 1];
        if (x < 7) d |= m[x + 1];
        out[x] = d;
    }
    return out;
}

/// The voxels that @a m's active voxels reach in the leaf across face @a face
/// (order of kFaceOffsets).
Words acrossFace(const Words& m, int face)
{
    Words out{};
    switch (face) {
    case 0: out[7] = m[0]; break;                                     // -x
    case 1: out[0] = m[7]; break;                                     // +x
    case 2: for (int x = 0; x < 8; ++x) out[x] = (m[x] & 0xffull) << 56; break; // -y
    case 3: for (int x = 0; x < 8; ++x) out[x] = m[x] >> 56; break;   // +y
    case 4: for (int x = 0; x < 8; ++x) out[x] = (m[x] & kZ0) << 7; break; // -z
    case 5: for (int x = 0; x < 8; ++x) out[x] = (m[x] & kZ7) >> 7; break; // +z
    }
    return out;
}

constexpr int opposite(int face) { return face ^ 1; }

} // namespace

void dilateWithinShell(openvdb::FloatTree& band, const BandLeaves& leaves,
                       const openvdb::MaskTree& shell, float sourceLimit)
{
    // The active voxels that grow the band: |value| < sourceLimit.
    std::vector<Words> sources(leaves.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.size(), 16),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t n = range.begin(); n < range.end(); ++n) {
            const FloatLeaf& leaf = leaves.leaf(n);
            const float* values = leaf.buffer().data();
            Words& words = sources[n];
            words = wordsOf(leaf);
            for (openvdb::Index x = 0; x < 8; ++x) {
                for (Word bits = words[x]; bits != 0; bits &= bits - 1) {
                    const auto bit = static_cast<openvdb::Index>(__builtin_ctzll(bits));
                    if (!(std::fabs(values[64 * x + bit]) < sourceLimit)) words[x] &= ~(Word(1) << bit);
                }
            }
        }
    });

    // Pass 1 (parallel, topology read-only): each leaf pulls the voxels its
    // own and its neighbours' sources reach; growth into a leaf the band
    // does not have yet is pushed to a per-thread list.
    std::vector<Words> grown(leaves.size());
    using NewLeaf = std::pair<openvdb::Coord, Words>;
    tbb::enumerable_thread_specific<std::vector<NewLeaf>> newLeaves;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.size(), 16),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        auto& created = newLeaves.local();
        openvdb::tree::ValueAccessor<const openvdb::MaskTree> shellAccessor(shell);
        for (std::size_t n = range.begin(); n < range.end(); ++n) {
            const FloatLeaf& leaf = leaves.leaf(n);
            const Words active = wordsOf(leaf);
            Words reach = dilateInside(sources[n]);
            for (int f = 0; f < 6; ++f) {
                const std::int32_t m = leaves.neighbours(n)[static_cast<std::size_t>(f)];
                if (m != BandLeaves::kNone) {
                    const Words in = acrossFace(sources[static_cast<std::size_t>(m)], opposite(f));
                    for (int x = 0; x < 8; ++x) reach[x] |= in[x];
                } else {
                    const openvdb::Coord origin = neighbourLeafOrigin(leaf.origin(), static_cast<std::size_t>(f));
                    const MaskLeaf* shellLeaf = shellAccessor.probeConstLeaf(origin);
                    if (!shellLeaf) continue;
                    Words out = acrossFace(sources[n], f);
                    const Words allowed = wordsOf(*shellLeaf);
                    Word any = 0;
                    for (int x = 0; x < 8; ++x) any |= (out[x] &= allowed[x]);
                    if (any) created.emplace_back(origin, out);
                }
            }
            const MaskLeaf* shellLeaf = shellAccessor.probeConstLeaf(leaf.origin());
            const Words allowed = shellLeaf ? wordsOf(*shellLeaf) : Words{};
            for (int x = 0; x < 8; ++x) grown[n][x] = reach[x] & allowed[x] & ~active[x];
        }
    });

    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.size(), 64),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t n = range.begin(); n < range.end(); ++n) {
            auto& mask = leaves.leaf(n).getValueMask();
            for (openvdb::Index x = 0; x < 8; ++x) mask.template getWord<Word>(x) |= grown[n][x];
        }
    });

    // New leaves take the value of the tile they replace (the band's
    // background with the sign of the region), so only the mask changes.
    std::map<openvdb::Coord, Words> merged;
    for (const auto& list : newLeaves) {
        for (const auto& [origin, words] : list) {
            Words& target = merged[origin];
            for (int x = 0; x < 8; ++x) target[x] |= words[x];
        }
    }
    for (const auto& [origin, words] : merged) {
        FloatLeaf* leaf = band.touchLeaf(origin);
        auto& mask = leaf->getValueMask();
        for (openvdb::Index x = 0; x < 8; ++x) mask.template getWord<Word>(x) |= words[x];
    }
}

void pruneBandWithinShell(openvdb::FloatTree& band, const BandLeaves& leaves,
                          const openvdb::MaskTree& shell)
{
    enum class Collapse : std::uint8_t { Keep, Inside, Outside };
    std::vector<Collapse> decisions(leaves.size(), Collapse::Keep);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.size(), 64),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        openvdb::tree::ValueAccessor<const openvdb::MaskTree> shellAccessor(shell);
        for (std::size_t n = range.begin(); n < range.end(); ++n) {
            const FloatLeaf& leaf = leaves.leaf(n);
            if (!leaf.isInactive()) continue;
            const MaskLeaf* shellLeaf = shellAccessor.probeConstLeaf(leaf.origin());
            bool negative = false, positive = false;
            if (shellLeaf) {
                for (auto voxel = shellLeaf->cbeginValueOn(); voxel; ++voxel) {
                    (leaf.getValue(voxel.pos()) < 0.f ? negative : positive) = true;
                }
            }
            if (negative && !positive) decisions[n] = Collapse::Inside;
            if (positive && !negative) decisions[n] = Collapse::Outside;
        }
    });
    const float background = band.background();
    std::vector<std::pair<openvdb::Coord, float>> tiles;
    for (std::size_t n = 0; n < decisions.size(); ++n) {
        if (decisions[n] == Collapse::Keep) continue;
        tiles.emplace_back(leaves.leaf(n).origin(),
                           decisions[n] == Collapse::Inside ? -background : background);
    }
    for (const auto& [origin, value] : tiles) band.addTile(1, origin, value, false);
}

} // namespace vdbseg::levelset
