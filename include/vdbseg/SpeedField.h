/// @file SpeedField.h
/// @brief Which curvature drives the fronts, and the speed law that turns it
///        into a front speed (the paper's Eq. 8 and a robust variant).
///
/// The paper's speed is F = F_A + F_1 with F_1 = -F_A (|K*| - m) / (M - m):
/// full speed F_A where the curvature is low, zero at the highest. Here the
/// speed is written F = F_A s with the normalized speed
///     t = clamp((c - m) / (M - m), 0, 1),   s = max(floor, (1 - t)^p),
/// c the chosen curvature measure of the voxel. p = 1 and floor = 0 with m, M
/// the minimum and maximum over the front's narrow band is exactly Eq. 8.
#pragma once

#include <vdbseg/NeighborIndex.h>

#include <openvdb/openvdb.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace vdbseg {

/// @brief The per-point curvature measure c >= 0 that slows the fronts.
///        k1 >= k2 are the principal curvatures with outward normals (a
///        sphere of radius r has k1 = k2 = 1/r). Measures are made
///        dimensionless with a length scale R (curvatures times R, Gaussian
///        curvature times R^2), so that thresholds carry over between clouds.
enum class CurvatureMeasure
{
    Gaussian,   ///< |K| R^2 = |k1 k2| R^2 (the paper's choice); blind to straight creases
    Mean,       ///< |H| R = |k1 + k2| R / 2
    Curvedness, ///< sqrt((k1^2 + k2^2) / 2) R: every crease, but thin smooth parts too
    Concave,    ///< max(0, -k2) R: the minima rule, only concave creases stop fronts
    /// max(0, -k2 R - concave, k1 R - convex) with the offsets of
    /// CreaseOffsets: concave creases as in Concave and convex edges, both
    /// sharper than the smooth parts of a shape sampled at scale R
    /// (docs/segmentation.md).
    Crease,
};

/// @brief The two offsets of the Crease measure, dimensionless (curvatures
///        times R): the part of a bend that counts as smooth.
struct CreaseOffsets
{
    /// -k2 R below which a concave bend counts as smooth: concave creases
    /// between parts give -k2 R of 0.4 to 0.9, a drilled hole of radius 4 R
    /// gives 0.25 (docs/segmentation.md).
    float concave = 0.1f;
    /// k1 R below which a convex bend counts as smooth: sharp convex edges
    /// give k1 R of 0.8 to 1.2 at the default neighbourhoods, smooth convex
    /// parts (limbs, heads, cylinders) stay below 0.6.
    float convex = 0.5f;
};

/// @brief Checks that both offsets are finite and in [0, 2].
/// @throw ParameterError naming --crease-offsets when one is not
void validateCreaseOffsets(const CreaseOffsets& offsets);

/// @brief "gaussian", "mean", "curvedness", "concave" or "crease".
/// @throw ParameterError for any other name
CurvatureMeasure parseCurvatureMeasure(const std::string& name);

/// @brief The name parseCurvatureMeasure() accepts for @a measure.
const char* curvatureMeasureName(CurvatureMeasure measure);

/// @brief c for every point from its principal curvatures (N each, 1/world
///        units), dimensionless with the length @a scale (world units, > 0;
///        e.g. the neighbourhood radius of the curvature estimates).
/// @param offsets  used by CurvatureMeasure::Crease only
/// @throw ParameterError when the sizes differ, @a scale is not positive or
///        an offset is invalid (validateCreaseOffsets())
std::vector<float> computeCurvatureMeasure(CurvatureMeasure measure, const std::vector<float>& k1,
                                           const std::vector<float>& k2, float scale,
                                           const CreaseOffsets& offsets = {});

/// @brief Each value replaced by the maximum over itself and its neighbours
///        in @a graph closer than @a radius (a morphological dilation on the
///        points).
///
/// A crease is a barrier only where its measure is high all along it; a few
/// weak samples let a front through. Dilating the measure closes such gaps,
/// at the price of a wider zone left to the min cut, which places the
/// boundary inside it.
/// @param values  N values
/// @param graph   neighbourhoods of the N points (with distances)
/// @param radius  world units, >= 0 (0: values unchanged)
/// @throw ParameterError when the sizes differ or @a radius is negative
std::vector<float> dilatePointValues(const std::vector<float>& values, const NeighborGraph& graph,
                                     float radius);

/// @brief Where the speed law's m and M come from.
enum class SpeedNormalization
{
    /// The paper's rule: m and M are the minimum and maximum of the field over
    /// the voxels of the front's current narrow band, updated every step.
    Band,
    /// m and M are the low and high percentiles of the field over the whole
    /// shell, fixed for the run: single outliers cannot set the scale.
    Global,
    /// m and M are given values of the (dimensionless) measure: a shape with
    /// no crease at all runs at full speed everywhere, which no rule that
    /// ranks the field can do.
    Fixed,
};

/// @brief "band", "global" or "fixed".
/// @throw ParameterError for any other name
SpeedNormalization parseSpeedNormalization(const std::string& name);

/// @brief The name parseSpeedNormalization() accepts.
const char* speedNormalizationName(SpeedNormalization normalization);

/// @brief The speed law's parameters (see the file comment).
struct SpeedLaw
{
    SpeedNormalization normalization = SpeedNormalization::Fixed;
    float lowPercentile = 0.5f;  ///< m for Global, in [0, 1)
    float highPercentile = 0.9f; ///< M for Global, in (lowPercentile, 1]
    float lowValue = 0.05f;      ///< m for Fixed, >= 0
    float highValue = 0.25f;     ///< M for Fixed, > lowValue
    float exponent = 3.f;        ///< p >= 0.1; 1 is the paper's linear law
    float floor = 0.f;           ///< minimum normalized speed in [0, 1)
};

/// @brief Checks every field of @a law.
/// @throw ParameterError naming the first invalid parameter
void validateSpeedLaw(const SpeedLaw& law);

/// @brief The normalized speed s in [floor, 1] of a voxel of curvature @a c.
inline float normalizedSpeed(float c, float m, float M, const SpeedLaw& law)
{
    const float range = M - m;
    float t = range > 0.f ? (c - m) / range : (c > m ? 1.f : 0.f);
    t = t < 0.f ? 0.f : (t > 1.f ? 1.f : t);
    const float base = 1.f - t;
    const float s = law.exponent == 1.f ? base : std::pow(base, law.exponent);
    return s > law.floor ? s : law.floor;
}

/// @brief m and M of the Global rule: the @a low and @a high quantiles of the
///        active voxel values of @a field (exact order statistics).
std::pair<float, float> fieldQuantiles(const openvdb::FloatGrid& field, float low, float high);

/// @brief The normalized speed of every voxel of @a curvature under @a law
///        with the given m and M; same topology and transform.
openvdb::FloatGrid::Ptr buildSpeedGrid(const openvdb::FloatGrid& curvature, const SpeedLaw& law,
                                       float m, float M);

} // namespace vdbseg
