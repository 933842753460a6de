#include <vdbseg/Curvature.h>

#include "CurvatureDetail.h"
#include "GeometryKernels.h"

#include <vdbseg/Error.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace vdbseg {

namespace {

constexpr std::size_t kMaxDirections = 32;
constexpr double kPi = 3.14159265358979323846;

/// The tangent directions phi_j = pi j / m, as unit vectors (cos phi_j,
/// sin phi_j) and doubled-angle vectors (cos 2 phi_j, sin 2 phi_j), the
/// nominal rows of Euler's formula.
struct Directions
{
    std::size_t count = 0;
    std::array<float, kMaxDirections> cosine{}, sine{};
    std::array<float, kMaxDirections> cosine2{}, sine2{};
    float sectorScale;

    explicit Directions(std::size_t m) : count(m), sectorScale(float(m) / 3.14159265f)
    {
        for (std::size_t j = 0; j < m; ++j) {
            const double phi = kPi * double(j) / double(m);
            cosine[j] = float(std::cos(phi));
            sine[j] = float(std::sin(phi));
            cosine2[j] = float(std::cos(2 * phi));
            sine2[j] = float(std::sin(2 * phi));
        }
    }

    /// The direction whose line (+-t_j) is nearest to the tangent offset
    /// (x, z): round(m psi / pi) mod m for the bearing psi = atan2(z, x).
    /// The bearing comes from a polynomial arctangent (error below 0.004
    /// rad): only which sector a neighbour falls in depends on it, and the
    /// fit is exact whatever the sectors (see FitEstimator).
    std::size_t sector(float x, float z) const
    {
        const float ax = std::abs(x), az = std::abs(z);
        const float ratio = std::min(ax, az) / std::max(ax, az);
        float angle = ratio * (0.78539816f + 0.2732f * (1.f - ratio)); // atan(ratio)
        if (az > ax) angle = 1.57079633f - angle;
        if (x < 0.f) angle = 3.14159265f - angle;
        if (z < 0.f) angle = -angle;
        // angle in [-pi, pi]: shifted by one turn, the rounding is a truncation.
        const auto j = static_cast<std::size_t>(angle * sectorScale + float(count) + 0.5f);
        return j >= 2 * count ? j - 2 * count : j >= count ? j - count : j;
    }
};

/// One neighbour in p's local frame.
struct LocalPoint
{
    float x, z;   ///< tangent coordinates along frame.u, frame.v
    float height; ///< signed distance to the tangent plane, positive against the normal
};

/// Inverse of a symmetric positive definite 3x3 matrix by its adjugate.
/// False when it is numerically singular: a determinant below 1e-10 of the
/// product of the diagonal, a test that does not depend on the units of the
/// unknowns.
bool invertPositiveDefinite(const Eigen::Matrix3d& m, Eigen::Matrix3d& inverse)
{
    const double diagonal = m(0, 0) * m(1, 1) * m(2, 2);
    if (!(diagonal > 0.0)) return false;
    Eigen::Matrix3d adjugate;
    adjugate(0, 0) = m(1, 1) * m(2, 2) - m(1, 2) * m(1, 2);
    adjugate(0, 1) = m(0, 2) * m(1, 2) - m(0, 1) * m(2, 2);
    adjugate(0, 2) = m(0, 1) * m(1, 2) - m(0, 2) * m(1, 1);
    adjugate(1, 1) = m(0, 0) * m(2, 2) - m(0, 2) * m(0, 2);
    adjugate(1, 2) = m(0, 1) * m(0, 2) - m(0, 0) * m(1, 2);
    adjugate(2, 2) = m(0, 0) * m(1, 1) - m(0, 1) * m(0, 1);
    adjugate(1, 0) = adjugate(0, 1), adjugate(2, 0) = adjugate(0, 2), adjugate(2, 1) = adjugate(1, 2);
    const double determinant =
        m(0, 0) * adjugate(0, 0) + m(0, 1) * adjugate(1, 0) + m(0, 2) * adjugate(2, 0);
    if (!(determinant > 1e-10 * diagonal)) return false;
    inverse = adjugate / determinant;
    return inverse.allFinite();
}

/// Solves the weighted least squares of Euler's formula written as
/// k_j = mean * r_j0 + cos2 * r_j1 + sin2 * r_j2 over the directions j
/// (rows r_j, weights w_j). Returns false when the directions do not
/// determine the three unknowns.
class EulerLeastSquares
{
public:
    void add(const Eigen::Vector3d& row, double value, double weight)
    {
        const Eigen::Vector3d weighted = weight * row;
        mNormal.noalias() += weighted * row.transpose();
        mRight += value * weighted;
        ++mRows;
    }

