// Helpers the benchmark programs share: wall clocks, peak memory of a stage
// and running each measurement under its own thread limit.
#pragma once

#include <tbb/global_control.h>

#include <malloc.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <functional>
#include <string>


namespace vdbseg::bench {

using Clock = std::chrono::steady_clock;

inline double secondsSince(Clock::time_point start)
{
    return std::chrono::duration<double>(Clock::now() - start).count();
}

/// A value of /proc/self/status in MB (e.g. "VmRSS", "VmHWM").
inline double statusMegabytes(const char* key)
{
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line)) {
        if (line.rfind(key, 0) == 0) return std::atof(line.c_str() + std::strlen(key) + 1) / 1024.0;
    }
    return 0.0;
}

/// The peak resident size of this process in MB (VmHWM), since it started
/// or since the last resetPeakMemory().
inline double peakMegabytes() { return statusMegabytes("VmHWM"); }

/// Resets the peak resident size (VmHWM), so that the next peak is the
/// stage's own and not that of the data preparation before it. The reset
/// sets the peak to the current resident size, so the heap that malloc
/// kept from earlier runs of this process is handed back first: the bunny
/// after two 1M runs read 669 MB without that and 102 MB with it. What stays
/// mapped still counts (the 1M run on 2 threads reads 1059 MB after the one
/// on 1 thread, 967 MB alone), so run_suite.sh gives each generated size and
/// thread count a process of its own (docs/benchmarks.md has the commands).
inline void resetPeakMemory()
{
    malloc_trim(0);
    std::ofstream clear("/proc/self/clear_refs");
    clear << "5";
}

/// Runs @a body with at most @a threads TBB threads, in this process, with
/// the peak resident size reset first (resetPeakMemory()). Not in a forked
/// child: TBB's worker threads do not survive fork(), so a child of a
/// process that had used TBB ran every case on one thread whatever the
/// limit. An exception prints one line and fails only that run.
inline bool runWithThreads(int threads, const std::function<void()>& body)
{
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                    static_cast<std::size_t>(threads));
    resetPeakMemory();
    try {
        body();
        std::fflush(stdout);
        return true;
    } catch (const std::exception& e) {
        std::printf("error: %s\n", e.what());
        std::fflush(stdout);
        return false;
    }
}

/// What a measurement prints, and the time it is ranked by.
struct Measurement
{
    double seconds = 0.0;
    std::string rows;
};

/// Runs @a body as runWithThreads() does and returns what it measured. A
/// failure is reported as a row and ranks last.
inline Measurement measureWithThreads(int threads, const std::function<Measurement()>& body)
{
    Measurement result;
    runWithThreads(threads, [&] {
        try {
            result = body();
        } catch (const std::exception& e) {
            result = {1e30, std::string("| error: ") + e.what() + " |\n"};
        }
    });
    return result;
}

/// Prints the rows of the fastest of @a repeats measurements: the machine
/// is shared, and interference only ever slows a run down.
inline void printFastest(int repeats, int threads, const std::function<Measurement()>& body)
{
    Measurement best{1e300, ""};
    for (int r = 0; r < repeats; ++r) {
        Measurement m = measureWithThreads(threads, body);
        if (m.seconds < best.seconds) best = std::move(m);
    }
    std::fputs(best.rows.c_str(), stdout);
    std::fflush(stdout);
}

} // namespace vdbseg::bench
