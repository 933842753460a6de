/// @file FeatureNormals.h
/// @brief Normals that do not smear across sharp edges, for the boundary cut.
///
/// A PCA normal averages over its whole neighbourhood, so within a
/// neighbourhood radius of a sharp edge it tilts from one face's normal to
/// the other's. The boundary cut (BoundaryCut.h, paper Eq. 15) places its
/// cut where neighbouring normals differ most; over such a ramp they differ
/// about equally everywhere, and the cut may fall anywhere in it.
///
/// Feature normals replace each point's normal by the normal of the flattest
/// neighbourhood among its own and its neighbours' that still passes through
/// it: the candidate q (the point itself or one of its k nearest) minimising
///
///     score(q) = v_q + w (n_q . (p - q) / h)^2,
///
/// v_q Pauly's surface variation of q's k-neighbourhood, n_q its PCA normal,
/// h the mean point spacing and w = planeResidualWeight. Near an edge, a
/// point of face A has flat neighbours on A (planes through it) and flat
/// neighbours on B (planes that miss it by its distance to the edge), so it
/// takes A's normal and the ramp becomes a step at the edge. On smooth
/// surfaces the flattest neighbourhood is close by and the normal barely
/// changes. See docs/boundary-cut.md for the measured effect.
#pragma once

#include <vdbseg/Interrupter.h>
#include <vdbseg/NeighborIndex.h>

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace vdbseg {

/// @brief Parameters of estimateFeatureNormals().
struct FeatureNormalOptions
{
    /// Neighbours of each PCA neighbourhood and candidates per point (>= 3).
    std::size_t neighbors = 16;
    /// w: how much a candidate plane may miss the point, relative to how
    /// flat it is (>= 0; 0 ignores the residual and takes the flattest).
    float planeResidualWeight = 0.1f;
};

/// @brief Edge-preserving normals of N points (see the file comment).
/// @param positions         N points, world units
/// @param index             built over @a positions (the caller's, so that
///                          the pipeline builds its k-d tree once)
/// @param orientedNormals   N unit normals giving the sign of the result (the
///                          geometry stage's oriented normals); where a
///                          neighbourhood is degenerate this normal is kept
/// @param meanSpacing       h, world units (> 0)
/// @return N unit normals, each on the side of its oriented normal. Parallel;
///         the result does not depend on the thread count.
/// @throw ParameterError on invalid options, spacing or sizes
std::vector<Eigen::Vector3f> estimateFeatureNormals(
    const std::vector<Eigen::Vector3f>& positions, const NeighborIndex& index,
    const std::vector<Eigen::Vector3f>& orientedNormals, float meanSpacing,
    const FeatureNormalOptions& options = {}, Interrupter* interrupter = nullptr);

/// @brief The same from an existing neighbour graph: each point's
///        neighbourhood is the first options.neighbors entries of its row
///        (fewer where the row is shorter), which are its nearest when the
///        rows list closest first, as the library's graphs do. The pipeline
///        passes the geometry stage's graph, so no neighbour search is run
///        again (docs/segmentation.md, "Normals of the cut").
/// @param neighbors  N rows over @a positions, closest first, never the point
///                   itself (e.g. SurfaceGeometry::neighbors)
/// @throw ParameterError on invalid options, spacing or sizes
std::vector<Eigen::Vector3f> estimateFeatureNormals(
    const std::vector<Eigen::Vector3f>& positions, const NeighborGraph& neighbors,
    const std::vector<Eigen::Vector3f>& orientedNormals, float meanSpacing,
    const FeatureNormalOptions& options = {}, Interrupter* interrupter = nullptr);

} // namespace vdbseg
