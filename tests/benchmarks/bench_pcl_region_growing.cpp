// bench_pcl_region_growing: PCL's region-growing segmentation on the points
// the vdbseg benchmarks use (the same generated shapes, noise levels and
// sampling seed as bench_quality and bench_segmentation, and the scans of
// ../shared/data), scored with vdbseg's own measures. Built only when CMake
// finds PCL; `make bench` runs it when it is built. Prints a Markdown table
// (and JSON lines with --json); asserts nothing.
//
// The method is the one of PCL's region-growing tutorial: NormalEstimationOMP
// on the k = 30 nearest neighbours, then pcl::RegionGrowing with k = 30,
// clusters of 50 to 1e6 points, smoothness threshold 3 degrees, curvature
// threshold 1.0; and a small sweep of the two thresholds around it
// (docs/benchmarks.md). Points in no cluster (clusters outside the size
// limits, points no region reached) are unlabeled, which vdbseg's measures
// count as one segment per point (SegmentationMetrics.h).
#include "BenchArguments.h"
#include "BenchInputs.h"
#include "BenchSupport.h"

#include <vdbseg/ReadPointCloud.h>
#include <vdbseg/SegmentationMetrics.h>
#include <vdbseg/Shapes.h>

#include <pcl/features/normal_3d_omp.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/region_growing.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace {

using namespace vdbseg;
using namespace vdbseg::bench;

/// The parameters of one region-growing run.
struct Parameters
{
    double smoothnessDegrees = 3.0;
    double curvatureThreshold = 1.0;
};

/// The tutorial's values (pcl/doc/tutorials/content/region_growing_segmentation.rst).
constexpr int kNeighbours = 30;
constexpr int kMinClusterSize = 50;
constexpr int kMaxClusterSize = 1'000'000;
constexpr Parameters kTutorial{3.0, 1.0};

struct Arguments
{
    std::vector<std::string> shapes{"cube", "cylinder", "dumbbell", "bracket", "creature"};
    std::vector<std::string> noises{"0", "0.0005", "0.002"};
    std::size_t points = 50'000;      ///< quality clouds, as bench_quality
    std::uint64_t sampleSeed = 1;
    std::vector<std::size_t> sizes{50'000, 1'000'000}; ///< speed clouds, as bench_segmentation
    std::string sizeShape = "creature";
    std::vector<std::string> scanArguments; ///< see resolveScans()
    std::vector<double> smoothness{3.0, 5.0, 8.0};
    std::vector<double> curvature{1.0, 0.1, 0.05};
    int threads = 2;
    std::string json;
};

/// One cloud to segment, and what to run on it.
struct Case
{
    std::string kind;  ///< "quality" (a generated shape, with the sweep), "generated" (speed), "scan"
    std::string name;
    std::string shape; ///< generated shapes only
    double noise = 0.0;
    std::size_t points = 0;
    std::optional<ScanInput> scan;
    bool sweep = true; ///< false: the tutorial's parameters only
};

PointCloud loadCase(const Case& c, const Arguments& args)
{
    if (c.scan) return readPointCloud(c.scan->file);
    ShapeOptions options;
    options.pointCount = c.points;
    options.noise = c.noise;
    options.seed = args.sampleSeed;
    return generateShape(c.shape, options);
}

std::vector<Parameters> parameterSets(const Case& c, const Arguments& args)
{
    std::vector<Parameters> sets{kTutorial};
    if (!c.sweep) return sets;
    for (double smoothness : args.smoothness) {
        for (double curvature : args.curvature) {
            if (smoothness != kTutorial.smoothnessDegrees || curvature != kTutorial.curvatureThreshold) {
                sets.push_back({smoothness, curvature});
            }
        }
    }
    return sets;
}

void runCase(const Case& c, const Arguments& args)
{
    runWithThreads(args.threads, [&] {
        const PointCloud points = loadCase(c, args);
        const std::size_t n = points.size();
        pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
        cloud->resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            (*cloud)[i] = pcl::PointXYZ(points.positions[i].x(), points.positions[i].y(),
                                        points.positions[i].z());
        }
        resetPeakMemory();
        const auto start = Clock::now();
        pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
        pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
        pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> normalEstimation(
            static_cast<unsigned>(args.threads));
        normalEstimation.setInputCloud(cloud);
        normalEstimation.setSearchMethod(tree);
        normalEstimation.setKSearch(kNeighbours);
        normalEstimation.compute(*normals);
        const double normalSeconds = secondsSince(start);

        const auto truth = points.intAttributes.find("label");
        for (const Parameters& p : parameterSets(c, args)) {
            const auto growStart = Clock::now();
            pcl::RegionGrowing<pcl::PointXYZ, pcl::Normal> growing;
            growing.setMinClusterSize(kMinClusterSize);
            growing.setMaxClusterSize(kMaxClusterSize);
            growing.setSearchMethod(tree);
            growing.setNumberOfNeighbours(kNeighbours);
            growing.setInputCloud(cloud);
            growing.setInputNormals(normals);
            growing.setSmoothnessThreshold(float(p.smoothnessDegrees / 180.0 * M_PI));
            growing.setCurvatureThreshold(float(p.curvatureThreshold));
            std::vector<pcl::PointIndices> clusters;
            growing.extract(clusters);
            const double growSeconds = secondsSince(growStart);
            const double peak = statusMegabytes("VmHWM");

            std::vector<std::int32_t> labels(n, kUnlabeled);
            for (std::size_t k = 0; k < clusters.size(); ++k) {
                for (const auto i : clusters[k].indices) labels[std::size_t(i)] = std::int32_t(k);
            }
            const std::size_t unlabeledCount =
                std::size_t(std::count(labels.begin(), labels.end(), kUnlabeled));
            const double unlabeled = double(unlabeledCount) / double(n);
            const bool tutorial = p.smoothnessDegrees == kTutorial.smoothnessDegrees &&
                                  p.curvatureThreshold == kTutorial.curvatureThreshold;
            std::optional<RegionMeasures> measures;
            if (truth != points.intAttributes.end()) measures = compareRegions(truth->second, labels);

            const auto measure = [&](double RegionMeasures::*field) -> nlohmann::ordered_json {
                if (!measures) return nullptr;
                return (*measures).*field;
            };
            const auto text = [&](double RegionMeasures::*field) {
                char buffer[32] = "-";
                if (measures) std::snprintf(buffer, sizeof buffer, "%.4f", (*measures).*field);
                return std::string(buffer);
            };
            std::printf("| %s | %zu | %.4g | %g | %g%s | %zu | %.3f | %s | %s | %s | %.3f | %.3f | %.3f | %.0f |\n",
                        c.name.c_str(), n, c.noise, p.smoothnessDegrees, p.curvatureThreshold,
                        tutorial ? " (tutorial)" : "", clusters.size(), unlabeled,
                        text(&RegionMeasures::randIndexError).c_str(),
                        text(&RegionMeasures::globalConsistencyError).c_str(),
                        text(&RegionMeasures::hammingDistance).c_str(), normalSeconds, growSeconds,
                        normalSeconds + growSeconds, peak);
            std::fflush(stdout);
            if (args.json.empty()) continue;
            const nlohmann::ordered_json row{
                {"kind", c.kind}, {"case", c.name}, {"shape", c.shape.empty() ? nullptr : nlohmann::ordered_json(c.shape)},
                {"noise", c.noise}, {"points", n}, {"threads", args.threads},
                {"k", kNeighbours}, {"min_cluster_size", kMinClusterSize},
                {"max_cluster_size", kMaxClusterSize}, {"smoothness_degrees", p.smoothnessDegrees},
                {"curvature_threshold", p.curvatureThreshold}, {"tutorial", tutorial},
                {"segments", clusters.size()}, {"unlabeled", unlabeled},
                {"rand_index_error", measure(&RegionMeasures::randIndexError)},
                {"gce", measure(&RegionMeasures::globalConsistencyError)},
                {"hamming", measure(&RegionMeasures::hammingDistance)},
                {"seconds", {{"normals", normalSeconds}, {"region_growing", growSeconds},
                             {"total", normalSeconds + growSeconds}}},
                {"peak_mb", peak}};
            std::ofstream(args.json, std::ios::app) << row.dump() << '\n';
        }
    });
}

