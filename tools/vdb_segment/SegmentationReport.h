/// @file SegmentationReport.h
/// @brief What the segment and demo commands tell about a run: the JSON
///        report (--report) and the summary on stderr.
#pragma once

#include "SegmentationArguments.h"

#include <vdbseg/Segmentation.h>
#include <vdbseg/VdbExport.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace vdbseg::cli {

/// @brief Peak resident memory of this process so far (bytes; 0 if unknown).
std::size_t peakMemoryBytes();

/// @brief One sentence per segment whose front never left where it started:
///        it stalled before its zero crossing ever moved at the stop speed
///        (FrontReport::moved), so the cut alone decided the segment's
///        points. Its seed lies in a crease zone that the front start did
///        not leave; each sentence names the seed and says what to do.
/// @param positions  the N points of the segmented cloud
/// @param result     the run (seeds, front reports, labels, measure)
/// @param options    the run's options (the front-start reach and speed law
///                   the sentence names)
std::vector<std::string> stalledFrontWarnings(const std::vector<Eigen::Vector3f>& positions,
                                              const SegmentationResult& result,
                                              const SegmentationOptions& options);

/// @brief The command's own clock around the library's stages
///        (SegmentationResult::seconds): when it began to read its input and
///        how long reading and checking it took.
struct InputClock
{
    std::chrono::steady_clock::time_point readStarted; ///< before the input was opened
    double readSeconds = 0.0;                          ///< reading and checking the input
};

/// @brief Seconds the command spent outside the library's stages, for the
///        report: the span the speed goal of the bunny is judged on
///        (docs/benchmarks.md) is readToWrite.
struct InputOutputSeconds
{
    double read = 0.0;        ///< reading and checking the input
    double write = 0.0;       ///< writing every output but the report itself
    double readToWrite = 0.0; ///< from opening the input to the end of those writes
};

/// @brief The report as JSON: per segment its seed, where its front started,
///        points, steps and stop reason; unlabeled points before and after
///        the cut; the cut's zones; the run's warnings; stage seconds (with
///        @a inputOutput's when given); peak memory; every parameter.
/// @param positions  the N points of the segmented cloud
/// @param warnings   stalledFrontWarnings() of the run, computed once by the
///                   caller, which also prints them
nlohmann::ordered_json segmentationReport(const std::filesystem::path& input,
                                          const std::vector<Eigen::Vector3f>& positions,
                                          const SegmentationResult& result,
                                          const SegmentationArguments& segmentation,
                                          const GeometryArguments& geometry,
                                          const std::vector<std::string>& warnings,
                                          const std::optional<InputOutputSeconds>& inputOutput = std::nullopt);

/// @brief segmentationReport() written to @a path, atomically.
void writeSegmentationReport(const std::filesystem::path& path, const std::filesystem::path& input,
                             const std::vector<Eigen::Vector3f>& positions,
                             const SegmentationResult& result,
                             const SegmentationArguments& segmentation,
                             const GeometryArguments& geometry,
                             const std::vector<std::string>& warnings,
                             const std::optional<InputOutputSeconds>& inputOutput = std::nullopt);

/// @brief Where a run's outputs go; absent ones are not written.
struct SegmentationOutputs
{
    std::filesystem::path ply;                       ///< the labelled points
    bool ascii = false;                              ///< ASCII PLY instead of binary
    std::optional<std::filesystem::path> vdb;        ///< the grids
    std::optional<std::filesystem::path> frontsMesh; ///< folder for front_<k>.obj
    std::optional<std::filesystem::path> report;     ///< the JSON report
};

/// @brief create_directories(@a folder), taking back the folders it made if
///        it fails part way.
/// @return the outermost folder it created; empty when @a folder existed
std::filesystem::path createFolders(const std::filesystem::path& folder);

/// @brief File name of front @a front's mesh in the --fronts-mesh folder.
std::string frontMeshName(std::size_t front);

/// @brief The front whose mesh frontMeshName() names @a name; none for
///        another name.
std::optional<std::size_t> frontMeshIndex(const std::string& name);

/// @brief Whether @a name is one frontMeshName() gives.
bool isFrontMeshName(const std::string& name);

/// @brief Fails before any computation when an output of @a outputs could
///        not be written: a file whose folder is missing or is not writable,
///        or a folder where the file goes; a --fronts-mesh path under a file.
/// @throw Error naming the output
void checkSegmentationOutputs(const SegmentationOutputs& outputs);

/// @brief Writes every output of @a outputs (each atomically): @a cloud's
///        points with the estimated normals, int `label`, uchar `red green
///        blue` (labelColor()) and float `curvature` (the speed measure).
///        All or nothing: each is made under a temporary name and all are
///        put in place at the end (StagedFile), so a failure leaves every
///        target as it was. Then the meshes of fronts beyond this run's
///        that an earlier run left in the --fronts-mesh folder are removed.
/// @param input       names the input in the report
/// @param warnings    the run's warnings, for the report (segmentationReport())
/// @param inputClock  when given, the report's "seconds" also tell the
///                    reading, the writing and the span from one to the other
/// @param interrupter ends the wait of an output FIFO for its reader (a
///                    stop does not cut the writing of the other outputs
///                    short: they are written whole or not at all)
void writeSegmentationOutputs(const SegmentationOutputs& outputs, const std::filesystem::path& input,
                              const PointCloud& cloud, const SegmentationResult& result,
                              const SegmentationArguments& segmentation,
                              const GeometryArguments& geometry,
                              const std::vector<std::string>& warnings,
                              const std::vector<FrontSnapshot>& snapshots = {},
                              const std::optional<InputClock>& inputClock = std::nullopt,
                              Interrupter* interrupter = nullptr);

/// @brief A few lines on stderr: segments, unlabeled before/after the cut,
///        why fronts stopped, stage seconds.
void printSegmentationSummary(const SegmentationResult& result, std::size_t points);

} // namespace vdbseg::cli
