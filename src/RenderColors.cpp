// Colours of Render.h: the categorical label palette, the sequential colour
// map and robust scalar ranges.
#include <vdbseg/Render.h>

#include "ColorSpace.h"

#include <vdbseg/Error.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace vdbseg {

namespace {

constexpr std::size_t kPaletteSize = 64;

std::array<Rgb, kPaletteSize> buildPalette()
{
    // Candidates: an sRGB grid of 16 levels per channel, kept to mid
    // lightness (shading must stay visible, and the colours must stand out
    // from white and black backgrounds) and clear chroma (apart from grey).
    std::vector<Rgb> candidates;
    std::vector<Eigen::Vector3f> labs;
    for (int r = 0; r < 256; r += 17) {
        for (int g = 0; g < 256; g += 17) {
            for (int b = 0; b < 256; b += 17) {
                const Rgb rgb{static_cast<std::uint8_t>(r), static_cast<std::uint8_t>(g),
                              static_cast<std::uint8_t>(b)};
                const Eigen::Vector3f lab = color::linearToOklab(color::toLinear(rgb));
                const float chroma = std::hypot(lab[1], lab[2]);
                if (lab[0] >= 0.5f && lab[0] <= 0.85f && chroma >= 0.08f && chroma <= 0.22f) {
                    candidates.push_back(rgb);
                    labs.push_back(lab);
                }
            }
        }
    }
    // Greedy max-min: each pick is the candidate farthest from all colours
    // already in use, the backgrounds and the unlabeled grey included.
    std::vector<float> nearest(candidates.size(), std::numeric_limits<float>::max());
    const auto take = [&](const Eigen::Vector3f& lab) {
        for (std::size_t c = 0; c < candidates.size(); ++c) {
            nearest[c] = std::min(nearest[c], (labs[c] - lab).norm());
        }
    };
    for (const Rgb& used : {Rgb{255, 255, 255}, Rgb{0, 0, 0}, kUnlabeledColor}) {
        take(color::linearToOklab(color::toLinear(used)));
    }
    std::array<Rgb, kPaletteSize> palette{};
    for (Rgb& entry : palette) {
        const auto farthest = std::max_element(nearest.begin(), nearest.end());
        const std::size_t best = static_cast<std::size_t>(farthest - nearest.begin());
        entry = candidates[best];
        take(labs[best]);
    }
    return palette;
}

} // namespace

Rgb labelColor(std::int32_t label)
{
    static const std::array<Rgb, kPaletteSize> palette = buildPalette();
    if (label < 0) return kUnlabeledColor;
    return palette[static_cast<std::size_t>(label) % kPaletteSize];
}

Rgb sequentialColor(float t)
{
    if (std::isnan(t)) return kUnlabeledColor;
    t = std::clamp(t, 0.f, 1.f);
    const float lightness = 0.28f + 0.64f * t;
    const float hue = (318.f - 216.f * t) * static_cast<float>(M_PI) / 180.f;
    float chroma = 0.14f - 0.24f * t + 0.29f * t * t;
    const auto linearAt = [&](float c) {
        return color::oklabToLinear({lightness, c * std::cos(hue), c * std::sin(hue)});
    };
    const auto inGamut = [](const Eigen::Vector3f& rgb) {
        return rgb.minCoeff() >= 0.f && rgb.maxCoeff() <= 1.f;
    };
    if (!inGamut(linearAt(chroma))) {
        // Keep lightness and hue, lose chroma: bisect for the gamut edge.
        float inside = 0.f, outside = chroma;
        for (int i = 0; i < 24; ++i) {
            const float middle = (inside + outside) / 2;
            (inGamut(linearAt(middle)) ? inside : outside) = middle;
        }
        chroma = inside;
    }
    return color::fromLinear(linearAt(chroma));
}

void checkPercentiles(float lowPercentile, float highPercentile)
{
    if (!(lowPercentile >= 0.f && lowPercentile < highPercentile && highPercentile <= 100.f)) {
        throw ParameterError("percentile range " + std::to_string(lowPercentile) + ", " +
                             std::to_string(highPercentile) +
                             ": need 0 <= low < high <= 100");
    }
}

ScalarRange percentileRange(const std::vector<float>& values, float lowPercentile,
                            float highPercentile)
{
    checkPercentiles(lowPercentile, highPercentile);
    std::vector<float> finite;
    finite.reserve(values.size());
    for (const float v : values) {
        if (std::isfinite(v)) finite.push_back(v);
    }
    if (finite.empty()) return {};
    const auto rank = [&](float percentile) {
        const double position = std::ceil(percentile / 100.0 * finite.size()) - 1.0;
        return static_cast<std::size_t>(std::clamp(position, 0.0, finite.size() - 1.0));
    };
    ScalarRange range;
    const std::size_t low = rank(lowPercentile), high = rank(highPercentile);
    std::nth_element(finite.begin(), finite.begin() + low, finite.end());
    range.low = finite[low];
    std::nth_element(finite.begin() + low, finite.begin() + high, finite.end());
    range.high = finite[high];
    return range;
}

std::vector<Rgb> colorsFromLabels(const std::vector<std::int32_t>& labels)
{
    std::vector<Rgb> colors(labels.size());
    std::transform(labels.begin(), labels.end(), colors.begin(), labelColor);
    return colors;
}

std::vector<Rgb> colorsFromScalars(const std::vector<float>& values, const ScalarRange& range)
{
    // The map sampled finely enough that neighbouring entries differ by at
    // most one level of 255: millions of points then cost a lookup each.
    constexpr int kSteps = 1024;
    static const std::vector<Rgb> table = [] {
        std::vector<Rgb> entries(kSteps);
        for (int i = 0; i < kSteps; ++i) entries[i] = sequentialColor(i / float(kSteps - 1));
        return entries;
    }();
    const float span = range.high - range.low;
    std::vector<Rgb> colors(values.size());
    std::transform(values.begin(), values.end(), colors.begin(), [&](float v) {
        if (!std::isfinite(v)) return kUnlabeledColor;
        // A constant field sits in the middle of the map.
        const float t = span > 0.f ? std::clamp((v - range.low) / span, 0.f, 1.f) : 0.5f;
        return table[static_cast<std::size_t>(std::lround(t * (kSteps - 1)))];
    });
    return colors;
}

} // namespace vdbseg
