#include <vdbseg/SpeedField.h>

#include <vdbseg/Error.h>

#include <openvdb/tree/LeafManager.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace vdbseg {

CurvatureMeasure parseCurvatureMeasure(const std::string& name)
{
    if (name == "gaussian") return CurvatureMeasure::Gaussian;
    if (name == "mean") return CurvatureMeasure::Mean;
    if (name == "curvedness") return CurvatureMeasure::Curvedness;
    if (name == "concave") return CurvatureMeasure::Concave;
    if (name == "crease") return CurvatureMeasure::Crease;
    throw ParameterError("unknown curvature measure '" + name +
                         "' (use gaussian, mean, curvedness, concave or crease)");
}

const char* curvatureMeasureName(CurvatureMeasure measure)
{
    switch (measure) {
    case CurvatureMeasure::Gaussian: return "gaussian";
    case CurvatureMeasure::Mean: return "mean";
    case CurvatureMeasure::Curvedness: return "curvedness";
    case CurvatureMeasure::Concave: return "concave";
    case CurvatureMeasure::Crease: return "crease";
    }
    return "unknown";
}

void validateCreaseOffsets(const CreaseOffsets& offsets)
{
    if (!(offsets.concave >= 0.f && offsets.concave <= 2.f && offsets.convex >= 0.f &&
          offsets.convex <= 2.f)) {
        throw ParameterError("--crease-offsets must be two numbers in [0, 2] (concave, convex)");
    }
}

std::vector<float> computeCurvatureMeasure(CurvatureMeasure measure, const std::vector<float>& k1,
                                           const std::vector<float>& k2, float scale,
                                           const CreaseOffsets& offsets)
{
    if (k1.size() != k2.size()) {
        throw ParameterError("computeCurvatureMeasure: " + std::to_string(k1.size()) +
                             " values of k1 but " + std::to_string(k2.size()) + " of k2");
    }
    if (!(scale > 0.f) || !std::isfinite(scale)) {
        throw ParameterError("computeCurvatureMeasure: the length scale must be positive");
    }
    validateCreaseOffsets(offsets);
    std::vector<float> c(k1.size());
    for (std::size_t i = 0; i < k1.size(); ++i) {
        const float a = std::max(k1[i], k2[i]) * scale, b = std::min(k1[i], k2[i]) * scale;
        switch (measure) {
        case CurvatureMeasure::Gaussian: c[i] = std::fabs(a * b); break;
        case CurvatureMeasure::Mean: c[i] = 0.5f * std::fabs(a + b); break;
        case CurvatureMeasure::Curvedness: c[i] = std::sqrt(0.5f * (a * a + b * b)); break;
        case CurvatureMeasure::Concave: c[i] = std::max(0.f, -b); break;
        case CurvatureMeasure::Crease:
            c[i] = std::max({0.f, -b - offsets.concave, a - offsets.convex});
            break;
        }
    }
    return c;
}

std::vector<float> dilatePointValues(const std::vector<float>& values, const NeighborGraph& graph,
                                     float radius)
{
    if (graph.size() != values.size()) {
        throw ParameterError("dilatePointValues: " + std::to_string(values.size()) +
                             " values for a graph of " + std::to_string(graph.size()) + " points");
    }
    if (!(radius >= 0.f) || !std::isfinite(radius)) {
        throw ParameterError("the measure dilation radius must be a non-negative number");
    }
    std::vector<float> dilated(values.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, values.size(), 4096),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
            float m = values[i];
            for (std::size_t e = graph.offsets[i]; e < graph.offsets[i + 1]; ++e) {
                if (graph.distances[e] <= radius) m = std::max(m, values[graph.indices[e]]);
            }
            dilated[i] = m;
        }
    });
    return dilated;
}

SpeedNormalization parseSpeedNormalization(const std::string& name)
{
    if (name == "band") return SpeedNormalization::Band;
    if (name == "global") return SpeedNormalization::Global;
    if (name == "fixed") return SpeedNormalization::Fixed;
    throw ParameterError("unknown speed normalization '" + name + "' (use band, global or fixed)");
}

const char* speedNormalizationName(SpeedNormalization normalization)
{
    switch (normalization) {
    case SpeedNormalization::Band: return "band";
    case SpeedNormalization::Global: return "global";
    case SpeedNormalization::Fixed: return "fixed";
    }
    return "unknown";
}

void validateSpeedLaw(const SpeedLaw& law)
{
    if (!(law.lowPercentile >= 0.f && law.lowPercentile < 1.f)) {
        throw ParameterError("the low speed percentile must be in [0, 1)");
    }
    if (!(law.highPercentile > law.lowPercentile && law.highPercentile <= 1.f)) {
        throw ParameterError("the high speed percentile must be in (low percentile, 1]");
    }
    if (!(law.lowValue >= 0.f && law.highValue > law.lowValue && std::isfinite(law.highValue))) {
        throw ParameterError("the fixed speed thresholds must satisfy 0 <= low < high");
    }
    if (!(law.exponent >= 0.1f && law.exponent <= 16.f)) {
        throw ParameterError("--speed-exponent must be in [0.1, 16]");
    }
    if (!(law.floor >= 0.f && law.floor < 1.f)) {
        throw ParameterError("--speed-floor must be in [0, 1)");
    }
}

std::pair<float, float> fieldQuantiles(const openvdb::FloatGrid& field, float low, float high)
{
    std::vector<float> values;
    values.reserve(field.activeVoxelCount());
    for (auto voxel = field.cbeginValueOn(); voxel; ++voxel) values.push_back(*voxel);
    if (values.empty()) return {0.f, 0.f};
    const auto quantile = [&values](float q) {
        const auto rank = static_cast<std::size_t>(
            std::lround(q * static_cast<float>(values.size() - 1)));
        std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(rank),
                         values.end());
        return values[rank];
    };
    const float m = quantile(low);
    const float M = quantile(high);
    return {m, M};
}

openvdb::FloatGrid::Ptr buildSpeedGrid(const openvdb::FloatGrid& curvature, const SpeedLaw& law,
                                       float m, float M)
{
    validateSpeedLaw(law);
    openvdb::FloatGrid::Ptr speed = curvature.deepCopy();
    speed->setName("speed");
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(speed->tree());
    tbb::parallel_for(leaves.leafRange(), [&](const auto& range) {
        for (auto leaf = range.begin(); leaf; ++leaf) {
            for (auto voxel = leaf->beginValueOn(); voxel; ++voxel) {
                voxel.setValue(normalizedSpeed(*voxel, m, M, law));
            }
        }
    });
    return speed;
}

} // namespace vdbseg