    bool solve(Eigen::Vector3d& solution) const
    {
        Eigen::Matrix3d inverse;
        if (mRows < 3 || !invertPositiveDefinite(mNormal, inverse)) return false;
        solution = inverse * mRight;
        return solution.allFinite();
    }

private:
    Eigen::Matrix3d mNormal = Eigen::Matrix3d::Zero();
    Eigen::Vector3d mRight = Eigen::Vector3d::Zero();
    std::size_t mRows = 0;
};

/// The `fit` estimator at one point. Per direction j, the neighbours q of
/// that direction give g_q = (t_j . (q - p))^2 / 2 (their orthogonal
/// projection onto the normal plane) and heights y_q; one weighted
/// least-squares fit of the curves y = c + s . (x, z) + k_j g over all
/// directions at once gives the k_j. The offset c and the slope s are shared
/// by all directions: the curves pass through the same point (p's projection
/// onto the fitted surface, not the noisy p itself) and are tangent to the
/// same plane (the fitted tangent plane, not the PCA plane, whose normal is
/// the normal at the neighbours' centroid rather than at p).
///
/// Euler's formula is then fitted with the rows each k_j really measures:
/// for a quadric y = h k(psi) with h = |tangent offset|^2 / 2, the fitted
/// k_j is a fixed linear combination of k(psi_q) over the neighbours, i.e. of
/// (mean, cos2, sin2), whatever the spread of bearings psi_q inside the
/// direction's sector. Using those exact rows instead of (1, cos 2 phi_j,
/// sin 2 phi_j) removes the bias of the sector width (about 1 % of H on a
/// sphere with 8 directions), so the result is exact on any quadric.
class FitEstimator
{
public:
    explicit FitEstimator(const Directions& directions) : mDirections(directions) {}

    /// Takes the @a count neighbours in p's frame (p itself is accounted for
    /// in solve()). One loop with the sums in local variables: as members
    /// they would be stored and reloaded for every neighbour.
    void accumulate(const LocalPoint* points, std::size_t count)
    {
        std::fill_n(mSectors.begin(), mDirections.count, Sector{});
        double sx = 0, sz = 0, sxx = 0, sxz = 0, szz = 0, sy = 0, sxy = 0, szy = 0;
        double sxxx = 0, sxxz = 0, sxzz = 0, szzz = 0;
        for (std::size_t e = 0; e < count; ++e) {
            const LocalPoint& q = points[e];
            const double x = q.x, z = q.z, y = q.height;
            const double xx = x * x, zz = z * z, xz = x * z;
            sx += x, sz += z, sxx += xx, sxz += xz, szz += zz;
            sy += y, sxy += x * y, szy += z * y;
            sxxx += xx * x, sxxz += xx * z, sxzz += x * zz, szzz += zz * z;
            if (!(xx + zz > 0.0)) continue; // a duplicate of p informs the offset only
            const std::size_t j = mDirections.sector(q.x, q.z);
            const double along = x * mDirections.cosine[j] + z * mDirections.sine[j];
            const double g = 0.5 * along * along;
            Sector& s = mSectors[j];
            s.gg += g * g, s.gy += g * y;
            s.g += g, s.gx += g * x, s.gz += g * z;
            // g h (1, cos 2psi, sin 2psi) with h = rho^2 / 2: h cos 2psi =
            // (x^2 - z^2) / 2 and h sin 2psi = x z, so no bearing is computed.
            s.gh += g * 0.5 * (xx + zz), s.ghc += g * 0.5 * (xx - zz), s.ghs += g * xz;
        }
        mMoments = Moments{double(count), sx, sz, sxx, sxz, szz, sy, sxy, szy, sxxx, sxxz, sxzz, szzz};
    }

