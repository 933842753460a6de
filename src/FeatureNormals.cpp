#include <vdbseg/FeatureNormals.h>

#include <vdbseg/Error.h>
#include <vdbseg/Normals.h>

#include "GeometryKernels.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace vdbseg {

namespace {

void requireValid(std::size_t points, const std::vector<Eigen::Vector3f>& orientedNormals,
                  float meanSpacing, const FeatureNormalOptions& options)
{
    if (orientedNormals.size() != points) {
        throw ParameterError("feature normals: " + std::to_string(orientedNormals.size()) +
                             " oriented normals for " + std::to_string(points) + " points");
    }
    if (options.neighbors < 3) throw ParameterError("feature normals: neighbors must be >= 3");
    if (!(options.planeResidualWeight >= 0.f) || !std::isfinite(options.planeResidualWeight)) {
        throw ParameterError("feature normals: planeResidualWeight must be finite and >= 0");
    }
    if (!(meanSpacing > 0.f) || !std::isfinite(meanSpacing)) {
        throw ParameterError("feature normals: mean spacing must be finite and > 0");
    }
}

} // namespace

std::vector<Eigen::Vector3f> estimateFeatureNormals(
    const std::vector<Eigen::Vector3f>& positions, const NeighborIndex& index,
    const std::vector<Eigen::Vector3f>& orientedNormals, float meanSpacing,
    const FeatureNormalOptions& options, Interrupter* interrupter)
{
    requireValid(positions.size(), orientedNormals, meanSpacing, options);
    if (index.size() != positions.size()) {
        throw ParameterError("feature normals: the k-d tree holds " + std::to_string(index.size()) +
                             " points, not the " + std::to_string(positions.size()) + " given");
    }
    if (positions.empty()) return {};
    const NeighborGraph graph = computeKNearestGraph(index, positions, options.neighbors, interrupter);
    return estimateFeatureNormals(positions, graph, orientedNormals, meanSpacing, options, interrupter);
}

std::vector<Eigen::Vector3f> estimateFeatureNormals(
    const std::vector<Eigen::Vector3f>& positions, const NeighborGraph& neighbors,
    const std::vector<Eigen::Vector3f>& orientedNormals, float meanSpacing,
    const FeatureNormalOptions& options, Interrupter* interrupter)
{
    requireValid(positions.size(), orientedNormals, meanSpacing, options);
    if (neighbors.size() != positions.size()) {
        throw ParameterError("feature normals: the neighbour graph has " +
                             std::to_string(neighbors.size()) + " rows for " +
                             std::to_string(positions.size()) + " points");
    }
    if (positions.empty()) return {};

    ScopedOperation operation(interrupter, "feature normals");
    const std::size_t n = positions.size();
    const auto rowEnd = [&](std::size_t p) {
        return neighbors.offsets[p] + std::min(neighbors.degree(p), options.neighbors);
    };
    NormalOptions pcaOptions;
    pcaOptions.minNeighbors = 3;
    std::vector<detail::PcaResult> pca(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        checkInterrupt(interrupter);
        for (std::size_t p = range.begin(); p != range.end(); ++p) {
            pca[p] = detail::pcaNormal(positions, p, neighbors.indices.data() + neighbors.offsets[p],
                                       rowEnd(p) - neighbors.offsets[p], pcaOptions);
        }
    });

    const float inverseSpacing = 1.f / meanSpacing;
    std::vector<Eigen::Vector3f> result(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        checkInterrupt(interrupter);
        for (std::size_t p = range.begin(); p != range.end(); ++p) {
            float bestScore = std::numeric_limits<float>::infinity();
            std::size_t best = p;
            const auto consider = [&](std::size_t q) {
                if (pca[q].degenerate) return;
                const float residual =
                    pca[q].normal.dot(positions[p] - positions[q]) * inverseSpacing;
                const float score =
                    pca[q].surfaceVariation + options.planeResidualWeight * residual * residual;
                if (score < bestScore) {
                    bestScore = score;
                    best = q;
                }
            };
            consider(p);
            for (std::size_t e = neighbors.offsets[p]; e < rowEnd(p); ++e) consider(neighbors.indices[e]);
            if (!std::isfinite(bestScore)) {
                result[p] = orientedNormals[p];
                continue;
            }
            const Eigen::Vector3f& normal = pca[best].normal;
            result[p] = normal.dot(orientedNormals[p]) < 0.f ? Eigen::Vector3f(-normal) : normal;
        }
    });
    return result;
}

} // namespace vdbseg
