/// @file SegmentationArguments.h
/// @brief The segmentation parameters on the command line (segment, demo):
///        speed law, grid, fronts, completion.
#pragma once

#include "GeometryArguments.h"

#include <vdbseg/Segmentation.h>

#include <CLI/CLI.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace vdbseg::cli {

/// @brief The options as given; resolve() turns them into library options
///        (the geometry part comes from GeometryArguments).
struct SegmentationArguments
{
    SegmentationOptions options;
    std::string speedCurvature = curvatureMeasureName(SegmentationOptions{}.speedCurvature);
    std::string speedNormalization = speedNormalizationName(SpeedLaw{}.normalization);
    std::vector<float> speedRange; ///< LOW,HIGH: values (fixed) or quantiles (global)
    std::vector<float> creaseOffsets; ///< CONCAVE,CONVEX; empty: the defaults
    std::optional<std::string> maxMemory; ///< e.g. "4G"; absent: half the RAM
    std::string isolatedZones = "new";

    /// @throw ParameterError for values the parsers did not catch
    SegmentationOptions resolve() const;
    /// @brief One line with the main choices (PLY comments).
    std::string describe() const;
    /// @brief Every parameter by name, as text (VDB metadata, reports).
    std::map<std::string, std::string> metadata(const GeometryArguments& geometry) const;
};

/// @brief Adds the segmentation options to @a command, bound to @a args.
void addSegmentationOptions(CLI::App& command, SegmentationArguments& args);

/// @brief Parses a byte count such as "512M", "4G", "1.5G" or "1000000".
/// @throw ParameterError naming --max-memory when it is not one
std::size_t parseByteCount(const std::string& text);

} // namespace vdbseg::cli
