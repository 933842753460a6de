// vdb_segment info: what a point-cloud file holds (size, bounds,
// properties, segments) and its mean point spacing.
#include "Commands.h"

#include <vdbseg/NeighborIndex.h>
#include <vdbseg/ReadPointCloud.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

namespace vdbseg::cli {

namespace {

struct InfoOptions
{
    std::string input;
    bool json = false;
    ReadOptions read;
    RunOptions run;
};

/// Segments listed in the text output; JSON lists them all.
constexpr std::size_t kLabelsShown = 20;

/// Shortest text that reads back as @a value.
std::string text(float value)
{
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
    return std::string(buffer, result.ptr);
}

/// @a value as the double nearest its shortest text, so that JSON shows
/// 0.1 rather than 0.10000000149011612.
double jsonNumber(float value)
{
    const std::string shortest = text(value);
    double number = 0.0;
    std::from_chars(shortest.data(), shortest.data() + shortest.size(), number);
    return number;
}

std::string vectorText(const Eigen::Vector3f& v)
{
    return "(" + text(v.x()) + ", " + text(v.y()) + ", " + text(v.z()) + ")";
}

template <typename Map>
std::string joinedNames(const Map& attributes)
{
    std::string names;
    for (const auto& entry : attributes) names += (names.empty() ? "" : ", ") + entry.first;
    return names.empty() ? "none" : names;
}

struct Summary
{
    PointCloudFileInfo file;
    PointCloud cloud;
    BoundingBox bounds;
    float meanSpacing = 0.f;
    std::map<std::int32_t, std::size_t> labelCounts; ///< points per label value
};

void printText(const InfoOptions& options, const Summary& summary)
{
    const PointCloud& cloud = summary.cloud;
    std::ostringstream out;
    out << "file          " << options.input << '\n'
        << "format        " << pointCloudFormatName(summary.file.format) << " (" << summary.file.encoding << ")\n"
        << "points        " << cloud.size() << '\n'
        << "bounds        min " << vectorText(summary.bounds.min) << "  max " << vectorText(summary.bounds.max) << '\n'
        << "size          " << text(summary.bounds.max.x() - summary.bounds.min.x()) << " x "
        << text(summary.bounds.max.y() - summary.bounds.min.y()) << " x "
        << text(summary.bounds.max.z() - summary.bounds.min.z()) << '\n'
        << "diagonal      " << text(summary.bounds.diagonal()) << '\n'
        << "mean spacing  " << text(summary.meanSpacing) << " (mean distance to the nearest other point)\n"
        << "normals       " << (cloud.hasNormals() ? "yes" : "no") << '\n'
        << "colours       " << (cloud.hasColors() ? "yes" : "no") << '\n'
        << "int attrs     " << joinedNames(cloud.intAttributes) << '\n'
        << "float attrs   " << joinedNames(cloud.floatAttributes) << '\n';
    if (cloud.intAttributes.count("label")) {
        out << "labels        " << summary.labelCounts.size() << " segments:";
        std::size_t shown = 0;
        for (const auto& [label, count] : summary.labelCounts) {
            if (shown++ == kLabelsShown) {
                out << " ... (" << summary.labelCounts.size() - kLabelsShown << " more; --json lists all)";
                break;
            }
            out << ' ' << label << " (" << count << ")";
        }
        out << '\n';
    }
    out << "properties    name, type in the file, what it became\n";
    for (const FileProperty& property : summary.file.properties) {
        std::string name = "  " + property.name;
        name.resize(std::max<std::size_t>(name.size() + 1, 16), ' ');
        std::string type = property.type;
        type.resize(std::max<std::size_t>(type.size() + 1, 10), ' ');
        out << name << type << property.role << '\n';
    }
    for (const std::string& note : summary.file.notes) out << "note          " << note << '\n';
    // The file's own names (properties, comments) may hold escape
    // sequences; --json escapes them as JSON does.
    const std::string written = out.str();
    std::string shown;
    std::size_t start = 0;
    for (std::size_t end; (end = written.find('\n', start)) != std::string::npos; start = end + 1) {
        shown += printable(written.substr(start, end - start)) + '\n';
    }
    std::cout << shown;
}

void printJson(const InfoOptions& options, const Summary& summary)
{
    const PointCloud& cloud = summary.cloud;
    const auto vector = [](const Eigen::Vector3f& v) {
        return nlohmann::json::array({jsonNumber(v.x()), jsonNumber(v.y()), jsonNumber(v.z())});
    };
    nlohmann::json properties = nlohmann::json::array();
    for (const FileProperty& property : summary.file.properties) {
        properties.push_back({{"name", property.name}, {"type", property.type}, {"role", property.role}});
    }
    nlohmann::json intNames = nlohmann::json::array(), floatNames = nlohmann::json::array();
    for (const auto& entry : cloud.intAttributes) intNames.push_back(entry.first);
    for (const auto& entry : cloud.floatAttributes) floatNames.push_back(entry.first);

    nlohmann::json result = {
        {"file", options.input},
        {"format", pointCloudFormatName(summary.file.format)},
        {"encoding", summary.file.encoding},
        {"points", cloud.size()},
        {"bounds", {{"min", vector(summary.bounds.min)},
                    {"max", vector(summary.bounds.max)},
                    {"diagonal", jsonNumber(summary.bounds.diagonal())}}},
        {"mean_spacing", jsonNumber(summary.meanSpacing)},
        {"normals", cloud.hasNormals()},
        {"colors", cloud.hasColors()},
        {"int_attributes", intNames},
        {"float_attributes", floatNames},
        {"properties", properties},
        {"notes", summary.file.notes},
        {"labels", nullptr},
    };
    if (cloud.intAttributes.count("label")) {
        nlohmann::json counts = nlohmann::json::array();
        for (const auto& [label, count] : summary.labelCounts) counts.push_back({{"label", label}, {"points", count}});
        result["labels"] = {{"segments", summary.labelCounts.size()}, {"counts", counts}};
    }
    std::cout << result.dump(2) << '\n';
}

void runInfo(const InfoOptions& options)
{
    const auto threads = limitThreads(options.run.threads);
    ConsoleInterrupter interrupter(options.run.quiet);
    Summary summary;
    summary.cloud = readPointCloud(options.input, options.read, &summary.file, &interrupter);
    summary.bounds = computeBounds(summary.cloud);
    {
        ScopedOperation operation(&interrupter, "mean spacing");
        const NeighborIndex index(summary.cloud.positions);
        summary.meanSpacing = meanNearestNeighborDistance(index, summary.cloud.positions, &interrupter);
    }
    const auto label = summary.cloud.intAttributes.find("label");
    if (label != summary.cloud.intAttributes.end()) {
        for (std::int32_t value : label->second) ++summary.labelCounts[value];
    }
    if (options.json) printJson(options, summary);
    else printText(options, summary);
}

} // namespace

Command addInfoCommand(CLI::App& tool)
{
    auto options = std::make_shared<InfoOptions>();
    CLI::App* parser = tool.add_subcommand(
        "info", "Print a point cloud's point count, bounds, properties, segments and mean spacing");
    parser->add_option("input", options->input,
                       "Point cloud to describe (.ply .off .obj .pcd, or text: .xyz .txt .pts .csv .asc)")
        ->required();
    parser->add_flag("--json", options->json, "Print one JSON object on stdout instead of text");
    addReadOptions(*parser, options->read);
    addRunOptions(*parser, options->run);
    return {parser, [options] { runInfo(*options); }};
}

} // namespace vdbseg::cli
