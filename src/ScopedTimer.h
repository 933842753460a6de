/// @file ScopedTimer.h
/// @brief Internal: adds the wall-clock seconds of a scope to a total.
#pragma once

#include <chrono>

namespace vdbseg::detail {

/// @brief Adds the seconds from its construction to its destruction to
///        @a total (every return path, exceptions included).
class ScopedTimer
{
public:
    explicit ScopedTimer(double& total) : mTotal(total), mBegin(Clock::now()) {}
    ~ScopedTimer() { mTotal += std::chrono::duration<double>(Clock::now() - mBegin).count(); }
    ScopedTimer(const ScopedTimer&) = delete;
    ScopedTimer& operator=(const ScopedTimer&) = delete;

private:
    using Clock = std::chrono::steady_clock;
    double& mTotal;
    Clock::time_point mBegin;
};

} // namespace vdbseg::detail
