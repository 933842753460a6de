#include <vdbseg/BoundaryCut.h>

#include <vdbseg/Error.h>

#include "BinaryEnergy.h"
#include "GraphSearch.h"
#include "LendingPool.h"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>
#include <string>
#include <thread>
#include <utility>

namespace vdbseg {

namespace {

/// The data of one zone, in local indices: points 0..n-1, segments 0..k-1.
struct Zone
{
    std::vector<std::uint32_t> points;   ///< global indices, increasing
    std::vector<std::int32_t> segments;  ///< labels on the rim, increasing
    struct Link
    {
        std::uint32_t p, q; ///< p < q
        double weight;      ///< C(p, q)
    };
    std::vector<Link> links; ///< edges between two zone points
    /// Edges to the rim, summed per segment: the entries of point p are
    /// rimSegment/rimWeight[rimOffsets[p] .. rimOffsets[p + 1]).
    std::vector<std::size_t> rimOffsets;
    std::vector<std::uint32_t> rimSegment;
    std::vector<double> rimWeight;
    std::vector<double> rimTotal; ///< per point: sum of its rim weights

    std::size_t size() const { return points.size(); }

    /// Cost of the rim edges of p cut when p takes @a segment (the rim is
    /// held at its labels: an infinite t-link contracted into the terminal).
    double rimCost(std::uint32_t p, std::uint32_t segment) const
    {
        double kept = 0.0;
        for (std::size_t e = rimOffsets[p]; e < rimOffsets[p + 1]; ++e) {
            if (rimSegment[e] == segment) kept = rimWeight[e];
        }
        return rimTotal[p] - kept;
    }

    /// Eq. 15 energy of the local labels @a segmentOf.
    double energy(const std::vector<std::uint32_t>& segmentOf) const
    {
        double total = 0.0;
        for (std::uint32_t p = 0; p < size(); ++p) total += rimCost(p, segmentOf[p]);
        for (const Link& link : links) {
            if (segmentOf[link.p] != segmentOf[link.q]) total += link.weight;
        }
        return total;
    }
};

/// Everything the zones share (read-only while they run in parallel).
struct CutContext
{
    CutContext(const NeighborGraph& symmetricGraph, const std::vector<std::int32_t>& inputLabels,
               std::vector<Eigen::Vector3f> normals)
        : graph(symmetricGraph), labels(inputLabels), unitNormals(std::move(normals))
    {
    }

    const NeighborGraph& graph;              ///< symmetric rows of the unlabeled points
    const std::vector<std::int32_t>& labels; ///< input labels
    std::vector<Eigen::Vector3f> unitNormals;
    double meanDeviation = 0.0;              ///< avg d
    std::vector<std::uint32_t> localIndex;   ///< per point: its index in its zone