std::vector<Case> makeCases(const Arguments& args)
{
    std::vector<Case> cases;
    for (const std::string& shape : args.shapes) {
        for (const std::string& noise : args.noises) {
            cases.push_back({"quality", shape, shape, std::stod(noise), args.points, std::nullopt, true});
        }
    }
    for (std::size_t n : args.sizes) {
        cases.push_back({"generated", args.sizeShape + " " + std::to_string(n / 1000) + "k",
                         args.sizeShape, 0.0, n, std::nullopt, false});
    }
    const std::vector<ScanInput> scans = resolveScans(args.scanArguments, VDBSEG_SHARED_DATA_DIR,
                                                      VDBSEG_BENCH_SOURCE_DIR "/bunny_seeds.txt");
    for (const ScanInput& scan : scans) cases.push_back({"scan", scan.name(), "", 0.0, 0, scan, true});
    return cases;
}

} // namespace

int main(int argc, char** argv)
{
    Arguments args;
    CLI::App app{"PCL's region-growing segmentation (the tutorial's parameters and a sweep) on the "
                 "points of bench_quality and bench_segmentation, scored like vdbseg; prints a "
                 "Markdown table and asserts nothing (docs/benchmarks.md)"};
    app.add_option("--shapes", args.shapes, "Quality shapes, comma-separated; 'none': no quality cloud")
        ->delimiter(',');
    app.add_option("--noises", args.noises, "Noise levels of the quality clouds")->delimiter(',');
    app.add_option("--points", args.points, "Points of each quality cloud")->check(CLI::PositiveNumber);
    app.add_option("--sample-seed", args.sampleSeed, "Sampling seed of the quality clouds");
    app.add_option("--sizes", args.sizes,
                   "Points of the speed clouds (tutorial parameters only); 0: none")
        ->delimiter(',');
    app.add_option("--size-shape", args.sizeShape, "Shape of the speed clouds");
    app.add_option("--scan", args.scanArguments,
                   "FILE, repeatable; 'none': no scan; default: the scans of ../shared/data present");
    app.add_option("--smoothness", args.smoothness, "Smoothness thresholds of the sweep, degrees")
        ->delimiter(',');
    app.add_option("--curvature", args.curvature, "Curvature thresholds of the sweep")->delimiter(',');
    app.add_option("--threads", args.threads, "Threads of PCL's OpenMP normal estimation")
        ->check(CLI::Range(1, 1024));
    app.add_option("--json", args.json, "Also append one JSON line per run to this file");
    if (const std::optional<int> exitCode = parseArguments(app, argc, argv)) return *exitCode;
    if (args.shapes == std::vector<std::string>{"none"}) args.shapes.clear();
    args.sizes.erase(std::remove(args.sizes.begin(), args.sizes.end(), 0), args.sizes.end());
    try {
        const std::vector<Case> cases = makeCases(args);
        std::printf("| case | points | noise | smoothness deg | curvature threshold | segments | "
                    "unlabeled | RI error | GCE | Hamming | normals s | region growing s | "
                    "total s | peak MB |\n"
                    "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for (const Case& c : cases) runCase(c, args);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_pcl_region_growing: %s\n", e.what());
        return 1;
    }
    return 0;
}
