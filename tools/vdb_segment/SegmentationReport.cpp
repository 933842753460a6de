#include "SegmentationReport.h"

#include "CliSupport.h"

#include <vdbseg/AtomicFile.h>
#include <vdbseg/Error.h>
#include <vdbseg/FrontSurfaces.h>
#include <vdbseg/Render.h>
#include <vdbseg/WritePointCloud.h>

#include <charconv>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>


namespace vdbseg::cli {

std::size_t peakMemoryBytes()
{
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line)) {
        if (line.rfind("VmHWM:", 0) == 0) return std::stoull(line.substr(6)) * 1024;
    }
    return 0;
}

namespace {

std::size_t countLabel(const std::vector<std::int32_t>& labels, std::int32_t label)
{
    std::size_t n = 0;
    for (std::int32_t l : labels) n += l == label;
    return n;
}

} // namespace

std::vector<std::string> stalledFrontWarnings(const std::vector<Eigen::Vector3f>& positions,
                                              const SegmentationResult& result,
                                              const SegmentationOptions& options)
{
    // Why the front did not start elsewhere (Segmentation.h, seedStartReach).
    const std::string startClause =
        options.fronts.law.normalization == SpeedNormalization::Band
            ? "front starts do not apply to the band speed law"
        : options.seedStartReach <= 0.f ? "front starts are off (--seed-start-reach 0)"
                                        : "no point of half speed lies within --seed-start-reach";
    std::vector<std::string> warnings;
    for (std::size_t k = 0; k < result.seeds.size(); ++k) {
        const FrontReport& front = result.frontReports[k];
        if (front.reason != FrontStop::Stalled || front.moved) continue;
        const Seed& seed = result.seeds[k];
        const Eigen::Vector3f& p = positions[seed.point];
        const auto label = static_cast<std::int32_t>(k);
        std::ostringstream text;
        text << "segment " << k << " (seed " << seed.origin << ", point " << seed.point << " at " << p.x()
             << ' ' << p.y() << ' ' << p.z() << ") never left where it started: its seed lies in a crease "
             << "zone (curvature measure " << result.speedCurvature[seed.point] << " there) and "
             << startClause << "; it ends with " << countLabel(result.labels, label) << " points, "
             << countLabel(result.frontLabels, label) << " of them reached by its front. Seed a flatter "
             << "spot of that part, if it has one";
        warnings.push_back(text.str());
    }
    return warnings;
}

