// bench_geometry: speed, memory and accuracy of the differential-geometry
// stage (SurfaceGeometry.h) on generated shapes and on a real scan, and of
// CGAL's and PCL's estimators on the same points when they were found.
// Prints figures (Markdown tables); asserts nothing. docs/geometry.md quotes
// its output and gives the commands.
//
// Every measurement runs in this process under its own thread limit, with
// the peak resident size reset first (BenchSupport.h, runWithThreads()).
#include "BenchSupport.h"
#include "CurvatureTruth.h"
#include "GeometryPeers.h"

#include <vdbseg/ReadPointCloud.h>
#include <vdbseg/Shapes.h>
#include <vdbseg/SurfaceGeometry.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using namespace vdbseg;
using namespace vdbseg::bench;

struct Arguments
{
    std::vector<std::size_t> sizes{50'000, 1'000'000, 5'000'000};
    std::vector<int> threads{1, 2};
    std::string shape = "torus";
    double noise = 0.0;
    std::size_t k = GeometryOptions{}.neighborhoods.k;
    float smooth = GeometryOptions{}.smoothing.sigma;
    std::string method = "fit";
    bool fixedK = false;
    bool subStages = true;
    bool peers = true;
    std::size_t peerK = 30;
    std::size_t peerMaxPoints = 1'000'000;
    std::string scan; ///< empty: ../shared/data/bun_zipper.ply when present
    int repeats = 3;
    bool fittedNormals = true;
    float support = SmoothingOptions{}.support;
    bool search = false;
};

/// "name 1.234 s; ": how a row lists the times of its parts.
std::string lapText(const std::string& name, double seconds)
{
    char text[160];
    std::snprintf(text, sizeof text, "%s %.3f s; ", name.c_str(), seconds);
    return text;
}

/// Records the wall time of every operation an Interrupter is told about.
class StageClock : public Interrupter
{
public:
    void start(const char* name) override { mOpen.push_back({name ? name : "", Clock::now()}); }
    void end() override
    {
        const auto [name, begin] = mOpen.back();
        mOpen.pop_back();
        mDone.push_back({std::string(2 * mOpen.size(), ' ') + name, secondsSince(begin)});
    }
    bool wasInterrupted(int = -1) override { return false; }

