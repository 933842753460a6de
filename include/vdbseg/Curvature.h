/// @file Curvature.h
/// @brief Principal curvatures of a point-sampled surface by the projection
///        method: normal curvatures measured along several tangent
///        directions, combined by Euler's formula
///        k(phi) = k1 cos^2(phi - theta) + k2 sin^2(phi - theta).
///
/// For each point p with unit normal n and a tangent direction t, the
/// neighbours that belong to direction t (those whose tangent-plane bearing
/// is closer to +-t than to any other direction) are projected orthogonally
/// onto the normal plane spanned by t and n, giving a plane curve through p.
/// Two estimators of that curve's normal curvature are provided:
///  - CurvatureMethod::Paper: three directions 60 degrees apart and the
///    paper's "revised PCA" value lambda0 / (lambda0 + lambda1) of the 2x2
///    covariance of the projected points: unsigned and scale-free (not in
///    1/world units); k1, k2 then follow by solving Euler's formula exactly;
///  - CurvatureMethod::Fit: a signed curvature in 1/world units per direction
///    from one weighted least-squares fit of the curves y = c + k_j x^2 / 2
///    (tangent to the tangent plane, one offset c shared by all directions:
///    the curves pass through p's projection onto the fitted surface rather
///    than through the noisy p itself), over 8 directions by default; Euler's
///    formula is then solved by weighted least squares.
/// See docs/geometry.md for the choices and their measured effect.
///
/// Sign convention: curvatures are positive where the surface bends away
/// from the normal, i.e. k1 = k2 = +1/R on a sphere of radius R with outward
/// normals (so that max(0, -k2) measures concavity).
#pragma once

#include <vdbseg/Interrupter.h>
#include <vdbseg/NeighborIndex.h>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vdbseg {

/// @brief Estimator of the normal curvature along one tangent direction.
enum class CurvatureMethod
{
    Paper, ///< revised PCA of the projected curve (unsigned, scale-free), 3 directions
    Fit,   ///< weighted least-squares curve fit (signed, 1/world units), 8 directions
};

/// @brief "paper" or "fit".
const char* curvatureMethodName(CurvatureMethod method);

/// @brief Parses "paper" or "fit".
/// @throw ParameterError for anything else
CurvatureMethod parseCurvatureMethod(const std::string& name);

/// @brief How curvatures are estimated.
struct CurvatureOptions
{
    CurvatureMethod method = CurvatureMethod::Fit;
    /// Tangent directions, evenly spread over 180 degrees; 0: the method's
    /// own count (3 for Paper, 8 for Fit). Paper takes 3 to 32, Fit 4 to 32.
    std::size_t directions = 0;
    /// Also return the principal directions.
    bool principalDirections = false;
    /// Fit only: also return the normal of the fitted surface at each point
    /// (PrincipalCurvatures::fittedNormals). The fit's shared slope corrects
    /// the PCA normal, which is the normal at the neighbours' centroid
    /// rather than at the point (on a torus: 0.03 instead of 0.5 degrees).
    bool fittedNormals = false;
};

/// @brief The number of tangent directions @a options estimate along: its
///        `directions`, or the method's own count when that is 0.
/// @throw ParameterError when the count is outside the method's range
std::size_t resolveDirectionCount(const CurvatureOptions& options);

/// @brief Principal curvatures of N points.
///
/// Units: 1/world units for CurvatureMethod::Fit; for CurvatureMethod::Paper
/// k1, k2 are scale-free revised-PCA values and K, H are formed from them in
/// the same way.
struct PrincipalCurvatures
{
    std::vector<float> k1;       ///< N values, k1 >= k2; 0 where degenerate
    std::vector<float> k2;       ///< N values
    std::vector<float> gaussian; ///< N values K = k1 k2
    std::vector<float> mean;     ///< N values H = (k1 + k2) / 2
    /// N unit tangent vectors along which the normal curvature is k1, or
    /// empty when not asked for; zero where degenerate.
    std::vector<Eigen::Vector3f> direction1;
    /// N unit tangent vectors normal x direction1, or empty.
    std::vector<Eigen::Vector3f> direction2;
    /// N unit normals of the fitted surface, on the side of the given
    /// normals, or empty (CurvatureOptions::fittedNormals); zero where
    /// degenerate. When present, the directions are tangent to them.
    std::vector<Eigen::Vector3f> fittedNormals;
    /// N flags: 1 where no curvature could be estimated (degenerate normal,
    /// or neighbours spread over fewer than three directions).
    std::vector<std::uint8_t> degenerate;
    std::size_t degenerateCount = 0; ///< points flagged degenerate
};

/// @brief Principal curvatures of every point by the projection method.
///        Parallel and deterministic.
/// @param positions   N points, world units
/// @param normals     N unit normals, consistently oriented (the sign of the
///                    curvatures follows them)
/// @param graph       neighbourhoods of the N points
/// @param degenerate  empty, or N flags of points to skip (e.g. NormalField::degenerate)
/// @throw ParameterError for a direction count the method does not accept
///        or inputs of inconsistent sizes
PrincipalCurvatures estimatePrincipalCurvatures(const std::vector<Eigen::Vector3f>& positions,
                                                const std::vector<Eigen::Vector3f>& normals,
                                                const NeighborGraph& graph,
                                                const std::vector<std::uint8_t>& degenerate,
                                                const CurvatureOptions& options = {},
                                                Interrupter* interrupter = nullptr);

} // namespace vdbseg
