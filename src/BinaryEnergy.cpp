#include "BinaryEnergy.h"

#include <vdbseg/Error.h>

#include <boost/graph/boykov_kolmogorov_max_flow.hpp>
#include <boost/graph/compressed_sparse_row_graph.hpp>

#include <algorithm>
#include <limits>
#include <string>
#include <utility>

namespace vdbseg::detail {

namespace bg = boost;
using Index = std::uint32_t;
using EdgeDescriptor = bg::detail::csr_edge_descriptor<Index, Index>;

struct BinaryEnergy::FlowGraph
{
    struct VertexProperties
    {
        bg::default_color_type color;
        long distance;
        EdgeDescriptor predecessor;
    };
    struct EdgeProperties
    {
        double capacity;
        double residual;
        EdgeDescriptor reverse;
    };
    // Boost's compressed-sparse-row graph, built in place: an adjacency_list
    // would allocate every edge's properties on the heap, which costs more
    // memory and time than the max-flow's own data (docs/boundary-cut.md).
    using Graph = bg::compressed_sparse_row_graph<bg::directedS, VertexProperties, EdgeProperties,
                                                  bg::no_property, Index, Index>;

    /// Arcs in the order they are listed, two per edge (an arc and its
    /// reverse): for variable p, 4p is source -> p and 4p + 2 is p -> sink;
    /// for pair i, 4n + 2i is p -> q.
    Graph graph;
    std::vector<Index> slotOf; ///< listed arc -> its edge index in the graph
    Index source = 0, sink = 0;

    FlowGraph(std::size_t n, const std::vector<Pair>& pairs)
    {
        const std::size_t arcCount = 4 * n + 2 * pairs.size();
        if (n + 2 > std::numeric_limits<Index>::max() || arcCount > std::numeric_limits<Index>::max()) {
            throw ParameterError("boundary cut: a zone is too large for one max-flow (" +
                                 std::to_string(arcCount) + " edges)");
        }
        source = static_cast<Index>(n);
        sink = static_cast<Index>(n + 1);
        // Until the graph is built, an arc's `reverse` holds its own listed
        // index, to find it again after the graph sorted the arcs.
        std::vector<Index> sources, targets;
        std::vector<EdgeProperties> properties;
        sources.reserve(arcCount);
        targets.reserve(arcCount);
        properties.reserve(arcCount);
        const auto addEdgePair = [&](Index u, Index v) {
            const auto arc = static_cast<Index>(sources.size());
            sources.insert(sources.end(), {u, v});
            targets.insert(targets.end(), {v, u});
            properties.push_back({0.0, 0.0, EdgeDescriptor(0, arc)});
            properties.push_back({0.0, 0.0, EdgeDescriptor(0, arc + 1)});
        };
        for (Index p = 0; p < n; ++p) {
            addEdgePair(source, p);
            addEdgePair(p, sink);
        }
        for (const Pair& pair : pairs) addEdgePair(pair.p, pair.q);
        graph = Graph(bg::construct_inplace_from_sources_and_targets, sources, targets, properties,
                      static_cast<Index>(n + 2));
        slotOf.resize(arcCount);
        for (Index v = 0; v < n + 2; ++v) {
            for (auto [edge, end] = bg::out_edges(v, graph); edge != end; ++edge) {
                slotOf[graph[*edge].reverse.idx] = edge->idx;
            }
        }
        for (Index v = 0; v < n + 2; ++v) {
            for (auto [edge, end] = bg::out_edges(v, graph); edge != end; ++edge) {
                const Index partner = graph[*edge].reverse.idx ^ 1u;
                graph[*edge].reverse = EdgeDescriptor(bg::target(*edge, graph), slotOf[partner]);
            }
        }
    }

    double& capacity(std::size_t listedArc) { return graph[EdgeDescriptor(0, slotOf[listedArc])].capacity; }
};

BinaryEnergy::BinaryEnergy(std::size_t variables, std::vector<Pair> pairs)
    : mCost0(variables, 0.0), mCost1(variables, 0.0), mPairs(std::move(pairs)),
      mPairWeight(mPairs.size(), 0.0), mValue(variables, 0),
      mGraph(std::make_unique<FlowGraph>(variables, mPairs))
{
}

BinaryEnergy::~BinaryEnergy() = default;

void BinaryEnergy::addUnary(std::uint32_t p, double cost0, double cost1)
{
    mCost0[p] += cost0;
    mCost1[p] += cost1;
}

void BinaryEnergy::addPairwise(std::size_t pair, double e00, double e01, double e10, double e11)
{
    // V = e00 + a x_p + b x_q + lambda (1 - x_p) x_q + mu x_p (1 - x_q) with
    // lambda + mu = e01 + e10 - e00 - e11, split evenly so that a symmetric
    // term gives a symmetric pair of edges and no unary part.
    const auto [p, q] = mPairs[pair];
    const double both = std::max(0.0, e01 + e10 - e00 - e11);
    const double half = 0.5 * both;
    mConstant += e00;
    mCost1[p] += e10 - e00 - half;
    mCost1[q] += e01 - e00 - half;
    mPairWeight[pair] += half;
}

double BinaryEnergy::minimize()
{
    // The terms are cleared however the max-flow ends: an energy lent again
    // after an exception must start from nothing (LendingPool).
    struct ClearTerms
    {
        BinaryEnergy& energy;
        ~ClearTerms()
        {
            std::fill(energy.mCost0.begin(), energy.mCost0.end(), 0.0);
            std::fill(energy.mCost1.begin(), energy.mCost1.end(), 0.0);
            std::fill(energy.mPairWeight.begin(), energy.mPairWeight.end(), 0.0);
            energy.mConstant = 0.0;
        }
    } clearTerms{*this};
    FlowGraph& flow = *mGraph;
    const std::size_t n = mCost0.size();
    double constant = mConstant;
    for (std::size_t p = 0; p < n; ++p) {
        constant += std::min(mCost0[p], mCost1[p]);
        const double excess = mCost1[p] - mCost0[p];
        // Cutting source->p puts p on the sink side (x_p = 1), and so on.
        flow.capacity(4 * p) = std::max(excess, 0.0);
        flow.capacity(4 * p + 2) = std::max(-excess, 0.0);
    }
    for (std::size_t i = 0; i < mPairWeight.size(); ++i) {
        flow.capacity(4 * n + 2 * i) = mPairWeight[i];
        flow.capacity(4 * n + 2 * i + 1) = mPairWeight[i];
    }
    using Properties = FlowGraph::EdgeProperties;
    using VertexProperties = FlowGraph::VertexProperties;
    auto& graph = flow.graph;
    const double maxFlow = bg::boykov_kolmogorov_max_flow(
        graph, bg::get(&Properties::capacity, graph), bg::get(&Properties::residual, graph),
        bg::get(&Properties::reverse, graph), bg::get(&VertexProperties::predecessor, graph),
        bg::get(&VertexProperties::color, graph), bg::get(&VertexProperties::distance, graph),
        bg::get(bg::vertex_index, graph), flow.source, flow.sink);
    for (std::size_t p = 0; p < n; ++p) {
        mValue[p] = graph[static_cast<Index>(p)].color == bg::black_color ? 0 : 1;
    }
    return constant + maxFlow;
}

} // namespace vdbseg::detail