nlohmann::ordered_json segmentationReport(const std::filesystem::path& input,
                                          const std::vector<Eigen::Vector3f>& positions,
                                          const SegmentationResult& result,
                                          const SegmentationArguments& segmentation,
                                          const GeometryArguments& geometry,
                                          const std::vector<std::string>& warnings,
                                          const std::optional<InputOutputSeconds>& inputOutput)
{
    nlohmann::ordered_json report;
    report["input"] = input.string();
    report["points"] = result.labels.size();
    report["working_points"] = result.workingPointCount();
    report["voxel_size"] = result.voxelSize;
    report["shell_voxels"] = result.shellVoxels;
    report["curvature_scale"] = result.curvatureScale;

    // Every seed has its entry, even one whose segment lost all its points.
    std::map<std::int32_t, std::size_t> pointsPerLabel;
    for (std::size_t k = 0; k < result.seeds.size(); ++k) pointsPerLabel[static_cast<std::int32_t>(k)];
    for (std::int32_t label : result.labels) ++pointsPerLabel[label];
    nlohmann::ordered_json segments = nlohmann::ordered_json::array();
    for (const auto& [label, count] : pointsPerLabel) {
        if (label < 0) continue;
        nlohmann::ordered_json segment;
        segment["label"] = label;
        segment["points"] = count;
        const auto k = static_cast<std::size_t>(label);
        if (k < result.seeds.size()) {
            const Seed& seed = result.seeds[k];
            const FrontReport& front = result.frontReports[k];
            const Eigen::Vector3f& position = positions[seed.point];
            const std::uint32_t start = result.frontStarts[k];
            segment["seed"] = {{"index", seed.point},
                               {"origin", seed.origin},
                               {"position", {position.x(), position.y(), position.z()}},
                               {"snap_distance", seed.snapDistance}};
            segment["front_start"] = {{"index", start},
                                      {"position", {front.seed.x(), front.seed.y(), front.seed.z()}},
                                      {"distance", (positions[start] - position).norm()}};
            segment["points_reached_by_front"] = countLabel(result.frontLabels, label);
            segment["steps"] = front.steps;
            segment["moves"] = front.moves;
            segment["stop_reason"] = frontStopName(front.reason);
            segment["front_moved"] = front.moved;
            segment["stop_time"] = front.time;
            segment["owned_voxels"] = front.ownedVoxels;
        } else {
            segment["seed"] = nullptr;
            segment["origin"] = "isolated zone made a segment by the cut";
        }
        segments.push_back(segment);
    }
    report["segments"] = segments;
    report["unlabeled_before_cut"] = result.cutStatistics.unlabeledBefore;
    report["unlabeled_after_cut"] = result.cutStatistics.unlabeledAfter;

    const BoundaryCutStatistics& cut = result.cutStatistics;
    nlohmann::ordered_json zones = nlohmann::ordered_json::array();
    for (const BoundaryZone& zone : cut.zones) {
        // Zones are numbered in the worked-on points; workingPoints is
        // ascending, so the lowest of them stays the zone's lowest input index.
        const std::uint32_t first =
            result.workingPoints.empty() ? zone.firstPoint : result.workingPoints[zone.firstPoint];
        zones.push_back({{"first_point", first},
                         {"points", zone.pointCount},
                         {"touching_segments", zone.touchingSegments},
                         {"resolution", zoneResolutionName(zone.resolution)},
                         {"max_flows", zone.maxFlows},
                         {"expansion_cycles", zone.expansionCycles},
                         {"converged", zone.converged},
                         {"cost", zone.cutCost}});
    }
    report["cut"] = {{"zones", cut.zones.size()},
                     {"zones_by_touching_segments", cut.zonesByTouchingCount},
                     {"total_cost", cut.totalCutCost},
                     {"mean_normal_deviation", cut.meanNormalDeviation},
                     {"new_segments", cut.newSegments},
                     {"zone_details", zones}};
    report["warnings"] = warnings;
    const FrontStatistics& evolution = result.frontStatistics;
    report["evolution"] = {
        {"steps", evolution.steps},
        {"advected_voxels", evolution.advectedVoxels},
        {"reinitialized_voxels", evolution.reinitVoxels},
        {"advected_outside", evolution.outsideVoxels},
        {"advected_deep_inside", evolution.deepInsideVoxels},
        {"advected_on_other_fronts", evolution.otherFrontVoxels},
        {"pass_seconds",
         {{"advection", evolution.advectionSeconds},
          {"band_rebuild", evolution.bandRebuildSeconds},
          {"trim", evolution.trimSeconds},
          {"claims", evolution.claimSeconds}}},
        {"advected_voxels_per_second",
         result.seconds.evolution > 0 ? evolution.advectedVoxels / result.seconds.evolution : 0.0}};
    report["seconds"] = {{"geometry", result.seconds.geometry},
                         {"seeds", result.seconds.seeds},
                         {"grid", result.seconds.grid},
                         {"evolution", result.seconds.evolution},
                         {"cut", result.seconds.cut},
                         {"working_set", result.seconds.workingSet}};
    if (inputOutput) {
        report["seconds"]["read"] = inputOutput->read;
        report["seconds"]["write"] = inputOutput->write;
        report["seconds"]["read_to_write"] = inputOutput->readToWrite;
    }
    report["peak_memory_bytes"] = peakMemoryBytes();
    report["parameters"] = segmentation.metadata(geometry);
    return report;
}

void writeSegmentationReport(const std::filesystem::path& path, const std::filesystem::path& input,
                             const std::vector<Eigen::Vector3f>& positions,
                             const SegmentationResult& result,
                             const SegmentationArguments& segmentation,
                             const GeometryArguments& geometry,
                             const std::vector<std::string>& warnings,
                             const std::optional<InputOutputSeconds>& inputOutput)
{
    const std::string text =
        segmentationReport(input, positions, result, segmentation, geometry, warnings, inputOutput).dump(2) + "\n";
    writeBytesAtomically(path, text);
}

namespace {

/// The outermost of @a path and its ancestors that does not exist, the first
/// folder create_directories(@a path) makes; empty when @a path exists. A
/// link counts as existing, even one that names nothing: it is the user's,
/// and an undo must not remove it.
std::filesystem::path outermostMissing(const std::filesystem::path& path)
{
    // Only "not found" is missing: an entry that cannot be examined (no
    // search permission) is not this run's to remove.
    const auto missing = [](const std::filesystem::path& at) {
        std::error_code error;
        return std::filesystem::symlink_status(at, error).type() == std::filesystem::file_type::not_found;
    };
    std::filesystem::path outermost;
    for (std::filesystem::path at = path; !at.empty() && missing(at); at = at.parent_path()) outermost = at;
    return outermost;
}

/// A link that names nothing where a folder is to be made, or above it:
/// create_directories() would say no more than "File exists".
void refuseDanglingLinks(const std::filesystem::path& folder)
{
    for (std::filesystem::path at = folder; !at.empty(); at = at.parent_path()) {
        std::error_code error;
        if (std::filesystem::is_symlink(std::filesystem::symlink_status(at, error)) &&
            std::filesystem::status(at, error).type() == std::filesystem::file_type::not_found) {
            throw Error(at.string() + ": a link to " + linkTarget(at).string() + ", which does not exist");
        }
        if (at == at.parent_path()) break; // the root
    }
}

} // namespace