    double deviation(std::uint32_t p, std::uint32_t q) const
    {
        const double cosine = std::clamp<double>(unitNormals[p].dot(unitNormals[q]), -1.0, 1.0);
        return 1.0 - cosine;
    }
    /// Eq. 15.
    double capacity(std::uint32_t p, std::uint32_t q) const
    {
        if (meanDeviation <= 0.0) return 1.0; // every normal equal: all edges alike
        return 1.0 / (1.0 + deviation(p, q) / meanDeviation);
    }
};

Zone buildZone(const CutContext& context, std::vector<std::uint32_t> points)
{
    Zone zone;
    zone.points = std::move(points);
    const NeighborGraph& graph = context.graph;
    for (std::uint32_t p : zone.points) {
        for (std::size_t e = graph.offsets[p]; e < graph.offsets[p + 1]; ++e) {
            const std::int32_t label = context.labels[graph.indices[e]];
            if (label >= 0) zone.segments.push_back(label);
        }
    }
    std::sort(zone.segments.begin(), zone.segments.end());
    zone.segments.erase(std::unique(zone.segments.begin(), zone.segments.end()), zone.segments.end());

    zone.rimOffsets.assign(1, 0);
    zone.rimTotal.assign(zone.size(), 0.0);
    std::vector<std::pair<std::uint32_t, double>> rim;
    for (std::uint32_t local = 0; local < zone.size(); ++local) {
        const std::uint32_t p = zone.points[local];
        rim.clear();
        for (std::size_t e = graph.offsets[p]; e < graph.offsets[p + 1]; ++e) {
            const std::uint32_t q = graph.indices[e];
            const std::int32_t label = context.labels[q];
            const double weight = context.capacity(p, q);
            if (label < 0) {
                if (p < q) zone.links.push_back({local, context.localIndex[q], weight});
                continue;
            }
            const auto segment = static_cast<std::uint32_t>(
                std::lower_bound(zone.segments.begin(), zone.segments.end(), label) -
                zone.segments.begin());
            rim.emplace_back(segment, weight);
            zone.rimTotal[local] += weight;
        }
        std::sort(rim.begin(), rim.end());
        for (std::size_t i = 0; i < rim.size(); ++i) {
            if (i > 0 && rim[i].first == rim[i - 1].first) {
                zone.rimWeight.back() += rim[i].second;
            } else {
                zone.rimSegment.push_back(rim[i].first);
                zone.rimWeight.push_back(rim[i].second);
            }
        }
        zone.rimOffsets.push_back(zone.rimSegment.size());
    }
    // The zone lives through every max-flow: no growth slack.
    zone.links.shrink_to_fit();
    zone.rimSegment.shrink_to_fit();
    zone.rimWeight.shrink_to_fit();
    return zone;
}

/// The pairs of the zone's binary energies, one per link (in the order of links).
std::vector<detail::BinaryEnergy::Pair> pairsOf(const Zone& zone)
{
    std::vector<detail::BinaryEnergy::Pair> pairs;
    pairs.reserve(zone.links.size());
    for (const Zone::Link& link : zone.links) pairs.push_back({link.p, link.q});
    return pairs;
}

/// Exact: x_p = 0 takes segment 0, x_p = 1 segment 1.
std::vector<std::uint32_t> cutTwoSegments(const Zone& zone)
{
    const auto n = static_cast<std::uint32_t>(zone.size());
    detail::BinaryEnergy energy(zone.size(), pairsOf(zone));
    for (std::uint32_t p = 0; p < n; ++p) energy.addUnary(p, zone.rimCost(p, 0), zone.rimCost(p, 1));
    for (std::size_t i = 0; i < zone.links.size(); ++i) {
        const double w = zone.links[i].weight;
        energy.addPairwise(i, 0.0, w, w, 0.0);
    }
    energy.minimize();
    std::vector<std::uint32_t> segmentOf(n);
    for (std::uint32_t p = 0; p < n; ++p) segmentOf[p] = static_cast<std::uint32_t>(energy.value(p));
    return segmentOf;
}

/// Start of alpha-expansion: the segment with the heaviest rim edges where
/// there is a rim, spread inwards breadth-first.
std::vector<std::uint32_t> initialSegments(const CutContext& context, const Zone& zone)
{
    constexpr auto kNone = std::numeric_limits<std::uint32_t>::max();
    std::vector<std::uint32_t> segmentOf(zone.size(), kNone);
    std::vector<std::uint32_t> queue;
    for (std::uint32_t p = 0; p < zone.size(); ++p) {
        double heaviest = 0.0;
        for (std::size_t e = zone.rimOffsets[p]; e < zone.rimOffsets[p + 1]; ++e) {
            if (segmentOf[p] == kNone || zone.rimWeight[e] > heaviest) {
                segmentOf[p] = zone.rimSegment[e];
                heaviest = zone.rimWeight[e];
            }
        }
        if (segmentOf[p] != kNone) queue.push_back(p);
    }
    const NeighborGraph& graph = context.graph;
    for (std::size_t head = 0; head < queue.size(); ++head) {
        const std::uint32_t p = queue[head];
        const std::uint32_t global = zone.points[p];
        for (std::size_t e = graph.offsets[global]; e < graph.offsets[global + 1]; ++e) {
            const std::uint32_t q = graph.indices[e];
            if (context.labels[q] >= 0) continue;
            const std::uint32_t local = context.localIndex[q];
            if (segmentOf[local] != kNone) continue;
            segmentOf[local] = segmentOf[p];
            queue.push_back(local);
        }
    }
    return segmentOf;
}

/// The order of alpha-expansion's moves (Boykov, Veksler & Zabih 2001):
/// cycles over the segments until a whole cycle lowers nothing (or
/// maxCycles). An expansion of alpha cannot lower the energy again until
/// another move changed the labels: neither right after it failed, nor right
/// after it succeeded (every alpha-expansion of its result is one of its
/// input). Such moves are skipped; the result is the same, with fewer
/// max-flows. A copy told of no success predicts the moves to come.
class ExpansionSchedule
{
public:
    ExpansionSchedule(std::size_t segments, int maxCycles) : mTriedAt(segments, -1), mMaxCycles(maxCycles) {}