    /// Mean, cos2, sin2 of the normal-curvature function, and the slope of
    /// the fitted surface at p along (u, v).
    bool solve(Eigen::Vector3d& euler, Eigen::Vector2d& slope) const
    {
        // With a = (1, x, z): S_aa, S_ay and the response of S_ay to a
        // quadric, sum h a (1, cos 2psi, sin 2psi)^T, over p and all
        // neighbours (p contributes only to the count).
        const Moments& m = mMoments;
        Eigen::Matrix3d reduced;
        reduced << m.count + 1.0, m.x, m.z, m.x, m.xx, m.xz, m.z, m.xz, m.zz;
        Eigen::Vector3d right(m.y, m.xy, m.zy);
        Eigen::Matrix3d response;
        response << 0.5 * (m.xx + m.zz), 0.5 * (m.xx - m.zz), m.xz,
                    0.5 * (m.xxx + m.xzz), 0.5 * (m.xxx - m.xzz), m.xxz,
                    0.5 * (m.xxz + m.zzz), 0.5 * (m.xxz - m.zzz), m.xzz;
        // Eliminating the k_j from the normal equations leaves the shared
        // unknowns (c, s) alone: M (c, s) = b with
        // M = S_aa - sum_j S_ga,j S_ga,j^T / gg_j, b = S_ay - sum_j S_ga,j gy_j / gg_j.
        for (std::size_t j = 0; j < mDirections.count; ++j) {
            const Sector& s = mSectors[j];
            if (!(s.gg > 0.0)) continue;
            const Eigen::Vector3d ga(s.g, s.gx, s.gz);
            const Eigen::Vector3d scaled = ga / s.gg;
            reduced.noalias() -= scaled * ga.transpose();
            right -= s.gy * scaled;
            response.noalias() -= scaled * Eigen::RowVector3d(s.gh, s.ghc, s.ghs);
        }
        Eigen::Matrix3d inverse;
        if (!invertPositiveDefinite(reduced, inverse)) return false;
        const Eigen::Vector3d shared = inverse * right;
        // How the fitted (c, s) respond to (mean, cos2, sin2) of a quadric.
        const Eigen::Matrix3d sharedResponse = inverse * response;

        EulerLeastSquares euler3;
        for (std::size_t j = 0; j < mDirections.count; ++j) {
            const Sector& s = mSectors[j];
            if (!(s.gg > 0.0)) continue;
            const Eigen::Vector3d ga(s.g, s.gx, s.gz);
            const double curvature = (s.gy - ga.dot(shared)) / s.gg;
            const Eigen::Vector3d row =
                (Eigen::Vector3d(s.gh, s.ghc, s.ghs) - sharedResponse.transpose() * ga) / s.gg;
            // gg_j is the information the fit has about k_j.
            euler3.add(row, curvature, s.gg);
        }
        slope = shared.tail<2>();
        return shared.allFinite() && euler3.solve(euler);
    }

private:
    struct Sector
    {
        double gg = 0, gy = 0;
        double g = 0, gx = 0, gz = 0;   ///< g (1, x, z)
        double gh = 0, ghc = 0, ghs = 0; ///< g h (1, cos 2psi, sin 2psi)
    };
    /// Sums over the neighbours of products of x, z and the height y.
    struct Moments
    {
        double count = 0, x = 0, z = 0, xx = 0, xz = 0, zz = 0, y = 0, xy = 0, zy = 0;
        double xxx = 0, xxz = 0, xzz = 0, zzz = 0;
    };

    const Directions& mDirections;
    std::array<Sector, kMaxDirections> mSectors{};
    Moments mMoments;
};

/// The `paper` estimator at one point: per direction, the 2x2 covariance of
/// the direction's neighbours projected onto the normal plane (p included),
/// and its revised-PCA value lambda0 / (lambda0 + lambda1).
class PaperEstimator
{
public:
    explicit PaperEstimator(const Directions& directions) : mDirections(directions) {}