    std::string report() const
    {
        std::string text;
        for (const auto& [name, seconds] : mDone) text += lapText(name, seconds);
        return text;
    }

private:
    std::vector<std::pair<std::string, Clock::time_point>> mOpen;
    std::vector<std::pair<std::string, double>> mDone;
};

GeometryOptions geometryOptions(const Arguments& args)
{
    GeometryOptions options;
    options.neighborhoods.k = args.k;
    options.neighborhoods.adaptive = !args.fixedK;
    options.curvature.method = parseCurvatureMethod(args.method);
    options.smooth = args.smooth > 0.f;
    if (options.smooth) options.smoothing.sigma = args.smooth;
    options.smoothing.support = args.support;
    options.fittedNormals = args.fittedNormals;
    return options;
}

PointCloud generate(const Arguments& args, std::size_t points)
{
    ShapeOptions shape;
    shape.pointCount = points;
    shape.noise = args.noise;
    return generateShape(args.shape, shape);
}

[[maybe_unused]] std::vector<Eigen::Vector3f> trueNormals(const PointCloud& cloud)
{
    const auto& nx = test::truthAttribute(cloud, "nx_true");
    const auto& ny = test::truthAttribute(cloud, "ny_true");
    const auto& nz = test::truthAttribute(cloud, "nz_true");
    std::vector<Eigen::Vector3f> normals(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) normals[i] = {nx[i], ny[i], nz[i]};
    return normals;
}

std::string errorText(const test::CurvatureErrors& e)
{
    char text[200];
    std::snprintf(text, sizeof text, "H %.2f%%, K %.2f%%, k1 %.2f%%, normal %.2f deg",
                  100 * e.relativeMean, 100 * e.relativeGaussian, 100 * e.relativeK1,
                  e.normalAngleDegrees);
    return text;
}

std::string row(const std::string& data, std::size_t points, int threads, const std::string& what,
                double seconds, double peakMegabytes, const std::string& accuracy)
{
    char text[1024];
    std::snprintf(text, sizeof text, "| %s | %zu | %d | %s | %.3f | %.0f | %s | %s |\n", data.c_str(),
                  points, threads, what.c_str(), seconds, double(points) / seconds / 1e3,
                  peakMegabytes > 0.0 ? std::to_string(int(peakMegabytes + 0.5)).c_str() : "-",
                  accuracy.c_str());
    return text;
}

Measurement benchWholeStage(const Arguments& args, const std::string& data, const PointCloud& cloud,
                            int threads, bool withTruth)
{
    const double before = statusMegabytes("VmRSS");
    resetPeakMemory();
    StageClock clock;
    const auto start = Clock::now();
    const SurfaceGeometry geometry = estimateSurfaceGeometry(cloud, geometryOptions(args), &clock);
    const double seconds = secondsSince(start);
    const double peak = peakMegabytes() - before;
    std::string accuracy = "-";
    if (withTruth) {
        accuracy = errorText(test::compareWithTruth(cloud, geometry.normals.normals,
                                                    geometry.curvatures.k1, geometry.curvatures.k2,
                                                    geometry.curvatures.degenerate));
    }
    return {seconds, row(data, cloud.size(), threads, "whole stage", seconds, peak, accuracy) +
                         "|  |  |  | stages: " + clock.report() + " |  |  |  |  |\n"};
}

/// Each sub-stage called alone on spatially sorted points, as the whole
/// stage calls them when it keeps the neighbour graph.
Measurement benchSubStages(const Arguments& args, const std::string& data, const PointCloud& cloud,
                           int threads)
{
    const GeometryOptions options = geometryOptions(args);
    std::vector<std::pair<std::string, double>> times;
    auto start = Clock::now();
    const auto lap = [&](const char* name) {
        times.push_back({name, secondsSince(start)});
        start = Clock::now();
    };
    const std::vector<std::uint32_t> order = computeSpatialOrder(cloud.positions);
    std::vector<Eigen::Vector3f> positions(order.size());
    for (std::size_t j = 0; j < order.size(); ++j) positions[j] = cloud.positions[order[j]];
    lap("spatial sort");
    const NeighborIndex index(positions);
    lap("tree");
    const Neighborhoods neighborhoods =
        computeNeighborhoods(index, positions, options.neighborhoods);
    lap("neighbours");
    NormalField normals = estimatePcaNormals(positions, neighborhoods.graph, options.normals);
    lap("PCA normals");
    orientNormals(positions, neighborhoods.graph, normals, {}, options.normals);
    lap("orientation");
    CurvatureOptions curvatureOptions = options.curvature;
    curvatureOptions.principalDirections = true;
    const PrincipalCurvatures curvatures = estimatePrincipalCurvatures(
        positions, normals.normals, neighborhoods.graph, normals.degenerate, curvatureOptions);
    lap("curvature");
    if (options.smooth) {
        SmoothingOptions smoothing = options.smoothing;
        smoothing.meanSpacing = meanNearestNeighborDistance(neighborhoods.graph);
        smoothPrincipalCurvatures(positions, normals.normals, curvatures, smoothing);
        lap("smoothing");
    }
    std::string laps;
    double total = 0.0;
    for (const auto& [name, seconds] : times) {
        laps += lapText(name, seconds);
        total += seconds;
    }
    return {total, row(data, cloud.size(), threads, "sub-stages alone: " + laps, total, 0.0, "-")};
}

/// The neighbour searches the stage chose between, on every point of a
/// cloud in random order: nanoflann's k nearest in input order and in
/// spatial order, nanoflann's radius query sorted and unsorted, and the cell
/// grid of forEachRadiusNeighborhood().
Measurement benchSearch(const Arguments& args, const PointCloud& generated, int threads)
{
    // The generator's order is already random; shuffle anyway, so that the
    // figures do not depend on it.
    std::vector<Eigen::Vector3f> shuffled = generated.positions;
    std::mt19937 random(1);
    std::shuffle(shuffled.begin(), shuffled.end(), random);
    const std::size_t n = shuffled.size();
    std::string laps;
    double total = 0.0;
    const auto time = [&](const char* name, const std::function<void()>& work) {
        const auto start = Clock::now();
        work();
        const double seconds = secondsSince(start);
        total += seconds;
        laps += lapText(name, seconds);
    };
    const NeighborIndex inputIndex(shuffled);
    time("kNN, input order", [&] { computeKNearestGraph(inputIndex, shuffled, args.k); });
    const std::vector<std::uint32_t> order = computeSpatialOrder(shuffled);
    std::vector<Eigen::Vector3f> sorted(n);
    for (std::size_t j = 0; j < n; ++j) sorted[j] = shuffled[order[j]];
    const NeighborIndex sortedIndex(sorted);
    time("kNN, spatial order", [&] { computeKNearestGraph(sortedIndex, sorted, args.k); });
    const float radius = estimateNeighborhoodRadius(sortedIndex, sorted, args.k);
    std::atomic<std::size_t> found{0};
    const auto everyPoint = [&](bool sortedQuery) {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                          [&](const tbb::blocked_range<std::size_t>& range) {
            std::vector<std::uint32_t> indices;
            std::vector<float> squared;
            std::size_t count = 0;
            for (std::size_t i = range.begin(); i < range.end(); ++i) {
                if (sortedQuery) {
                    sortedIndex.radius(sorted[i], radius, indices, squared);
                } else {
                    sortedIndex.radiusUnordered(sorted[i], radius, indices, squared);
                }
                count += indices.size();
            }
            found += count;
        });
    };
    time("nanoflann radius, sorted", [&] { everyPoint(true); });
    time("nanoflann radius, unsorted", [&] { everyPoint(false); });
    time("cell grid", [&] {
        forEachRadiusNeighborhood(sorted, radius, [&](std::size_t, const std::uint32_t*,
                                                      const float*, std::size_t count) {
            found.fetch_add(count, std::memory_order_relaxed);
        });
    });
    char what[64];
    std::snprintf(what, sizeof what, " (%.1f per radius query)", double(found.load()) / double(3 * n));
    return {total, row(args.shape, n, threads, "searches, all points: " + laps + what, total, 0.0, "-")};
}

