/// @file Render.h
/// @brief Pictures of point clouds: each point splatted as a screen-space
///        disc into a depth buffer, shaded by Lambert + ambient light from
///        its normal (or from the depth buffer when there are no normals),
///        coloured by label, by a scalar through a perceptual colour map, or
///        by the cloud's own colours; written as PNG.
///
/// The camera is orthographic: it orbits the centre of the bounding box at
/// a given azimuth and elevation and frames the projected points. Rendering
/// is parallel (TBB) and deterministic: the depth test keeps, per pixel, the
/// smallest (depth, point index) key, which does not depend on the order in
/// which threads splat the points.
#pragma once

#include <vdbseg/Interrupter.h>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace vdbseg {

/// @brief A colour: red, green, blue in 0..255 (sRGB).
using Rgb = std::array<std::uint8_t, 3>;

/// @brief An 8-bit RGB picture.
struct RgbImage
{
    int width = 0;
    int height = 0;
    /// width * height pixels, rows from top to bottom, 3 bytes each.
    std::vector<std::uint8_t> pixels;

    /// @brief The pixel in column @a x (from the left) and row @a y (from the top).
    Rgb at(int x, int y) const
    {
        const std::size_t i = 3 * (static_cast<std::size_t>(y) * width + x);
        return {pixels[i], pixels[i + 1], pixels[i + 2]};
    }
};

// ---------------------------------------------------------------------------
// Colours

/// @brief The grey of unlabeled points (label -1) and of non-finite scalars.
constexpr Rgb kUnlabeledColor{128, 128, 128};

/// @brief Colour of segment @a label in a fixed categorical palette of 64
///        colours (labels beyond repeat it, modulo 64); kUnlabeledColor for
///        negative labels.
///
/// The palette is built, not tabulated: starting from white, black and the
/// unlabeled grey, each next colour is the candidate (an sRGB grid, kept to
/// mid lightness and clear chroma so that shading stays visible) farthest
/// in OKLab from every colour already taken (greedy max-min, as Glasbey et
/// al. 2007). Labels 0, 1, 2... thus get the most distinct colours first.
Rgb labelColor(std::int32_t label);

/// @brief Perceptual sequential colour map, viridis-like: dark blue-violet
///        at 0, through teal and green, to light yellow at 1.
///
/// Computed in OKLCh: lightness rises linearly from 0.28 to 0.92 (so equal
/// steps in @a t look like equal steps), hue turns from 318 to 102 degrees,
/// chroma follows a gentle dip, reduced where needed to stay inside sRGB.
/// @param t  clamped to [0, 1]; NaN gives kUnlabeledColor
Rgb sequentialColor(float t);

/// @brief The value range a colour map spans.
struct ScalarRange
{
    float low = 0.f;
    float high = 1.f;
};

/// @brief Checks the percentiles percentileRange() takes.
/// @throw ParameterError unless 0 <= @a lowPercentile < @a highPercentile <= 100
void checkPercentiles(float lowPercentile, float highPercentile);

/// @brief Robust range of @a values: their @a lowPercentile and
///        @a highPercentile percentiles (nearest rank), ignoring non-finite
///        values, so that a few outliers do not squash the colour map.
/// @throw ParameterError unless 0 <= low < high <= 100
/// @return {0, 1} when no value is finite
ScalarRange percentileRange(const std::vector<float>& values, float lowPercentile = 2.f,
                            float highPercentile = 98.f);

/// @brief labelColor() of every label.
std::vector<Rgb> colorsFromLabels(const std::vector<std::int32_t>& labels);

/// @brief sequentialColor() of every value mapped linearly from @a range to
///        [0, 1] (values outside are clamped; non-finite ones are grey).
std::vector<Rgb> colorsFromScalars(const std::vector<float>& values, const ScalarRange& range);

// ---------------------------------------------------------------------------
// Camera

/// @brief Which world axis points up on screen.
enum class UpAxis { X, Y, Z };

/// @brief Where the camera looks from.
struct View
{
    /// Turn around the up axis, degrees. At 0 the camera looks along -Z with
    /// Y up, along +Y with Z up, along -Y with X up; positive values move it
    /// towards +X (Y or Z up) or +Z (X up).
    float azimuthDegrees = 30.f;
    /// Height above the horizontal plane, degrees in [-90, 90] (90: from
    /// straight above).
    float elevationDegrees = 20.f;
    UpAxis up = UpAxis::Y;
};