    /// The next segment to expand, or none: converged or out of cycles.
    std::optional<std::uint32_t> next()
    {
        for (;;) {
            if (!mInCycle) {
                if (mCycles >= mMaxCycles || !mLoweredLastCycle) return std::nullopt;
                ++mCycles;
                mInCycle = true;
                mNext = 0;
                mLoweredThisCycle = false;
            }
            if (mNext == mTriedAt.size()) {
                mInCycle = false;
                mLoweredLastCycle = mLoweredThisCycle;
                continue;
            }
            const auto alpha = static_cast<std::uint32_t>(mNext++);
            if (mTriedAt[alpha] >= mLastChange) continue;
            mTriedAt[alpha] = ++mMoves;
            return alpha;
        }
    }
    /// The move next() gave last lowered the energy.
    void lowered()
    {
        mLoweredThisCycle = true;
        mLastChange = mMoves;
    }
    int moves() const { return mMoves; }
    int cycles() const { return mCycles; }
    /// Once next() gave none: whether it stopped because a cycle lowered nothing.
    bool converged() const { return !mLoweredLastCycle; }

private:
    std::vector<int> mTriedAt; ///< per segment: the move that last expanded it
    int mMaxCycles;
    int mLastChange = 0, mMoves = 0, mCycles = 0;
    std::size_t mNext = 0;
    bool mInCycle = false, mLoweredThisCycle = false, mLoweredLastCycle = true;
};

/// One expansion of a segment, solved once, by whichever thread takes it.
/// The thread that runs alpha-expansion offers the moves that come after
/// the current one if it lowers nothing (the labels are then the same) to
/// threads with nothing else to do; should it lower the energy, the moves
/// offered are dropped. Every move is solved from the labels the sequential
/// order gives it, so the result does not depend on the threads.
struct ExpansionMove
{
    enum State { Offered, Taken, Solved, Failed, Dropped };

    explicit ExpansionMove(std::uint32_t segment) : alpha(segment) {}
    const std::uint32_t alpha;
    std::atomic<State> state{Offered};
    std::vector<std::uint32_t> segmentOf; ///< the labels after the move
    double energy = 0.0;                  ///< and their Eq. 15 energy

