#include "GraphSearch.h"

#include <vdbseg/Error.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <functional>
#include <queue>
#include <string>
#include <utility>

namespace vdbseg::detail {

namespace {

void requireWellFormed(const NeighborGraph& graph)
{
    const std::size_t n = graph.size();
    if (graph.indices.size() != graph.distances.size() ||
        (n == 0 ? !graph.indices.empty()
                : graph.offsets.front() != 0 || graph.offsets.back() != graph.indices.size())) {
        throw InputError("neighbour graph: offsets, indices and distances disagree in size");
    }
    for (std::size_t i = 0; i < n; ++i) {
        if (graph.offsets[i] > graph.offsets[i + 1]) {
            throw InputError("neighbour graph: offsets decrease at point " + std::to_string(i));
        }
    }
    for (std::uint32_t j : graph.indices) {
        if (j >= n) {
            throw InputError("neighbour graph: neighbour index " + std::to_string(j) +
                             " is out of range for " + std::to_string(n) + " points");
        }
    }
}

/// The neighbour lists of the flagged rows sorted by index, so that "does j
/// list i" is a binary search: a linear scan of row j for every edge (i, j)
/// made the symmetrization quadratic in the degree (the seeds stage of
/// `vdb_segment segment` on a 200k-point creature with --auto-seeds auto:
/// 6.7 s with the scan, 2.0 s with this and the parallel gathering below).
class SortedRows
{
public:
    SortedRows(const NeighborGraph& graph, const std::vector<char>& rows, std::size_t maxDegree)
        : mOffsets(graph.size() + 1, 0)
    {
        const std::size_t n = graph.size();
        for (std::size_t i = 0; i < n; ++i) {
            mOffsets[i + 1] = mOffsets[i] + (rows[i] ? std::min(graph.degree(i), maxDegree) : 0);
        }
        mIndices.resize(mOffsets[n]);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                          [&](const tbb::blocked_range<std::size_t>& range) {
            for (std::size_t i = range.begin(); i < range.end(); ++i) {
                if (!rows[i]) continue;
                const auto first = graph.indices.begin() + static_cast<std::ptrdiff_t>(graph.offsets[i]);
                const auto last = first + static_cast<std::ptrdiff_t>(mOffsets[i + 1] - mOffsets[i]);
                const auto out = mIndices.begin() + static_cast<std::ptrdiff_t>(mOffsets[i]);
                std::sort(out, std::copy(first, last, out));
            }
        });
    }

    /// Whether flagged row @a i lists @a j.
    bool lists(std::uint32_t i, std::uint32_t j) const
    {
        const auto first = mIndices.begin() + static_cast<std::ptrdiff_t>(mOffsets[i]);
        const auto last = mIndices.begin() + static_cast<std::ptrdiff_t>(mOffsets[i + 1]);
        return std::binary_search(first, last, j);
    }

private:
    std::vector<std::size_t> mOffsets;
    std::vector<std::uint32_t> mIndices;
};

} // namespace

