// vdb_segment render: a PNG picture of a point cloud, coloured by segment,
// by a scalar property or by its own colours.
#include "Commands.h"

#include <vdbseg/Error.h>
#include <vdbseg/PointCloud.h>
#include <vdbseg/ReadPointCloud.h>
#include <vdbseg/Render.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>

namespace vdbseg::cli {

namespace {

struct RenderCommandOptions
{
    std::string inputPath;
    std::string outputPath;
    std::string color = "auto";
    std::string view = "30,20";
    std::string size = "1200x900";
    std::string background = "white";
    std::string up = "y";
    std::string range;
    std::string percentiles = "2,98";
    float pointScale = 1.f;
    float pointRadius = 0.f;
    float ambient = 0.25f;
    int supersampling = 2;
    RunOptions run;
};

/// "A<separator>B" as two numbers, for the option named @a option.
std::pair<float, float> parsePair(const std::string& text, char separator, const char* option)
{
    std::istringstream in(text);
    float first = 0.f, second = 0.f;
    char between = 0;
    if (!(in >> first >> between >> second) || between != separator || !in.eof() ||
        !std::isfinite(first) || !std::isfinite(second)) {
        throw ParameterError(std::string(option) + " '" + text + "': expected two numbers as A" +
                             separator + "B");
    }
    return {first, second};
}

std::string joinNames(const std::vector<std::string>& names)
{
    std::string joined;
    for (const std::string& name : names) joined += (joined.empty() ? "" : ", ") + name;
    return joined.empty() ? "none" : joined;
}

template <typename Attributes>
std::vector<std::string> attributeNames(const Attributes& attributes)
{
    std::vector<std::string> names;
    for (const auto& entry : attributes) names.push_back(entry.first);
    return names;
}

/// The float property --color curvature means: "curvature" itself, else the
/// first (alphabetically) whose name contains "curvature", e.g.
/// "mean_curvature".
const std::vector<float>* curvatureProperty(const PointCloud& cloud)
{
    const auto exact = cloud.floatAttributes.find("curvature");
    if (exact != cloud.floatAttributes.end()) return &exact->second;
    for (const auto& [name, values] : cloud.floatAttributes) {
        if (name.find("curvature") != std::string::npos) return &values;
    }
    return nullptr;
}

/// The ends of the colour map a float property is drawn with: fixed values
/// (--range) or percentiles of the values (--percentiles).
struct ColorMapEnds
{
    std::optional<ScalarRange> fixed;
    float lowPercentile, highPercentile;
};

/// Both options checked whatever --color draws, so that a bad one is an
/// error even when the colours turn out to need neither.
ColorMapEnds colorMapEnds(const RenderCommandOptions& options)
{
    std::optional<ScalarRange> fixed;
    if (!options.range.empty()) {
        const auto [low, high] = parsePair(options.range, ',', "--range");
        if (!(low < high)) throw ParameterError("--range '" + options.range + "': need LOW < HIGH");
        fixed = ScalarRange{low, high};
    }
    const auto [low, high] = parsePair(options.percentiles, ',', "--percentiles");
    try {
        checkPercentiles(low, high);
    } catch (const ParameterError&) {
        throw ParameterError("--percentiles '" + options.percentiles + "': need 0 <= LOW < HIGH <= 100");
    }
    return {fixed, low, high};
}

std::vector<Rgb> scalarColors(const std::vector<float>& values, const ColorMapEnds& ends)
{
    return colorsFromScalars(values, ends.fixed ? *ends.fixed
                                                : percentileRange(values, ends.lowPercentile, ends.highPercentile));
}

/// The colour of every point, as --color asks; @a description says what
/// was chosen.
std::vector<Rgb> pointColors(const PointCloud& cloud, const RenderCommandOptions& options,
                             const ColorMapEnds& ends, std::string& description)
{
    const std::string& path = options.inputPath;
    std::string mode = options.color;
    if (mode == "auto") {
        mode = cloud.intAttributes.count("label") ? "label" : cloud.hasColors() ? "rgb" : "none";
    }
    if (mode == "none") {
        description = "uniform grey";
        return {};
    }
    if (mode == "rgb") {
        if (!cloud.hasColors()) throw InputError(path + ": no colours (red, green, blue) to draw");
        description = "the cloud's colours";
        return cloud.colors;
    }
    if (mode == "curvature") {
        const std::vector<float>* curvature = curvatureProperty(cloud);
        if (curvature == nullptr) {
            throw InputError(path + ": no float property named like 'curvature' (float properties: " +
                             joinNames(attributeNames(cloud.floatAttributes)) + ")");
        }
        description = "curvature";
        return scalarColors(*curvature, ends);
    }
    if (const auto labels = cloud.intAttributes.find(mode); labels != cloud.intAttributes.end()) {
        description = "segments of property '" + mode + "'";
        return colorsFromLabels(labels->second);
    }
    if (const auto values = cloud.floatAttributes.find(mode); values != cloud.floatAttributes.end()) {
        description = "values of property '" + mode + "'";
        return scalarColors(values->second, ends);
    }
    throw InputError(path + ": no property '" + mode + "' to colour by (integer properties: " +
                     joinNames(attributeNames(cloud.intAttributes)) + "; float properties: " +
                     joinNames(attributeNames(cloud.floatAttributes)) + ")");
}

RenderOptions renderOptions(const RenderCommandOptions& options)
{
    RenderOptions render;
    const auto [width, height] = parsePair(options.size, 'x', "--size");
    if (width != std::floor(width) || height != std::floor(height)) {
        throw ParameterError("--size '" + options.size + "': expected whole pixels as WxH");
    }
    // Checked here, before the conversion to int, which would wrap.
    if (!(width >= 1.f && width <= kMaxImageSide && height >= 1.f && height <= kMaxImageSide)) {
        throw ParameterError("--size '" + options.size + "': width and height must be in 1.." +
                             std::to_string(kMaxImageSide));
    }
    render.width = static_cast<int>(width);
    render.height = static_cast<int>(height);
    const auto [azimuth, elevation] = parsePair(options.view, ',', "--view");
    render.view.azimuthDegrees = azimuth;
    render.view.elevationDegrees = elevation;
    render.view.up = options.up == "x" ? UpAxis::X : options.up == "z" ? UpAxis::Z : UpAxis::Y;
    render.background = options.background == "black" ? Rgb{0, 0, 0} : Rgb{255, 255, 255};
    render.pointScale = options.pointScale;
    render.pointRadius = options.pointRadius;
    render.ambient = options.ambient;
    render.supersampling = options.supersampling;
    return render;
}

void runRender(const RenderCommandOptions& options)
{
    const auto threadLimit = limitThreads(options.run.threads);
    ConsoleInterrupter interrupter(options.run.quiet);
    // Options first, so that a bad one fails before a long read.
    checkDistinctPaths({{"input", options.inputPath}}, {{"-o", options.outputPath}});
    checkWritableOutput(options.outputPath);
    const RenderOptions render = renderOptions(options);
    const ColorMapEnds ends = colorMapEnds(options);

    const PointCloud cloud = readPointCloud(options.inputPath, {}, nullptr, &interrupter);
    validatePointCloud(cloud, options.inputPath);
    std::string description;
    const std::vector<Rgb> colors = pointColors(cloud, options, ends, description);
    if (!options.run.quiet) {
        std::fprintf(stderr, "render: %zu points, colour by %s, normals %s\n", cloud.size(),
                     description.c_str(), cloud.hasNormals() ? "from the file" : "from depth");
    }
    const RgbImage image = renderPointCloud(cloud.positions, colors,
                                            cloud.hasNormals() ? cloud.normals
                                                               : std::vector<Eigen::Vector3f>{},
                                            render, &interrupter);
    writePng(image, options.outputPath);
}

} // namespace

Command addRenderCommand(CLI::App& tool)
{
    auto options = std::make_shared<RenderCommandOptions>();
    CLI::App* command = tool.add_subcommand(
        "render",
        "Draw a point cloud to a PNG: points splatted with a depth buffer, Lambert + ambient "
        "shading from the normals (or from the depth buffer without normals), orthographic "
        "camera around the bounding-box centre. See docs/evaluation.md.");
    command->add_option("input", options->inputPath, "Point cloud to draw")->required();
    command->add_option("-o,--output", options->outputPath, "PNG file to write (atomically)")
        ->required()
        ->check(nonEmptyPath());
    command
        ->add_option("--color", options->color,
                     "auto (label if present, else rgb, else none), label, curvature (property "
                     "'curvature' or the first named like it), rgb, none, or the name of any "
                     "integer (drawn as segments) or float (colour map) property")
        ->capture_default_str();
    command->add_option("--view", options->view,
                        "AZIMUTH,ELEVATION in degrees: turn around the up axis (0: looking "
                        "along -Z with Y up, along +Y with Z up) and height above the horizon "
                        "(-90..90)")
        ->capture_default_str();
    command->add_option("--up", options->up, "World axis drawn upwards")
        ->capture_default_str()
        ->check(CLI::IsMember({"x", "y", "z"}));
    command->add_option("--size", options->size, "Image size WIDTHxHEIGHT in pixels (1..16384)")
        ->capture_default_str();
    command->add_option("--background", options->background, "Background colour")
        ->capture_default_str()
        ->check(CLI::IsMember({"white", "black"}));
    command->add_option("--range", options->range,
                        "LOW,HIGH values at the two ends of the colour map (float properties); "
                        "default: the --percentiles of the values");
    command->add_option("--percentiles", options->percentiles,
                        "LOW,HIGH percentiles of the values at the two ends of the colour map, "
                        "so that outliers do not flatten it")
        ->capture_default_str();
    command->add_option("--point-scale", options->pointScale,
                        "Splat radius as a multiple of the mean point spacing")
        ->capture_default_str()
        ->check(positiveNumber());
    command->add_option("--point-radius", options->pointRadius,
                        "Splat radius in world units, instead of --point-scale (0: automatic)")
        ->capture_default_str()
        ->check(nonNegativeNumber());
    command->add_option("--ambient", options->ambient,
                        "Share of light independent of the normals, 0..1 (1: flat colours)")
        ->capture_default_str()
        ->check(numberIn(0.0, 1.0));
    command->add_option("--supersampling", options->supersampling,
                        "Samples per pixel along each axis, for anti-aliasing (1..4)")
        ->capture_default_str()
        ->check(CLI::Range(1, 4));
    addRunOptions(*command, options->run);
    return {command, [options] { runRender(*options); }};
}

} // namespace vdbseg::cli