std::filesystem::path createFolders(const std::filesystem::path& folder)
{
    refuseDanglingLinks(folder);
    const std::filesystem::path outermost = outermostMissing(folder);
    try {
        std::filesystem::create_directories(folder);
    } catch (...) {
        std::error_code ignored;
        if (!outermost.empty()) std::filesystem::remove_all(outermost, ignored); // the part it made
        throw;
    }
    return outermost;
}

std::string frontMeshName(std::size_t front) { return "front_" + std::to_string(front) + ".obj"; }

std::optional<std::size_t> frontMeshIndex(const std::string& name)
{
    constexpr std::string_view prefix = "front_", suffix = ".obj";
    if (name.size() <= prefix.size() + suffix.size() || name.compare(0, prefix.size(), prefix) != 0 ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
        return std::nullopt;
    }
    const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    std::size_t index = 0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), index);
    if (error != std::errc() || end != digits.data() + digits.size()) return std::nullopt;
    return index;
}

bool isFrontMeshName(const std::string& name) { return frontMeshIndex(name).has_value(); }

void checkSegmentationOutputs(const SegmentationOutputs& outputs)
{
    checkWritableOutput(outputs.ply);
    if (outputs.vdb) checkWritableOutput(*outputs.vdb);
    if (outputs.report) checkWritableOutput(*outputs.report);
    if (outputs.frontsMesh) {
        // Created when missing, with its missing parents, in the nearest
        // folder that exists.
        refuseDanglingLinks(*outputs.frontsMesh);
        const std::filesystem::path missing = outermostMissing(*outputs.frontsMesh);
        const std::filesystem::path existing =
            missing.empty() ? *outputs.frontsMesh : missing.parent_path();
        checkWritableFolder(existing.empty() ? "." : existing, *outputs.frontsMesh);
    }
}

namespace {

/// Removes the meshes an earlier run with more fronts left in @a folder
/// (front_<k>.obj, k >= @a fronts), so that the folder shows this run's
/// fronts only. Best effort: the outputs are in place already.
void removeStaleFrontMeshes(const std::filesystem::path& folder, std::size_t fronts)
{
    std::error_code error;
    for (const auto& entry : std::filesystem::directory_iterator(folder, error)) {
        const std::optional<std::size_t> index = frontMeshIndex(entry.path().filename().string());
        if (index && *index >= fronts && entry.path().filename() == frontMeshName(*index) &&
            entry.is_regular_file(error)) {
            std::filesystem::remove(entry.path(), error);
        }
    }
}

/// Removes the temporaries of @a staged not committed and the folder a run
/// created for its front meshes.
void removeStaged(std::vector<std::unique_ptr<StagedFile>>& staged,
                  const std::optional<std::filesystem::path>& createdFolder)
{
    staged.clear();
    std::error_code ignored;
    if (createdFolder) std::filesystem::remove_all(*createdFolder, ignored);
}

} // namespace