[[maybe_unused]] Measurement benchPeer(const std::string& data, const std::string& name, const PointCloud& cloud,
               int threads, const bench::PeerEstimate& estimate)
{
    std::string accuracy;
    if (estimate.unsignedCurvatures) {
        // PCL's pc1 is the variance of the neighbours' normals projected on
        // the tangent plane: about (k r)^2 / 4, not a curvature. Compared
        // after its best scale: s sqrt(pc1) against |k1_true| (the larger
        // magnitude on the torus), s the median ratio.
        const auto& k1True = test::truthAttribute(cloud, "k1_true");
        std::vector<double> ratios;
        for (std::size_t i = 0; i < cloud.size(); ++i) {
            if (estimate.k1[i] > 0.f) ratios.push_back(std::abs(k1True[i]) / std::sqrt(double(estimate.k1[i])));
        }
        const double scale = test::medianOf(ratios);
        std::vector<double> errors;
        for (std::size_t i = 0; i < cloud.size(); ++i) {
            if (k1True[i] != 0.f) {
                errors.push_back(std::abs(scale * std::sqrt(std::max(0.0, double(estimate.k1[i]))) -
                                          std::abs(double(k1True[i]))) /
                                 std::abs(double(k1True[i])));
            }
        }
        char text[160];
        std::snprintf(text, sizeof text, "|k1| %.1f%% (from sqrt(pc1) at its best scale; unsigned)",
                      100 * test::medianOf(errors));
        accuracy = text;
    } else {
        accuracy = errorText(test::compareWithTruth(cloud, estimate.normals, estimate.k1,
                                                    estimate.k2, {}));
    }
    const auto part = [](const char* label, double seconds) {
        char text[64];
        std::snprintf(text, sizeof text, "%s %.3f s", label, seconds);
        return seconds > 0.0 ? std::string(text) : std::string(label) + " -";
    };
    const std::string what = name + " (" + part("neighbours", estimate.neighborSeconds) + ", " +
                             part("normals", estimate.normalSeconds) + ", " +
                             part("curvature", estimate.curvatureSeconds) + ")";
    return {estimate.totalSeconds,
            row(data, cloud.size(), threads, what, estimate.totalSeconds, 0.0, accuracy)};
}

std::vector<std::size_t> parseSizes(const std::string& text)
{
    std::vector<std::size_t> values;
    std::stringstream stream(text);
    std::string item;
    while (std::getline(stream, item, ',')) values.push_back(std::stoull(item));
    return values;
}

void printUsage()
{
    std::printf(
        "bench_geometry [--points N,N,...] [--threads T,T,...] [--shape NAME] [--noise F]\n"
        "               [--k K] [--fixed-k] [--smooth SIGMA] [--method fit|paper]\n"
        "               [--no-sub-stages] [--no-peers] [--peer-k K] [--peer-max-points N]\n"
        "               [--support S] [--no-fitted-normals] [--search] [--scan FILE] [--repeat R]\n"
        "Defaults: --points 50000,1000000,5000000 --threads 1,2 --shape torus --noise 0,\n"
        "the library's default k and smoothing, CGAL/PCL (when built) at k 30 up to 1M points,\n"
        "the scan ../shared/data/bun_zipper.ply when present, the fastest of 3 runs (each with\n"
        "its own thread limit) for the stage's own timings. --search also times the neighbour searches\n"
        "the stage chose between.\n");
}