/// @brief An orthographic camera framed on a point set.
struct OrthographicCamera
{
    Eigen::Vector3f right = Eigen::Vector3f::UnitX();        ///< screen x, unit
    Eigen::Vector3f up = Eigen::Vector3f::UnitY();           ///< screen y, unit
    Eigen::Vector3f towardViewer = Eigen::Vector3f::UnitZ(); ///< unit, right x up
    Eigen::Vector3f target = Eigen::Vector3f::Zero(); ///< orbit centre, world units
    /// Camera-plane coordinates (along right, up; world units, relative to
    /// target) that land on the image centre.
    Eigen::Vector2f planeCenter = Eigen::Vector2f::Zero();
    float pixelsPerUnit = 1.f; ///< image pixels per world unit
    int width = 1;             ///< image size, pixels
    int height = 1;

    /// @brief Image position of @a p, in pixels: x to the right, y down,
    ///        pixel (i, j) covering [i, i+1) x [j, j+1).
    Eigen::Vector2f project(const Eigen::Vector3f& p) const;
    /// @brief Distance of @a p in front of the orbit centre's plane, world
    ///        units: smaller is nearer the viewer.
    float depth(const Eigen::Vector3f& p) const { return -(p - target).dot(towardViewer); }
};

/// @brief The camera that sees @a positions from @a view, centred on their
///        projection and scaled so that it fills the @a width x @a height
///        image but for a @a margin (fraction of each side).
/// @throw ParameterError for a non-positive size, a margin outside [0, 0.5)
///        or an elevation outside [-90, 90]
OrthographicCamera frameCamera(const std::vector<Eigen::Vector3f>& positions, int width,
                               int height, const View& view, float margin = 0.04f);

// ---------------------------------------------------------------------------
// Rendering

/// @brief Largest image width or height renderPointCloud() makes, pixels.
inline constexpr int kMaxImageSide = 16384;

/// @brief How to draw.
struct RenderOptions
{
    int width = 1200;  ///< output size, pixels, 1 .. kMaxImageSide
    int height = 900;
    View view;
    Rgb background{255, 255, 255};
    /// Splat radius in world units, the same for every point; 0 sizes each
    /// splat by the local spacing instead: the distance from the point to
    /// its third-nearest neighbour (as near as the first on a regular
    /// sampling, and wide enough to close the gaps of an uneven one), times
    /// pointScale.
    float pointRadius = 0.f;
    /// Multiplies the automatic splat radii (ignored with pointRadius > 0).
    float pointScale = 1.f;
    /// Light that reaches every point whatever its normal, in [0, 1];
    /// 1 draws flat colours. The rest comes from lightDirection, two-sided
    /// (|n.l|), since point normals are often not oriented.
    float ambient = 0.25f;
    /// Towards the light, in view coordinates (x right, y up, z toward the
    /// viewer; any length): by default from the viewer's upper left.
    Eigen::Vector3f lightDirection{-0.5f, 0.6f, 0.8f};
    /// Each output pixel averages supersampling x supersampling samples
    /// (anti-aliasing), 1 to 4.
    int supersampling = 2;
};

/// @brief Draws N points.
///
/// Points are splatted as screen-space discs of their splat radius (at
/// least the pixel they fall in, at most 32 output pixels) at their depth;
/// per pixel the nearest point wins. Shading uses @a normals
/// when given (non-finite or zero normals are lit as facing the viewer);
/// without them, each pixel's normal comes from a least-squares plane
/// through the depth buffer around it (pixels across a depth jump left
/// out), which shows the shape of any cloud without a normal estimation.
/// @param positions  N points, world units (N may be 0: background only)
/// @param colors     N colours, or empty for a uniform light grey
/// @param normals    N normals (any length, any orientation), or empty
/// @throw ParameterError for sizes that do not match N, or options outside
///        their ranges
RgbImage renderPointCloud(const std::vector<Eigen::Vector3f>& positions,
                          const std::vector<Rgb>& colors,
                          const std::vector<Eigen::Vector3f>& normals,
                          const RenderOptions& options, Interrupter* interrupter = nullptr);

/// @brief Writes @a image to @a path as an 8-bit RGB PNG (libpng, no time
///        stamp, so the same image gives the same bytes), through a
///        temporary file renamed into place.
/// @throw Error naming @a path when it cannot be written
void writePng(const RgbImage& image, const std::filesystem::path& path);

} // namespace vdbseg