void writeSegmentationOutputs(const SegmentationOutputs& outputs, const std::filesystem::path& input,
                              const PointCloud& cloud, const SegmentationResult& result,
                              const SegmentationArguments& segmentation,
                              const GeometryArguments& geometry,
                              const std::vector<std::string>& warnings,
                              const std::vector<FrontSnapshot>& snapshots,
                              const std::optional<InputClock>& inputClock,
                              Interrupter* interrupter)
{
    using Clock = std::chrono::steady_clock;
    const Clock::time_point writeStarted = Clock::now();
    // Every output is made under a temporary name first and all are put in
    // place at the end: a failure (a full disk, a folder that vanished)
    // leaves every target as it was, including the files an earlier run
    // wrote there and devices, which a removal would delete.
    std::vector<std::unique_ptr<StagedFile>> staged;
    const auto stage = [&staged](const std::filesystem::path& path) {
        staged.push_back(std::make_unique<StagedFile>(path));
        return staged.back()->temporaryPath();
    };
    // A writer's message names the file it wrote, the temporary: the user
    // gave the target.
    const auto namingTargets = [&staged](const std::string& message) {
        std::string named = message;
        for (std::size_t i = 0; i < staged.size(); ++i) {
            const std::string temporary = staged[i]->temporaryPath().string();
            for (std::size_t at = named.find(temporary); at != std::string::npos; at = named.find(temporary)) {
                named.replace(at, temporary.size(), staged[i]->path().string());
            }
        }
        return named;
    };
    std::optional<std::filesystem::path> createdFolder;
    // The same kind of error again, since the kind sets the exit code.
    const auto rethrowNamingTargets = [&](const auto& error) {
        const std::string message = namingTargets(error.what());
        removeStaged(staged, createdFolder);
        throw std::decay_t<decltype(error)>(message);
    };
    try {
        PointCloud labelled = cloud;
        labelled.normals = result.normals;
        labelled.colors = colorsFromLabels(result.labels);
        labelled.intAttributes["label"] = result.labels;
        labelled.floatAttributes["curvature"] = result.speedCurvature;
        PlyWriteOptions ply;
        ply.encoding = outputs.ascii ? PlyEncoding::Ascii : PlyEncoding::BinaryLittleEndian;
        ply.comments.push_back("vdb_segment segment: " + segmentation.describe());
        ply.comments.push_back("geometry: " + geometry.describe());
        writePly(labelled, stage(outputs.ply), ply);

        if (outputs.vdb) {
            writeSegmentationVdb(stage(*outputs.vdb), result, cloud.positions,
                                 segmentation.metadata(geometry), snapshots);
        }
        if (outputs.frontsMesh) {
            const std::filesystem::path created = createFolders(*outputs.frontsMesh);
            if (!created.empty()) createdFolder = created;
            for (std::size_t k = 0; k < result.fronts.size(); ++k) {
                const TriangleMesh mesh = extractZeroSurface(
                    *frontRegionLevelSet(*result.voxelLabels, static_cast<std::int32_t>(k)));
                writeMeshObj(mesh, stage(*outputs.frontsMesh / frontMeshName(k)));
            }
        }
        if (outputs.report) {
            // The report cannot time its own writing, nor the renames after it.
            std::optional<InputOutputSeconds> inputOutput;
            if (inputClock) {
                const Clock::time_point written = Clock::now();
                inputOutput = InputOutputSeconds{
                    inputClock->readSeconds,
                    std::chrono::duration<double>(written - writeStarted).count(),
                    std::chrono::duration<double>(written - inputClock->readStarted).count()};
            }
            writeSegmentationReport(stage(*outputs.report), input, cloud.positions, result,
                                    segmentation, geometry, warnings, inputOutput);
        }
        // Devices first: a full one fails the run before any file is
        // replaced, while a rename in the target's own folder hardly fails.
        std::string devicesWritten;
        for (const auto& file : staged) {
            if (!file->copiesIntoADevice()) continue;
            try {
                file->commit(interrupter);
            } catch (const InterruptedError&) {
                // What went into a device cannot be taken back: say so
                // rather than "no output written".
                if (devicesWritten.empty()) throw;
                throw Error(file->path().string() + ": stopped while waiting for a reader, after " +
                            devicesWritten + " had been written");
            }
            devicesWritten += (devicesWritten.empty() ? "" : ", ") + file->path().string();
        }
        for (const auto& file : staged) file->commit();
        if (outputs.frontsMesh) removeStaleFrontMeshes(*outputs.frontsMesh, result.fronts.size());
    } catch (const InterruptedError&) {
        removeStaged(staged, createdFolder);
        throw;
    } catch (const ParameterError& error) {
        rethrowNamingTargets(error);
    } catch (const InputError& error) {
        rethrowNamingTargets(error);
    } catch (const Error& error) {
        rethrowNamingTargets(error);
    } catch (...) {
        removeStaged(staged, createdFolder);
        throw;
    }
}

void printSegmentationSummary(const SegmentationResult& result, std::size_t points)
{
    std::map<std::string, int> reasons;
    for (const FrontReport& front : result.frontReports) ++reasons[frontStopName(front.reason)];
    std::string why;
    for (const auto& [reason, count] : reasons) {
        why += (why.empty() ? "" : ", ") + std::to_string(count) + " " + reason;
    }
    std::map<std::int32_t, std::size_t> segments;
    for (std::int32_t label : result.labels) ++segments[label];
    segments.erase(-1);
    const double n = static_cast<double>(std::max<std::size_t>(points, 1));
    const std::string workingSet =
        result.workingPoints.empty()
            ? std::string()
            : " (segmented on " + std::to_string(result.workingPoints.size()) +
                  " of them, --working-points)";
    std::fprintf(stderr,
                 "%zu points%s, %zu segments (%zu seeds); voxel size %g, %zu shell voxels, %d steps "
                 "(fronts: %s)\n"
                 "unlabeled by the fronts %.1f%%, after the cut %.1f%%\n",
                 points, workingSet.c_str(), segments.size(), result.seeds.size(), double(result.voxelSize),
                 result.shellVoxels, result.frontStatistics.steps, why.c_str(),
                 100.0 * result.cutStatistics.unlabeledBefore / n,
                 100.0 * result.cutStatistics.unlabeledAfter / n);
}

} // namespace vdbseg::cli
