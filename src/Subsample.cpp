#include <vdbseg/Subsample.h>

#include <vdbseg/Error.h>
#include <vdbseg/NeighborIndex.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <string>

namespace vdbseg {

namespace {

/// A fixed pseudo-random rank of point @a i (SplitMix64's finalizer).
std::uint64_t pointRank(std::uint64_t i)
{
    i += 0x9e3779b97f4a7c15ull;
    i = (i ^ (i >> 30)) * 0xbf58476d1ce4e5b9ull;
    i = (i ^ (i >> 27)) * 0x94d049bb133111ebull;
    return i ^ (i >> 31);
}

} // namespace

std::vector<std::uint32_t> subsamplePoints(std::size_t pointCount, std::size_t target,
                                           const std::vector<std::uint32_t>& keep)
{
    if (target == 0) throw ParameterError("the subsample size must be at least 1");
    for (std::uint32_t k : keep) {
        if (k >= pointCount) {
            throw ParameterError("subsample: point " + std::to_string(k) + " to keep is not below " +
                                 std::to_string(pointCount));
        }
    }
    std::vector<std::uint32_t> subset;
    if (pointCount <= target) {
        subset.resize(pointCount);
        for (std::size_t i = 0; i < pointCount; ++i) subset[i] = static_cast<std::uint32_t>(i);
        return subset;
    }
    // The target lowest ranks; (rank, index) pairs are distinct, so the
    // choice is a strict order and does not depend on the algorithm. Ranks
    // are recomputed in the comparisons rather than stored: 4 bytes a point
    // instead of 16.
    std::vector<std::uint32_t> order(pointCount);
    for (std::size_t i = 0; i < pointCount; ++i) order[i] = static_cast<std::uint32_t>(i);
    std::nth_element(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(target), order.end(),
                     [](std::uint32_t a, std::uint32_t b) {
                         const std::uint64_t ra = pointRank(a), rb = pointRank(b);
                         return ra != rb ? ra < rb : a < b;
                     });
    subset.reserve(target + keep.size());
    subset.assign(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(target));
    subset.insert(subset.end(), keep.begin(), keep.end());
    std::sort(subset.begin(), subset.end());
    subset.erase(std::unique(subset.begin(), subset.end()), subset.end());
    return subset;
}

std::vector<std::uint32_t> nearestSubsetMember(const std::vector<Eigen::Vector3f>& positions,
                                               const std::vector<std::uint32_t>& subset)
{
    if (subset.empty()) throw ParameterError("nearestSubsetMember: the subset is empty");
    std::vector<Eigen::Vector3f> members;
    members.reserve(subset.size());
    for (std::uint32_t i : subset) {
        if (i >= positions.size()) {
            throw ParameterError("nearestSubsetMember: subset index " + std::to_string(i) +
                                 " is not below " + std::to_string(positions.size()));
        }
        members.push_back(positions[i]);
    }
    const NeighborIndex index(members);
    std::vector<std::uint32_t> nearest(positions.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, positions.size(), 2048),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
            nearest[i] = index.nearest(positions[i]);
        }
    });
    // A member that coincides with another maps to itself, not to its twin.
    for (std::size_t m = 0; m < subset.size(); ++m) nearest[subset[m]] = static_cast<std::uint32_t>(m);
    return nearest;
}

} // namespace vdbseg