    /// Takes the @a count neighbours in p's frame (p itself is added to
    /// every sector in solve()).
    void accumulate(const LocalPoint* points, std::size_t count)
    {
        std::fill_n(mSectors.begin(), mDirections.count, Sector{});
        for (std::size_t e = 0; e < count; ++e) {
            const LocalPoint& q = points[e];
            if (!(q.x * q.x + q.z * q.z > 0.f)) continue;
            const std::size_t j = mDirections.sector(q.x, q.z);
            const double along = q.x * mDirections.cosine[j] + q.z * mDirections.sine[j];
            Sector& s = mSectors[j];
            ++s.count;
            s.a += along;
            s.y += q.height;
            s.aa += along * along;
            s.ay += along * q.height;
            s.yy += double(q.height) * q.height;
        }
    }

    bool solve(Eigen::Vector3d& euler) const
    {
        EulerLeastSquares euler3;
        for (std::size_t j = 0; j < mDirections.count; ++j) {
            const Sector& s = mSectors[j];
            // Two neighbours and p: the least that spans a curve.
            if (s.count < 2) return false;
            const double count = double(s.count + 1);
            const double ma = s.a / count, my = s.y / count;
            const double caa = s.aa / count - ma * ma, cyy = s.yy / count - my * my;
            const double cay = s.ay / count - ma * my;
            const double trace = caa + cyy;
            if (!(trace > 0.0)) return false;
            const double root = std::sqrt(0.25 * (caa - cyy) * (caa - cyy) + cay * cay);
            const double lambda0 = std::max(0.0, 0.5 * trace - root);
            euler3.add(Eigen::Vector3d(1.0, mDirections.cosine2[j], mDirections.sine2[j]),
                       lambda0 / trace, 1.0);
        }
        return euler3.solve(euler);
    }

private:
    struct Sector
    {
        std::size_t count = 0;
        double a = 0, y = 0, aa = 0, ay = 0, yy = 0;
    };

    const Directions& mDirections;
    std::array<Sector, kMaxDirections> mSectors{};
};

} // namespace

std::size_t resolveDirectionCount(const CurvatureOptions& options)
{
    const bool paper = options.method == CurvatureMethod::Paper;
    const std::size_t count = options.directions != 0 ? options.directions : paper ? 3 : 8;
    const std::size_t least = paper ? 3 : 4;
    if (count < least || count > kMaxDirections) {
        throw ParameterError(std::string("curvature directions for method '") +
                             curvatureMethodName(options.method) + "' must be between " +
                             std::to_string(least) + " and " + std::to_string(kMaxDirections) +
                             ", got " + std::to_string(count));
    }
    return count;
}

const char* curvatureMethodName(CurvatureMethod method)
{
    return method == CurvatureMethod::Paper ? "paper" : "fit";
}

CurvatureMethod parseCurvatureMethod(const std::string& name)
{
    if (name == "paper") return CurvatureMethod::Paper;
    if (name == "fit") return CurvatureMethod::Fit;
    throw ParameterError("curvature method must be 'paper' or 'fit', got '" + name + "'");
}

