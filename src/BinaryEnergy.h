/// @file BinaryEnergy.h
/// @brief Internal: an energy over binary variables minimized exactly by one
///        s-t minimum cut (Boost.Graph's Boykov-Kolmogorov max-flow); the
///        building block of the boundary cut and its alpha-expansion.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace vdbseg::detail {

/// @brief E(x) = constant + sum_p U_p(x_p) + sum_(p,q) V_pq(x_p, x_q) over
///        x_p in {0, 1}, with every V_pq submodular (Kolmogorov & Zabih 2004).
///        x_p = 0 is the source side of the cut.
///
/// The pairs (p, q) that may carry a term are fixed when it is made, so that
/// the flow graph is built once: the moves of an alpha-expansion differ in
/// their terms only, and each minimize() just sets the graph's capacities.
class BinaryEnergy
{
public:
    /// Two variables a pairwise term may join (p != q).
    struct Pair
    {
        std::uint32_t p, q;
    };

    /// @param variables  number of variables x_0 .. x_(variables - 1)
    /// @param pairs      the pairs addPairwise() may name, by their index here
    BinaryEnergy(std::size_t variables, std::vector<Pair> pairs);
    ~BinaryEnergy();
    BinaryEnergy(const BinaryEnergy&) = delete;
    BinaryEnergy& operator=(const BinaryEnergy&) = delete;

    /// @brief Adds @a cost0 to U_p(0) and @a cost1 to U_p(1).
    void addUnary(std::uint32_t p, double cost0, double cost1);

    /// @brief Adds V(x_p, x_q) of pairs[@a pair] given by its four values;
    ///        requires e01 + e10 >= e00 + e11 (submodular), which every Potts
    ///        term is.
    void addPairwise(std::size_t pair, double e00, double e01, double e10, double e11);

    /// @brief Minimizes E by one max-flow, then clears every term, so that
    ///        the next energy on the same pairs can be added and minimized.
    /// @return the minimum energy; value() then gives the minimizer
    double minimize();

    /// @brief x_p after minimize().
    int value(std::uint32_t p) const { return mValue[p]; }

private:
    struct FlowGraph;
    std::vector<double> mCost0, mCost1;
    std::vector<Pair> mPairs;
    std::vector<double> mPairWeight; ///< per pair: the capacity of its n-link, each way
    double mConstant = 0.0;
    std::vector<char> mValue;
    std::unique_ptr<FlowGraph> mGraph;
};

} // namespace vdbseg::detail