Arguments parseArguments(int argc, char** argv)
{
    Arguments args;
    for (int i = 1; i < argc; ++i) {
        const std::string option = argv[i];
        const auto value = [&]() -> std::string {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "bench_geometry: %s needs a value\n", option.c_str());
                std::exit(2);
            }
            return argv[++i];
        };
        if (option == "--points") args.sizes = parseSizes(value());
        else if (option == "--threads") {
            args.threads.clear();
            for (std::size_t t : parseSizes(value())) args.threads.push_back(int(t));
        }
        else if (option == "--shape") args.shape = value();
        else if (option == "--noise") args.noise = std::stod(value());
        else if (option == "--k") args.k = std::stoull(value());
        else if (option == "--fixed-k") args.fixedK = true;
        else if (option == "--smooth") args.smooth = std::stof(value());
        else if (option == "--method") args.method = value();
        else if (option == "--no-sub-stages") args.subStages = false;
        else if (option == "--no-peers") args.peers = false;
        else if (option == "--peer-k") args.peerK = std::stoull(value());
        else if (option == "--peer-max-points") args.peerMaxPoints = std::stoull(value());
        else if (option == "--scan") args.scan = value();
        else if (option == "--repeat") args.repeats = std::max(1, std::stoi(value()));
        else if (option == "--support") args.support = std::stof(value());
        else if (option == "--no-fitted-normals") args.fittedNormals = false;
        else if (option == "--search") args.search = true;
        else if (option == "--help" || option == "-h") {
            printUsage();
            std::exit(0);
        } else {
            std::fprintf(stderr, "bench_geometry: unknown option %s (see --help)\n", option.c_str());
            std::exit(2);
        }
    }
    if (args.scan.empty()) {
        const std::string candidate = std::string(VDBSEG_SHARED_DATA_DIR) + "/bun_zipper.ply";
        if (std::ifstream(candidate)) args.scan = candidate;
    }
    return args;
}

} // namespace

int main(int argc, char** argv)
{
    const Arguments args = parseArguments(argc, argv);
    std::printf("bench_geometry: shape %s, noise %g, k %zu (%s), method %s, smoothing %g mean "
                "spacings (support %g sigma), %s normals; peers at k %zu; fastest of %d\n\n",
                args.shape.c_str(), args.noise, args.k, args.fixedK ? "fixed" : "adaptive",
                args.method.c_str(), double(args.smooth), double(args.support),
                args.fittedNormals ? "fitted" : "PCA", args.peerK, args.repeats);
    std::printf("| data | points | threads | what | seconds | k points/s | peak MB | median "
                "error vs truth |\n|---|---|---|---|---|---|---|---|\n");
    int maxThreads = 1;
    for (int t : args.threads) maxThreads = std::max(maxThreads, t);

    for (std::size_t points : args.sizes) {
        for (int threads : args.threads) {
            printFastest(args.repeats, threads, [&] {
                return benchWholeStage(args, args.shape, generate(args, points), threads, true);
            });
            if (args.subStages) {
                printFastest(args.repeats, threads, [&] {
                    return benchSubStages(args, args.shape, generate(args, points), threads);
                });
            }
            if (args.search) {
                printFastest(args.repeats, threads,
                             [&] { return benchSearch(args, generate(args, points), threads); });
            }
        }
        if (!args.peers || points > args.peerMaxPoints) continue;
#ifdef VDBSEG_BENCH_WITH_CGAL
        printFastest(1, maxThreads, [&] {
            const PointCloud cloud = generate(args, points);
            return benchPeer(args.shape, "CGAL jet fitting", cloud, maxThreads,
                             bench::runCgalJetFitting(cloud.positions, trueNormals(cloud), args.peerK));
        });
#endif
#ifdef VDBSEG_BENCH_WITH_PCL
        printFastest(1, maxThreads, [&] {
            const PointCloud cloud = generate(args, points);
            return benchPeer(args.shape, "PCL NormalEstimationOMP + PrincipalCurvaturesEstimation",
                             cloud, maxThreads,
                             bench::runPclCurvatures(cloud.positions, trueNormals(cloud), args.peerK,
                                                     maxThreads));
        });
#endif
    }

    if (!args.scan.empty()) {
        for (int threads : args.threads) {
            printFastest(args.repeats, threads, [&] {
                return benchWholeStage(args, args.scan, readPointCloud(args.scan), threads, false);
            });
        }
    }
    return 0;
}