NeighborGraph symmetricRows(const NeighborGraph& graph, const std::vector<char>& rows,
                            std::size_t maxDegree)
{
    requireWellFormed(graph);
    const std::size_t n = graph.size();
    const SortedRows sorted(graph, rows, maxDegree);
    const auto listedEnd = [&](std::size_t i) {
        return graph.offsets[i] + std::min(graph.degree(i), maxDegree);
    };

    // Row j: its own list, plus every i that lists j without j listing it.
    // Those unreturned edges are few (about one in ten of a k-NN graph), so
    // they are gathered in parallel and sorted, instead of a second copy of
    // every edge; the sort makes the rows independent of the thread count.
    struct Reverse
    {
        std::uint32_t row, neighbor;
        float distance;
        bool operator<(const Reverse& other) const
        {
            return row != other.row ? row < other.row : neighbor < other.neighbor;
        }
    };
    tbb::enumerable_thread_specific<std::vector<Reverse>> found;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        std::vector<Reverse>& local = found.local();
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
            for (std::size_t e = graph.offsets[i]; e < listedEnd(i); ++e) {
                const std::uint32_t j = graph.indices[e];
                if (rows[j] && !sorted.lists(j, static_cast<std::uint32_t>(i))) {
                    local.push_back({j, static_cast<std::uint32_t>(i), graph.distances[e]});
                }
            }
        }
    });
    std::vector<Reverse> reverse;
    for (const std::vector<Reverse>& local : found) reverse.insert(reverse.end(), local.begin(), local.end());
    tbb::parallel_sort(reverse.begin(), reverse.end());

    std::vector<std::size_t> count(n, 0), reverseBegin(n + 1, 0);
    for (const Reverse& edge : reverse) ++reverseBegin[edge.row + 1];
    for (std::size_t i = 0; i < n; ++i) {
        count[i] = (rows[i] ? listedEnd(i) - graph.offsets[i] : 0) + reverseBegin[i + 1];
        reverseBegin[i + 1] += reverseBegin[i];
    }
    NeighborGraph symmetric;
    symmetric.offsets.assign(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) symmetric.offsets[i + 1] = symmetric.offsets[i] + count[i];
    symmetric.indices.resize(symmetric.offsets[n]);
    symmetric.distances.resize(symmetric.offsets[n]);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
            if (count[i] == 0) continue;
            std::size_t out = symmetric.offsets[i];
            if (rows[i]) {
                for (std::size_t e = graph.offsets[i]; e < listedEnd(i); ++e, ++out) {
                    symmetric.indices[out] = graph.indices[e];
                    symmetric.distances[out] = graph.distances[e];
                }
            }
            for (std::size_t r = reverseBegin[i]; r < reverseBegin[i + 1]; ++r, ++out) {
                symmetric.indices[out] = reverse[r].neighbor;
                symmetric.distances[out] = reverse[r].distance;
            }
        }
    });

    // Repeated neighbours (possible in hand-made lists) and self-loops go;
    // each row ends closest first, equal distances by index.
    struct Entry
    {
        std::uint32_t neighbor;
        float distance;
    };
    std::vector<std::size_t> kept(n, 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        std::vector<Entry> row;
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
            row.clear();
            for (std::size_t e = symmetric.offsets[i]; e < symmetric.offsets[i + 1]; ++e) {
                if (symmetric.indices[e] != i) row.push_back({symmetric.indices[e], symmetric.distances[e]});
            }
            std::sort(row.begin(), row.end(), [](const Entry& a, const Entry& b) {
                return a.neighbor != b.neighbor ? a.neighbor < b.neighbor : a.distance < b.distance;
            });
            row.erase(std::unique(row.begin(), row.end(),
                                  [](const Entry& a, const Entry& b) { return a.neighbor == b.neighbor; }),
                      row.end());
            std::sort(row.begin(), row.end(), [](const Entry& a, const Entry& b) {
                return a.distance != b.distance ? a.distance < b.distance : a.neighbor < b.neighbor;
            });
            for (std::size_t k = 0; k < row.size(); ++k) {
                symmetric.indices[symmetric.offsets[i] + k] = row[k].neighbor;
                symmetric.distances[symmetric.offsets[i] + k] = row[k].distance;
            }
            kept[i] = row.size();
        }
    });
    if (std::equal(kept.begin(), kept.end(), count.begin())) return symmetric;
    std::size_t out = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t first = symmetric.offsets[i];
        symmetric.offsets[i] = out;
        for (std::size_t k = 0; k < kept[i]; ++k, ++out) {
            symmetric.indices[out] = symmetric.indices[first + k];
            symmetric.distances[out] = symmetric.distances[first + k];
        }
    }
    symmetric.offsets[n] = out;
    symmetric.indices.resize(out);
    symmetric.distances.resize(out);
    return symmetric;
}

Components findComponents(const NeighborGraph& graph, const std::vector<char>& member)
{
    const std::size_t n = graph.size();
    Components components;
    components.componentOf.assign(n, -1);
    std::vector<std::uint32_t> queue;
    for (std::size_t start = 0; start < n; ++start) {
        if (!member[start] || components.componentOf[start] >= 0) continue;
        const auto id = static_cast<std::int32_t>(components.points.size());
        queue.assign(1, static_cast<std::uint32_t>(start));
        components.componentOf[start] = id;
        for (std::size_t head = 0; head < queue.size(); ++head) {
            const std::uint32_t p = queue[head];
            for (std::size_t e = graph.offsets[p]; e < graph.offsets[p + 1]; ++e) {
                const std::uint32_t q = graph.indices[e];
                if (!member[q] || components.componentOf[q] >= 0) continue;
                components.componentOf[q] = id;
                queue.push_back(q);
            }
        }
        std::sort(queue.begin(), queue.end());
        components.points.push_back(queue);
    }
    return components;
}

void lowerGeodesicDistances(const NeighborGraph& graph, const std::vector<std::uint32_t>& sources,
                            std::vector<float>& distance, std::vector<std::int32_t>* owner)
{
    // (distance, point) pairs: equal distances pop in index order, so the
    // visiting order is fixed by the data alone.
    using Item = std::pair<float, std::uint32_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> frontier;
    for (std::uint32_t source : sources) {
        distance[source] = 0.f;
        frontier.emplace(0.f, source);
    }
    while (!frontier.empty()) {
        const auto [reached, p] = frontier.top();
        frontier.pop();
        if (reached > distance[p]) continue;
        for (std::size_t e = graph.offsets[p]; e < graph.offsets[p + 1]; ++e) {
            const std::uint32_t q = graph.indices[e];
            const float through = reached + graph.distances[e];
            if (through < distance[q]) {
                distance[q] = through;
                if (owner) (*owner)[q] = (*owner)[p];
                frontier.emplace(through, q);
            }
        }
    }
}

} // namespace vdbseg::detail