namespace detail {

struct CurvatureKernel::Impl
{
    explicit Impl(const CurvatureOptions& options)
        : method(options.method), directions(resolveDirectionCount(options)), fit(directions),
          paper(directions)
    {
    }
    CurvatureMethod method;
    Directions directions;
    FitEstimator fit;
    PaperEstimator paper;
    std::vector<LocalPoint> local; ///< the neighbours in the point's frame
};

CurvatureKernel::CurvatureKernel(const CurvatureOptions& options)
    : mImpl(std::make_unique<Impl>(options))
{
}

CurvatureKernel::~CurvatureKernel() = default;

bool CurvatureKernel::estimate(const std::vector<Eigen::Vector3f>& positions, std::size_t i,
                               Eigen::Vector3f normal, const std::uint32_t* neighbors,
                               std::size_t count, PrincipalCurvatures& out, std::size_t slot,
                               Eigen::Vector3f* fittedNormal)
{
    const TangentFrame frame = makeTangentFrame(normal);
    const Eigen::Vector3f& p = positions[i];
    std::vector<LocalPoint>& local = mImpl->local;
    local.resize(count);
    for (std::size_t e = 0; e < count; ++e) {
        const Eigen::Vector3f d = positions[neighbors[e]] - p;
        local[e] = LocalPoint{d.dot(frame.u), d.dot(frame.v), -d.dot(normal)};
    }
    Eigen::Vector3d euler;
    Eigen::Vector2d slope = Eigen::Vector2d::Zero();
    bool solved = false;
    if (mImpl->method == CurvatureMethod::Fit) {
        mImpl->fit.accumulate(local.data(), count);
        solved = mImpl->fit.solve(euler, slope);
    } else {
        mImpl->paper.accumulate(local.data(), count);
        solved = mImpl->paper.solve(euler);
    }
    if (!solved) return false;
    // A fit that tilts the tangent plane by more than 15 degrees disagrees
    // with the neighbourhood's own plane: its slope is not trusted (noise on
    // a lopsided neighbourhood), the PCA normal stays.
    constexpr double kMaxTrustedSlope = 0.268; // tan(15 degrees)
    if (slope.norm() > kMaxTrustedSlope) slope.setZero();
    if (!fittedNormal || mImpl->method != CurvatureMethod::Fit) {
        storeNormalCurvatureFunction(out, slot, euler[0], euler[1], euler[2], frame, normal);
        return true;
    }
    // Heights run against the normal, so a surface rising along u (slope
    // > 0) leans its normal towards +u. The curvatures were measured in the
    // PCA frame; in the fitted one they differ by O(slope^2), below 1e-4 for
    // slopes of a degree.
    const Eigen::Vector3f fitted =
        (normal + float(slope.x()) * frame.u + float(slope.y()) * frame.v).normalized();
    *fittedNormal = fitted;
    TangentFrame fittedFrame;
    fittedFrame.u = (frame.u - frame.u.dot(fitted) * fitted).normalized();
    fittedFrame.v = fitted.cross(fittedFrame.u);
    storeNormalCurvatureFunction(out, slot, euler[0], euler[1], euler[2], fittedFrame, fitted);
    return true;
}

void flipCurvatureSide(PrincipalCurvatures& curvatures, std::size_t slot,
                       const Eigen::Vector3f& newNormal, CurvatureMethod method)
{
    const bool withDirections = !curvatures.direction1.empty();
    if (method == CurvatureMethod::Fit) {
        const float k1 = curvatures.k1[slot];
        curvatures.k1[slot] = -curvatures.k2[slot];
        curvatures.k2[slot] = -k1;
        curvatures.mean[slot] = -curvatures.mean[slot];
        if (withDirections) curvatures.direction1[slot] = curvatures.direction2[slot];
    }
    if (withDirections) {
        curvatures.direction2[slot] = newNormal.cross(curvatures.direction1[slot]);
    }
}

} // namespace detail

PrincipalCurvatures estimatePrincipalCurvatures(const std::vector<Eigen::Vector3f>& positions,
                                                const std::vector<Eigen::Vector3f>& normals,
                                                const NeighborGraph& graph,
                                                const std::vector<std::uint8_t>& degenerate,
                                                const CurvatureOptions& options,
                                                Interrupter* interrupter)
{
    ScopedOperation operation(interrupter, "principal curvatures");
    const std::size_t n = positions.size();
    if (normals.size() != n || graph.size() != n || (!degenerate.empty() && degenerate.size() != n)) {
        throw ParameterError("curvature estimation: normals, neighbour graph and flags must have "
                             "one entry per point");
    }
    resolveDirectionCount(options); // throws before any work for a bad count
    PrincipalCurvatures curvatures = detail::makeZeroCurvatures(n, options);

    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        checkInterrupt(interrupter, static_cast<int>(100 * range.begin() / n));
        detail::CurvatureKernel kernel(options);
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
            const bool usable = (degenerate.empty() || !degenerate[i]) &&
                                std::abs(normals[i].squaredNorm() - 1.f) < 1e-3f;
            Eigen::Vector3f* fitted =
                curvatures.fittedNormals.empty() ? nullptr : &curvatures.fittedNormals[i];
            if (!usable || !kernel.estimate(positions, i, normals[i],
                                            graph.indices.data() + graph.offsets[i],
                                            graph.degree(i), curvatures, i, fitted)) {
                curvatures.degenerate[i] = 1;
            }
        }
    });
    curvatures.degenerateCount = static_cast<std::size_t>(
        std::count(curvatures.degenerate.begin(), curvatures.degenerate.end(), std::uint8_t(1)));
    return curvatures;
}

} // namespace vdbseg