    /// Claims the move; false when another thread has or it was dropped.
    bool take()
    {
        State offered = Offered;
        return state.compare_exchange_strong(offered, Taken);
    }
    void drop()
    {
        State offered = Offered;
        state.compare_exchange_strong(offered, Dropped);
    }
    bool done() const
    {
        const State now = state.load(std::memory_order_acquire);
        return now == Solved || now == Failed;
    }
};

/// Solves @a move from the labels @a segmentOf with the flow graph @a energy.
void solveExpansion(const Zone& zone, const std::vector<std::uint32_t>& segmentOf,
                    detail::BinaryEnergy& energy, ExpansionMove& move)
{
    const auto n = static_cast<std::uint32_t>(zone.size());
    const std::uint32_t alpha = move.alpha;
    // x_p = 1: p switches to alpha; x_p = 0: p keeps its segment.
    for (std::uint32_t p = 0; p < n; ++p) {
        energy.addUnary(p, zone.rimCost(p, segmentOf[p]), zone.rimCost(p, alpha));
    }
    for (std::size_t i = 0; i < zone.links.size(); ++i) {
        const Zone::Link& link = zone.links[i];
        const std::uint32_t a = segmentOf[link.p], b = segmentOf[link.q];
        const double w = link.weight;
        energy.addPairwise(i, a != b ? w : 0.0, a != alpha ? w : 0.0, alpha != b ? w : 0.0, 0.0);
    }
    energy.minimize();
    move.segmentOf.resize(n);
    for (std::uint32_t p = 0; p < n; ++p) move.segmentOf[p] = energy.value(p) ? alpha : segmentOf[p];
    move.energy = zone.energy(move.segmentOf);
}

/// Alpha-expansion on the Potts energy of the zone, in the order of
/// ExpansionSchedule, with the moves ahead offered to idle threads.
std::vector<std::uint32_t> expandSegments(const CutContext& context, const Zone& zone,
                                          int maxCycles, BoundaryZone& report,
                                          Interrupter* interrupter)
{
    using Labels = std::shared_ptr<const std::vector<std::uint32_t>>;
    Labels labels = std::make_shared<const std::vector<std::uint32_t>>(initialSegments(context, zone));
    double current = zone.energy(*labels);
    ExpansionSchedule schedule(zone.segments.size(), maxCycles);

    detail::LendingPool<detail::BinaryEnergy> energies;
    const auto solve = [&](const std::vector<std::uint32_t>& from, ExpansionMove& move) {
        const auto energy = energies.lend(
            [&] { return std::make_unique<detail::BinaryEnergy>(zone.size(), pairsOf(zone)); });
        solveExpansion(zone, from, *energy, move);
    };
    // One move ahead per other thread the run may use (the arena's size,
    // bounded by tbb::global_control as --threads sets it). Offering costs
    // a thread that has zones of its own nothing: it runs its own tasks
    // before it steals.
    constexpr int kMostAhead = 4;
    const int threads = std::min(tbb::this_task_arena::max_concurrency(),
                                 static_cast<int>(tbb::global_control::active_value(
                                     tbb::global_control::max_allowed_parallelism)));
    const auto ahead = static_cast<std::size_t>(std::clamp(threads - 1, 0, kMostAhead));
    std::deque<std::shared_ptr<ExpansionMove>> offered; // the moves after the current one, in order
    tbb::task_group helpers;
    // The helpers read the zone and the labels: they end before those do.
    // Moves not yet taken are dropped first, so that an exception (an
    // interrupt) waits for the max-flows already running only.
    struct WaitForHelpers
    {
        tbb::task_group& group;
        std::deque<std::shared_ptr<ExpansionMove>>& offered;
        ~WaitForHelpers()
        {
            for (const auto& move : offered) move->drop();
            group.wait();
        }
    } waitForHelpers{helpers, offered};

    while (const std::optional<std::uint32_t> alpha = schedule.next()) {
        checkInterrupt(interrupter);
        std::shared_ptr<ExpansionMove> move;
        if (!offered.empty() && offered.front()->alpha == *alpha) {
            move = std::move(offered.front());
            offered.pop_front();
        } else {
            // Only a wrong prediction gets here (asserted in debug builds);
            // the move is then solved afresh, with no move offered before it.
            assert(offered.empty());
            for (const auto& stale : offered) stale->drop();
            offered.clear();
            move = std::make_shared<ExpansionMove>(*alpha);
        }
        ExpansionSchedule future = schedule;
        for (std::size_t i = 0; i < offered.size(); ++i) future.next();
        while (offered.size() < ahead) {
            const std::optional<std::uint32_t> later = future.next();
            if (!later) break;
            auto next = std::make_shared<ExpansionMove>(*later);
            offered.push_back(next);
            helpers.run([next, labels, &solve] {
                if (!next->take()) return;
                try {
                    solve(*labels, *next);
                    next->state.store(ExpansionMove::Solved, std::memory_order_release);
                } catch (...) { // solved again by the thread that needs it, which then throws
                    next->state.store(ExpansionMove::Failed, std::memory_order_release);
                }
            });
        }
        if (move->take()) {
            solve(*labels, *move);
        } else {
            // Taken by a helper: solve the moves after it meanwhile, and
            // yield the core (to that helper, on a busy machine) when none
            // is left.
            while (!move->done()) {
                const auto waiting = std::find_if(offered.begin(), offered.end(),
                                                  [](const auto& later) { return later->take(); });
                if (waiting == offered.end()) {
                    std::this_thread::yield();
                    continue;
                }
                solve(*labels, **waiting);
                (*waiting)->state.store(ExpansionMove::Solved, std::memory_order_release);
            }
            if (move->state.load(std::memory_order_acquire) == ExpansionMove::Failed) solve(*labels, *move);
        }
        // The move is optimal, so it never raises the energy; accept it only
        // when it lowers it by more than rounding, so that equal labelings
        // cannot alternate.
        if (move->energy < current - 1e-9 * (1.0 + current)) {
            current = move->energy;
            labels = std::make_shared<const std::vector<std::uint32_t>>(std::move(move->segmentOf));
            schedule.lowered();
            for (const auto& stale : offered) stale->drop();
            offered.clear();
        }
    }
    report.expansionCycles = schedule.cycles();
    report.converged = schedule.converged();
    report.maxFlows = schedule.moves();
    return *labels;
}

void requireSizes(std::size_t n, const std::vector<Eigen::Vector3f>& normals,
                  const NeighborGraph& neighbors, const std::vector<std::int32_t>& labels)
{
    const auto mismatch = [n](const char* what, std::size_t count) {
        throw ParameterError("boundary cut: " + std::to_string(count) + " " + what + " for " +
                             std::to_string(n) + " points");
    };
    if (normals.size() != n) mismatch("normals", normals.size());
    if (labels.size() != n) mismatch("labels", labels.size());
    if (neighbors.size() != n) mismatch("neighbour-graph rows", neighbors.size());
}

std::vector<Eigen::Vector3f> unitNormalsOf(const std::vector<Eigen::Vector3f>& normals)
{
    std::vector<Eigen::Vector3f> unit(normals.size());
    for (std::size_t i = 0; i < normals.size(); ++i) {
        const float length = normals[i].norm();
        if (!std::isfinite(length) || length == 0.f) {
            throw InputError("boundary cut: point " + std::to_string(i) +
                             " has a zero or non-finite normal");
        }
        unit[i] = normals[i] / length;
    }
    return unit;
}

/// avg d of Eq. 15: the mean over every edge of the cut's graph as the
/// input graph lists it (each point with its first @a maxDegree neighbours).
double meanDeviationOf(const CutContext& context, const NeighborGraph& listed, std::size_t maxDegree)
{
    const std::size_t n = listed.size();
    // A deterministic reduction: the same split whatever the thread count.
    using Sum = std::pair<double, std::size_t>; // deviations, edges
    const Sum sum = tbb::parallel_deterministic_reduce(
        tbb::blocked_range<std::size_t>(0, n, 4096), Sum{0.0, 0},
        [&](const tbb::blocked_range<std::size_t>& range, Sum partial) {
            for (std::size_t p = range.begin(); p < range.end(); ++p) {
                const std::size_t end = listed.offsets[p] + std::min(listed.degree(p), maxDegree);
                for (std::size_t e = listed.offsets[p]; e < end; ++e) {
                    partial.first += context.deviation(static_cast<std::uint32_t>(p), listed.indices[e]);
                    ++partial.second;
                }
            }
            return partial;
        },
        [](const Sum& a, const Sum& b) { return Sum{a.first + b.first, a.second + b.second}; });
    return sum.second == 0 ? 0.0 : sum.first / static_cast<double>(sum.second);
}

void countAssigned(const std::vector<std::int32_t>& labels, const std::vector<std::uint32_t>& points,
                   BoundaryZone& report)
{
    report.assigned.clear();
    std::vector<std::int32_t> given;
    given.reserve(points.size());
    for (std::uint32_t p : points) given.push_back(labels[p]);
    std::sort(given.begin(), given.end());
    for (std::size_t i = 0; i < given.size();) {
        std::size_t j = i;
        while (j < given.size() && given[j] == given[i]) ++j;
        if (given[i] >= 0) report.assigned.push_back({given[i], j - i});
        i = j;
    }
}

/// Isolated zones under NearestSegment: the label of the input-labeled point
/// closest to any point of the zone.
void assignNearestSegments(const std::vector<Eigen::Vector3f>& positions,
                           const std::vector<std::int32_t>& inputLabels,
                           const std::vector<std::vector<std::uint32_t>>& zonePoints,
                           const std::vector<std::size_t>& isolated,
                           std::vector<std::int32_t>& labels, BoundaryCutStatistics& statistics)
{
    std::vector<Eigen::Vector3f> labeledPositions;
    std::vector<std::int32_t> labeledLabels;
    for (std::size_t i = 0; i < positions.size(); ++i) {
        if (inputLabels[i] < 0) continue;
        labeledPositions.push_back(positions[i]);
        labeledLabels.push_back(inputLabels[i]);
    }
    const NeighborIndex index(labeledPositions);
    tbb::parallel_for(std::size_t(0), isolated.size(), [&](std::size_t i) {
        BoundaryZone& report = statistics.zones[isolated[i]];
        std::vector<std::uint32_t> found;
        std::vector<float> found2;
        float best = std::numeric_limits<float>::infinity();
        std::int32_t label = -1;
        for (std::uint32_t p : zonePoints[isolated[i]]) {
            index.knn(positions[p], 1, found, found2);
            if (found2[0] < best) {
                best = found2[0];
                label = labeledLabels[found[0]];
            }
        }
        for (std::uint32_t p : zonePoints[isolated[i]]) labels[p] = label;
        report.resolution = ZoneResolution::NearestSegment;
        countAssigned(labels, zonePoints[isolated[i]], report);
    });
}

} // namespace

const char* zoneResolutionName(ZoneResolution resolution)
{
    switch (resolution) {
    case ZoneResolution::SingleSegment: return "single-segment";
    case ZoneResolution::MinCut: return "min-cut";
    case ZoneResolution::AlphaExpansion: return "alpha-expansion";
    case ZoneResolution::NewSegment: return "new-segment";
    case ZoneResolution::NearestSegment: return "nearest-segment";
    case ZoneResolution::Unresolved: return "unresolved";
    }
    return "unknown";
}

BoundaryCutResult completeLabelsByMinCut(const std::vector<Eigen::Vector3f>& positions,
                                         const std::vector<Eigen::Vector3f>& normals,
                                         const NeighborGraph& neighbors,
                                         const std::vector<std::int32_t>& labels,
                                         const BoundaryCutOptions& options,
                                         Interrupter* interrupter)
{
    ScopedOperation operation(interrupter, "boundary cut");
    const std::size_t n = positions.size();
    requireSizes(n, normals, neighbors, labels);
    if (options.maxExpansionCycles < 1) {
        throw ParameterError("boundary cut: maxExpansionCycles must be >= 1, got " +
                             std::to_string(options.maxExpansionCycles));
    }
    std::int32_t largestLabel = -1;
    std::vector<char> unlabeled(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
        if (labels[i] < -1) {
            throw InputError("boundary cut: point " + std::to_string(i) + " has label " +
                             std::to_string(labels[i]) + " (labels are -1 or >= 0)");
        }
        largestLabel = std::max(largestLabel, labels[i]);
        unlabeled[i] = labels[i] < 0;
    }

    // Only the zones' points need their (symmetric) neighbourhoods, rim
    // included; the rest of the cloud costs no memory here.
    const std::size_t maxDegree =
        options.neighbors == 0 ? std::numeric_limits<std::size_t>::max() : options.neighbors;
    const NeighborGraph graph = detail::symmetricRows(neighbors, unlabeled, maxDegree);
    CutContext context(graph, labels, unitNormalsOf(normals));
    context.meanDeviation = meanDeviationOf(context, neighbors, maxDegree);

    BoundaryCutResult result;
    result.labels = labels;
    BoundaryCutStatistics& statistics = result.statistics;
    statistics.meanNormalDeviation = context.meanDeviation;
    statistics.unlabeledBefore = static_cast<std::size_t>(std::count(unlabeled.begin(), unlabeled.end(), 1));

    detail::Components components = detail::findComponents(graph, unlabeled);
    const std::size_t zoneCount = components.points.size();
    context.localIndex.assign(n, 0);
    statistics.zones.resize(zoneCount);
    for (std::size_t z = 0; z < zoneCount; ++z) {
        const auto& points = components.points[z];
        for (std::uint32_t local = 0; local < points.size(); ++local) context.localIndex[points[local]] = local;
        statistics.zones[z].firstPoint = points.front();
        statistics.zones[z].pointCount = points.size();
    }

    // Largest zones first, so that one big zone does not start last.
    std::vector<std::size_t> order(zoneCount);
    std::iota(order.begin(), order.end(), std::size_t(0));
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        return components.points[a].size() > components.points[b].size();
    });
    std::atomic<std::size_t> pointsDone{0};
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, zoneCount, 1),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
            const std::size_t z = order[i];
            checkInterrupt(interrupter, static_cast<int>(100 * pointsDone.load() /
                                                         std::max<std::size_t>(1, statistics.unlabeledBefore)));
            BoundaryZone& report = statistics.zones[z];
            const Zone zone = buildZone(context, components.points[z]);
            report.touchingSegments = zone.segments;
            if (options.keepUnlabeled || zone.segments.empty()) continue;

            std::vector<std::uint32_t> segmentOf;
            if (zone.segments.size() == 1) {
                report.resolution = ZoneResolution::SingleSegment;
                segmentOf.assign(zone.size(), 0);
            } else if (zone.segments.size() == 2) {
                report.resolution = ZoneResolution::MinCut;
                segmentOf = cutTwoSegments(zone);
                report.maxFlows = 1;
            } else {
                report.resolution = ZoneResolution::AlphaExpansion;
                segmentOf = expandSegments(context, zone, options.maxExpansionCycles, report, interrupter);
            }
            report.cutCost = zone.energy(segmentOf);
            for (std::uint32_t p = 0; p < zone.size(); ++p) {
                result.labels[zone.points[p]] = zone.segments[segmentOf[p]];
            }
            countAssigned(result.labels, zone.points, report);
            pointsDone += zone.size();
        }
    });

    std::vector<std::size_t> isolated;
    for (std::size_t z = 0; z < zoneCount; ++z) {
        if (statistics.zones[z].touchingSegments.empty()) isolated.push_back(z);
    }
    if (!options.keepUnlabeled && !isolated.empty() &&
        options.isolatedZones != IsolatedZonePolicy::KeepUnlabeled) {
        if (options.isolatedZones == IsolatedZonePolicy::NearestSegment && largestLabel >= 0) {
            assignNearestSegments(positions, labels, components.points, isolated, result.labels, statistics);
        } else {
            std::int32_t next = largestLabel + 1;
            for (std::size_t z : isolated) {
                for (std::uint32_t p : components.points[z]) result.labels[p] = next;
                statistics.zones[z].resolution = ZoneResolution::NewSegment;
                countAssigned(result.labels, components.points[z], statistics.zones[z]);
                ++next;
                ++statistics.newSegments;
            }
        }
    }

    for (const BoundaryZone& zone : statistics.zones) {
        const std::size_t touching = zone.touchingSegments.size();
        if (statistics.zonesByTouchingCount.size() <= touching) statistics.zonesByTouchingCount.resize(touching + 1, 0);
        ++statistics.zonesByTouchingCount[touching];
        statistics.totalCutCost += zone.cutCost;
    }
    statistics.unlabeledAfter = static_cast<std::size_t>(
        std::count(result.labels.begin(), result.labels.end(), -1));
    return result;
}

} // namespace vdbseg
