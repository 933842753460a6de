#include <vdbseg/FrontPropagation.h>

#include <vdbseg/Error.h>

#include "levelset/BandDilation.h"
#include "levelset/BandLeaves.h"
#include "levelset/FaceNeighbours.h"
#include "LendingPool.h"
#include "ScopedTimer.h"

#include <openvdb/math/FiniteDifference.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>
#include <tuple>

namespace vdbseg {

namespace {

using openvdb::Coord;
using openvdb::Index;
using FloatTree = openvdb::FloatTree;

constexpr float kNotInterface = std::numeric_limits<float>::infinity();

/// A voxel some front reached, with the Phi it had there.
struct Claim
{
    Coord voxel;
    float phi;
    std::int32_t front;

    /// Leaf by leaf (the path records of a step's claims then read each
    /// leaf's neighbourhood once), then voxel, Phi and front: every field
    /// takes part, so claims that compare equal are identical.
    bool operator<(const Claim& other) const
    {
        const Coord leaf = levelset::leafOrigin(voxel), otherLeaf = levelset::leafOrigin(other.voxel);
        return std::tie(leaf, voxel, phi, front) <
               std::tie(otherLeaf, other.voxel, other.phi, other.front);
    }
};

/// What the last pass over a front's band found.
struct BandSummary
{
    float minCurvature = std::numeric_limits<float>::max();
    float maxCurvature = std::numeric_limits<float>::lowest();
    std::vector<Claim> claims;
    std::size_t reinitVoxels = 0; ///< voxels of the re-initialized band
    std::size_t keptVoxels = 0;   ///< voxels left in the band after trimming

    void join(BandSummary& other)
    {
        reinitVoxels += other.reinitVoxels;
        keptVoxels += other.keptVoxels;
        minCurvature = std::min(minCurvature, other.minCurvature);
        maxCurvature = std::max(maxCurvature, other.maxCurvature);
        claims.insert(claims.end(), other.claims.begin(), other.claims.end());
    }
};

/// Adds a front's counts and pass seconds of one step to the run's totals.
void addWork(FrontStatistics& total, const FrontStatistics& work)
{
    total.advectedVoxels += work.advectedVoxels;
    total.reinitVoxels += work.reinitVoxels;
    total.outsideVoxels += work.outsideVoxels;
    total.deepInsideVoxels += work.deepInsideVoxels;
    total.otherFrontVoxels += work.otherFrontVoxels;
    total.advectionSeconds += work.advectionSeconds;
    total.bandRebuildSeconds += work.bandRebuildSeconds;
    total.trimSeconds += work.trimSeconds;
}

/// What the advection found on the frontier (the voxels just outside Phi = 0).
struct FrontierSummary
{
    float speed = 0.f;      ///< max effective normalized speed
    float freeSpeed = 0.f;  ///< max normalized speed, ignoring other fronts' voxels
    /// max normalized speed on the unowned frontier voxels next to an owned
    /// one: the speed the next time step is sized for
    float frontierSpeed = 0.f;
    std::size_t voxels = 0; ///< frontier voxels
    /// The voxels advected, and of them those outside, deep inside and on
    /// other fronts (the counts of FrontStatistics)
    FrontStatistics work;

    void join(const FrontierSummary& other)
    {
        frontierSpeed = std::max(frontierSpeed, other.frontierSpeed);
        speed = std::max(speed, other.speed);
        freeSpeed = std::max(freeSpeed, other.freeSpeed);
        voxels += other.voxels;
        addWork(work, other.work);
    }
};

/// Leaves per task: a front's band is often only a few dozen leaves, and the
/// fronts already run concurrently.
constexpr std::size_t kLeafGrain = 8;

struct Front
{
    openvdb::FloatGrid::Ptr phi;
    FrontReport report;
    std::vector<Claim> pendingClaims;
    float bandMin = 0.f, bandMax = 0.f; ///< m, M of the Band law
    float slowTime = 0.f;
    float quietTime = 0.f;
    /// Normalized speed this front's own steps are sized for, and the engine
    /// time since it last moved (FrontPropagator::step()).
    float ownSpeed = 1.f;
    float lag = 0.f;
    /// This front's voxel counts and pass seconds of the current step, kept
    /// apart while the fronts run concurrently (addWork()).
    FrontStatistics work;
};

} // namespace

const char* frontStopName(FrontStop reason)
{
    switch (reason) {
    case FrontStop::Running: return "running";
    case FrontStop::Stalled: return "stalled";
    case FrontStop::Blocked: return "blocked";
    case FrontStop::Exhausted: return "exhausted";
    case FrontStop::NoGrowth: return "no_growth";
    case FrontStop::StepLimit: return "step_limit";
    }
    return "unknown";
}

void validateFrontOptions(const FrontOptions& options)
{
    validateSpeedLaw(options.law);
    if (!(options.speedScale > 0.f && options.speedScale <= 1e6f)) {
        throw ParameterError("the front speed F_A must be positive");
    }
    if (!(options.cfl > 0.f && options.cfl <= 0.9f)) {
        throw ParameterError("--cfl must be in (0, 0.9]");
    }
    if (options.halfWidth < 2 || options.halfWidth > 16) {
        throw ParameterError("--band-width must be between 2 and 16 voxels");
    }
    if (!(options.seedRadius >= 0.5f && options.seedRadius <= 16.f)) {
        throw ParameterError("--seed-radius must be between 0.5 and 16 voxels");
    }
    if (options.reinitIterations < 1 || options.reinitIterations > 8) {
        throw ParameterError("--reinit-iterations must be between 1 and 8");
    }
    if (!(options.stopSpeed >= 0.f && options.stopSpeed < 1.f)) {
        throw ParameterError("--stop-speed must be in [0, 1)");
    }
    if (options.stopWindow < 1 || options.stopWindow > 100000) {
        throw ParameterError("--stop-window must be between 1 and 100000 full-speed steps");
    }
    if (options.maxSteps < 0) throw ParameterError("--max-steps must not be negative");
}

struct FrontPropagator::Impl
{
    openvdb::MaskGrid::ConstPtr shell;
    openvdb::FloatGrid::ConstPtr curvature;
    openvdb::FloatGrid::Ptr speed;      // Global and Fixed laws only
    std::optional<std::pair<float, float>> speedRange; // their m and M
    openvdb::Int32Grid::Ptr owners;
    openvdb::FloatGrid::Ptr pathSpeed;  // per owned voxel: slowest speed on the way (pathSpeedCap)
    FrontOptions options;
    Interrupter* interrupter = nullptr;

    float voxelSize = 0.f;
    float background = 0.f;   // half width, world units
    int maxSteps = 0;
    std::size_t shellVoxels = 0;
    float growthWindow = 0.f;   // engine time without a claim after which a front stops
    float slowWindow = 0.f;     // engine time below the stop speed after which a front stops
    float stepSpeed = 1.f;      // normalized speed the current time step is sized for
    double time = 0.0;          // engine time reached
    bool started = false;
    std::vector<Front> fronts;
    std::vector<FrontReport> reports;
    FrontStatistics statistics;
    // A front needs its leaf list only while it moves (each pass rebuilds
    // it from the band), so the lists, whose scratch of three values per
    // voxel of a band's leaves is most of what the evolution allocates, are
    // lent to the fronts in flight instead of kept one per front.
    detail::LendingPool<levelset::BandLeaves> leafLists;

    /// Normalized speed of the voxel at offset @a i of the leaf at @a origin.
    struct SpeedLookup
    {
        const Impl& impl;
        const Front& front;
        const float* values = nullptr; ///< the leaf's speeds (or curvatures), or null

        /// Looks up the leaf that holds @a voxel (any voxel of it).
        void moveTo(const Coord& voxel)
        {
            const FloatTree::LeafNodeType* leaf =
                impl.speed ? impl.speed->tree().probeConstLeaf(voxel)
                           : impl.curvature->tree().probeConstLeaf(voxel);
            values = leaf ? leaf->buffer().data() : nullptr;
        }
        float operator()(Index i) const
        {
            if (!values) return 0.f;
            return impl.speed ? values[i]
                              : normalizedSpeed(values[i], front.bandMin, front.bandMax, impl.options.law);
        }
    };

    /// The path-speed cap of a front at a voxel: the largest record among
    /// the voxel and its face neighbours that the front owns, or kNoRecord
    /// where it owns none of them (ahead of the front: no cap).
    struct PathCapReader
    {
        openvdb::Int32Grid::ConstAccessor ownerAccessor;
        openvdb::FloatGrid::ConstAccessor recordAccessor;
        // Both grids have the shell's topology: a leaf is in both or neither.
        levelset::NeighbourLeafValues<openvdb::Int32Tree> owners;
        levelset::NeighbourLeafValues<FloatTree> records;
        std::optional<Coord> current; ///< origin of the leaf looked up last

        PathCapReader(const openvdb::Int32Grid& ownerGrid, const openvdb::FloatGrid& recordGrid)
            : ownerAccessor(ownerGrid.getConstAccessor()), recordAccessor(recordGrid.getConstAccessor())
        {
        }
        /// Looks up the leaves around @a voxel (any voxel of its leaf);
        /// nothing to do when they are the current ones.
        void moveTo(const Coord& voxel)
        {
            const Coord origin = levelset::leafOrigin(voxel);
            if (current && origin == *current) return;
            current = origin;
            owners.moveTo(ownerAccessor, origin);
            records.moveTo(recordAccessor, origin);
        }
        /// The cap of front @a front at offset @a i of the current leaf.
        float operator()(Index i, std::int32_t front) const
        {
            float cap = kNoRecord;
            if (owners.values[0] && owners.values[0][i] == front) cap = records.values[0][i];
            for (int face = 0; face < 6; ++face) {
                const levelset::FaceNeighbourVoxel next = levelset::faceNeighbourVoxel(i, face);
                const std::int32_t* owner = owners.values[next.slot];
                if (owner && owner[next.offset] == front) {
                    cap = std::max(cap, records.values[next.slot][next.offset]);
                }
            }
            return cap;
        }
        static constexpr float kNoRecord = -1.f;
    };

    /// Engine time of a CFL step for fronts whose fastest frontier voxel has
    /// normalized speed @a speed: the lockstep's (timeStep()) or a front's own.
    float stepFor(float speed) const { return options.cfl / (options.speedScale * speed); }
    /// Whether a front slow for @a slowTime has filled its stop window. A sum
    /// of steps against a product: the tolerance keeps rounding from adding
    /// a step to the window when F_A is not a power of two.
    bool slowWindowFilled(float slowTime) const { return slowTime >= slowWindow * (1.f - 1e-5f); }
    /// Advances @a front by @a advance voxels at full speed, no voxel
    /// faster than @a speedCap (normalized).
    void advect(Front& front, levelset::BandLeaves& leaves, std::int32_t index, float advance,
                float speedCap, FrontierSummary& frontier);
    /// Grows and re-initializes the band; returns the scratch buffer that
    /// holds the new values.
    int rebuildBand(Front& front, levelset::BandLeaves& leaves);
    int reinitialize(Front& front, levelset::BandLeaves& leaves);
    /// Trims the band to +-background from the values in scratch buffer
    /// @a input of @a leaves (the re-initialization's leaf list) and
    /// collects the claims and the band's m and M.
    BandSummary trimBand(Front& front, const levelset::BandLeaves& leaves, std::int32_t index,
                         int input);
    void applyClaims();
    void updateStopState(Front& front, const FrontierSummary& frontier, std::size_t claimed,
                         float dt);
};

FrontPropagator::FrontPropagator(openvdb::MaskGrid::ConstPtr shell,
                                 openvdb::FloatGrid::ConstPtr curvature,
                                 const FrontOptions& options, Interrupter* interrupter)
    : mImpl(std::make_unique<Impl>())
{
    validateFrontOptions(options);
    if (!shell || !curvature) throw ParameterError("FrontPropagator needs a shell and a field");
    if (!shell->hasUniformVoxels()) throw ParameterError("the shell must have uniform voxels");
    // The band grows into shell leaves and the claims write into leaves of
    // the shell's topology: a shell of active tiles would be skipped.
    if (shell->tree().hasActiveTiles()) {
        throw ParameterError("the shell must be voxelized (no active tiles; see buildShell)");
    }
    if (shell->transform() != curvature->transform()) {
        throw ParameterError("the curvature field and the shell have different transforms");
    }
    Impl& impl = *mImpl;
    impl.shell = shell;
    impl.curvature = curvature;
    impl.options = options;
    impl.interrupter = interrupter;
    impl.voxelSize = static_cast<float>(shell->voxelSize()[0]);
    impl.background = static_cast<float>(options.halfWidth) * impl.voxelSize;
    impl.shellVoxels = static_cast<std::size_t>(shell->activeVoxelCount());

    if (options.law.normalization != SpeedNormalization::Band) {
        const auto [m, M] =
            options.law.normalization == SpeedNormalization::Global
                ? fieldQuantiles(*curvature, options.law.lowPercentile, options.law.highPercentile)
                : std::make_pair(options.law.lowValue, options.law.highValue);
        impl.speedRange = std::make_pair(m, M);
        impl.speed = buildSpeedGrid(*curvature, options.law, m, M);
        impl.speed->insertMeta("speed_m", openvdb::FloatMetadata(m));
        impl.speed->insertMeta("speed_M", openvdb::FloatMetadata(M));
    }

    auto ownerTree =
        std::make_shared<openvdb::Int32Tree>(shell->tree(), -1, openvdb::TopologyCopy());
    impl.owners = openvdb::Int32Grid::create(ownerTree);
    impl.owners->setTransform(shell->transform().copy());
    impl.owners->setName("labels");
    if (options.pathSpeedCap) {
        auto capTree = std::make_shared<FloatTree>(shell->tree(), 0.f, openvdb::TopologyCopy());
        impl.pathSpeed = openvdb::FloatGrid::create(capTree);
        impl.pathSpeed->setTransform(shell->transform().copy());
        impl.pathSpeed->setName("path_speed");
    }

    const openvdb::CoordBBox extent = shell->evalActiveVoxelBoundingBox();
    const openvdb::Coord dim = extent.dim();
    const int extentVoxels = extent.empty() ? 1 : std::max({dim.x(), dim.y(), dim.z()});
    impl.maxSteps = options.maxSteps > 0
                        ? options.maxSteps
                        : static_cast<int>(std::ceil(20.0 * extentVoxels / options.cfl));
    impl.slowWindow = static_cast<float>(options.stopWindow) * options.cfl / options.speedScale;
    impl.growthWindow = options.stopSpeed > 0.f ? 2.f / (options.speedScale * options.stopSpeed)
                                                : std::numeric_limits<float>::max();
}

FrontPropagator::~FrontPropagator() = default;

void FrontPropagator::addSeed(const Eigen::Vector3f& position)
{
    Impl& impl = *mImpl;
    if (impl.started) throw ParameterError("seeds must be added before the first step");
    if (!position.allFinite()) throw ParameterError("a seed position is not finite");

    const openvdb::math::Transform& transform = impl.shell->transform();
    const openvdb::Vec3d seed(position.x(), position.y(), position.z());
    const openvdb::Vec3d seedIndex = transform.worldToIndex(seed);
    const Coord seedVoxel = Coord::round(seedIndex);
    auto shellAccessor = impl.shell->getConstAccessor();
    if (!shellAccessor.isValueOn(seedVoxel)) {
        throw ParameterError("seed (" + std::to_string(position.x()) + ", " +
                             std::to_string(position.y()) + ", " + std::to_string(position.z()) +
                             ") is not inside the voxel shell of the points");
    }

    Front front;
    front.report.seed = position;
    const std::int32_t index = static_cast<std::int32_t>(impl.fronts.size());
    front.phi = openvdb::FloatGrid::create(impl.background);
    front.phi->setTransform(transform.copy());
    front.phi->setGridClass(openvdb::GRID_LEVEL_SET);
    front.phi->setName("phi_" + std::to_string(index));

    // The initial sphere, restricted to the shell voxels that the seed's voxel
    // reaches without leaving the ball: a sheet of the surface that merely
    // passes near the seed (the other side of a thin part) stays untouched.
    const double radius = impl.options.seedRadius;
    const double reach = radius + impl.options.halfWidth;
    auto accessor = front.phi->getAccessor();
    std::deque<Coord> queue{seedVoxel};
    openvdb::MaskGrid visited(false);
    auto visitedAccessor = visited.getAccessor();
    visitedAccessor.setValueOn(seedVoxel);
    while (!queue.empty()) {
        const Coord voxel = queue.front();
        queue.pop_front();
        const double distance = (voxel.asVec3d() - seedIndex).length();
        const float phi = static_cast<float>((distance - radius) * impl.voxelSize);
        if (phi <= -impl.background) {
            accessor.setValueOff(voxel, -impl.background);
        } else {
            accessor.setValueOn(voxel, std::min(phi, impl.background));
        }
        if (phi <= 0.f) front.pendingClaims.push_back({voxel, phi, index});
        for (const Coord& offset : levelset::kFaceOffsets) {
            const Coord next = voxel + offset;
            if (visitedAccessor.isValueOn(next) || !shellAccessor.isValueOn(next)) continue;
            if ((next.asVec3d() - seedIndex).length() > reach) continue;
            visitedAccessor.setValueOn(next);
            queue.push_back(next);
        }
    }
    const auto curvatureAccessor = impl.curvature->getConstAccessor();
    front.bandMin = std::numeric_limits<float>::max();
    front.bandMax = std::numeric_limits<float>::lowest();
    for (auto voxel = front.phi->cbeginValueOn(); voxel; ++voxel) {
        const float c = curvatureAccessor.getValue(voxel.getCoord());
        front.bandMin = std::min(front.bandMin, c);
        front.bandMax = std::max(front.bandMax, c);
    }
    impl.fronts.push_back(std::move(front));
    impl.reports.push_back(impl.fronts.back().report);
}

void FrontPropagator::Impl::advect(Front& front, levelset::BandLeaves& leaves, std::int32_t index,
                                   float advance, float speedCap, FrontierSummary& frontier)
{
    leaves.rebuild(front.phi->tree(), 1);
    const float h = voxelSize;
    constexpr int kInput = levelset::BandLeaves::kLeafValues;
    frontier = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, leaves.size(), kLeafGrain), FrontierSummary{},
        [&](const tbb::blocked_range<std::size_t>& range, FrontierSummary summary) {
            SpeedLookup speedOf{*this, front};
            levelset::FaceNeighbours neighbours;
            std::optional<PathCapReader> pathCap;
            if (pathSpeed) pathCap.emplace(*owners, *pathSpeed);
            for (std::size_t n = range.begin(); n < range.end(); ++n) {
                const levelset::FloatLeaf& leaf = leaves.leaf(n);
                const levelset::LeafView view = leaves.view(n, kInput);
                const float* phi = leaves.values(n, kInput);
                float* result = leaves.values(n, 0);
                speedOf.moveTo(leaf.origin());
                if (pathCap) pathCap->moveTo(leaf.origin());
                const std::int32_t* ownerValues = nullptr;
                if (pathCap) {
                    ownerValues = pathCap->owners.values[0];
                } else if (const auto* ownerLeaf = owners->tree().probeConstLeaf(leaf.origin())) {
                    ownerValues = ownerLeaf->buffer().data();
                }
                for (auto voxel = leaf.getValueMask().beginOn(); voxel; ++voxel) {
                    const Index i = voxel.pos();
                    const float value = phi[i];
                    float freeSpeed = speedOf(i);
                    const std::int32_t owner = ownerValues ? ownerValues[i] : -1;
                    const bool open = owner == -1 || owner == index;
                    summary.work.outsideVoxels += value > 0.f;
                    summary.work.deepInsideVoxels += value < -1.5f * h;
                    summary.work.otherFrontVoxels += !open;
                    const bool onFrontier = value > 0.f && value <= h;
                    // Whether a record of the path behind bounds this voxel's
                    // speed (always, without the path cap). Another front's
                    // voxel does not move; its capped speed only matters on
                    // the frontier, where it tells blocked from stalled.
                    bool behind = !pathCap;
                    if (pathCap && value <= 1.5f * h && freeSpeed > 0.f && (open || onFrontier)) {
                        const float record = (*pathCap)(i, index);
                        if (record != PathCapReader::kNoRecord) {
                            freeSpeed = std::min(freeSpeed, record);
                            behind = true;
                        }
                    }
                    const float s = open ? freeSpeed : 0.f;
                    ++summary.work.advectedVoxels;
                    if (s <= 0.f && !onFrontier) {
                        result[i] = value;
                        continue;
                    }
                    view.gather(i, neighbours);
                    const float gradient2 = levelset::godunovNormSqrd(true, value, neighbours);
                    if (onFrontier) {
                        // The speed at which the zero crossing actually moves
                        // here: a frontier voxel without an upwind neighbour
                        // (|grad Phi| = 0) does not move whatever its speed.
                        const float motion = std::sqrt(gradient2) / h;
                        summary.speed = std::max(summary.speed, s * motion);
                        summary.freeSpeed = std::max(summary.freeSpeed, freeSpeed * motion);
                        ++summary.voxels;
                        // The step is sized for the voxels where the crossing
                        // has a path behind it: one diagonal to the crossing
                        // has no owned face neighbour, hence no cap, and would
                        // hold the step at full speed while a capped front
                        // crawls. advect() clamps it to the step's speed.
                        if (owner == -1 && behind) {
                            summary.frontierSpeed = std::max(summary.frontierSpeed, s);
                        }
                    }
                    if (s <= 0.f) {
                        result[i] = value;
                        continue;
                    }
                    // Capped so that no voxel moves more than cfl voxels: the
                    // step is sized for the frontier only (see step()).
                    result[i] = value - advance * std::min(s, speedCap) * std::sqrt(gradient2);
                }
            }
            return summary;
        },
        [](FrontierSummary a, const FrontierSummary& b) {
            a.join(b);
            return a;
        });
    leaves.commit(0);
    addWork(front.work, frontier.work);
}

int FrontPropagator::Impl::reinitialize(Front& front, levelset::BandLeaves& leaves)
{
    // Russo & Smereka (2000): voxels next to the zero crossing are moved
    // towards their sub-voxel distance D = phi0 / |grad phi0|, every other
    // voxel by the Godunov scheme of phi_t + sign(phi0) (|grad phi| - 1) = 0.
    // Scratch buffer 2 holds D for interface voxels and +-inf (the sign of
    // phi0) for the others, computed in the first sweep from the same
    // neighbours, so that later sweeps only read it locally. The sweeps
    // ping-pong between scratch buffers 0 and 1; trimBand() commits.
    leaves.rebuild(front.phi->tree(), 3);
    const float h = voxelSize;
    const float step = 0.45f; // dt / h, below the 3-D Godunov limit 1 / sqrt(3)
    int input = levelset::BandLeaves::kLeafValues;
    for (int sweep = 0; sweep < options.reinitIterations; ++sweep) {
        const int output = sweep % 2;
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.size(), kLeafGrain),
                          [&](const tbb::blocked_range<std::size_t>& range) {
            levelset::FaceNeighbours neighbours;
            for (std::size_t n = range.begin(); n < range.end(); ++n) {
                const levelset::FloatLeaf& leaf = leaves.leaf(n);
                const levelset::LeafView view = leaves.view(n, input);
                const float* phi = leaves.values(n, input);
                float* result = leaves.values(n, output);
                float* target = leaves.values(n, 2);
                for (auto voxel = leaf.getValueMask().beginOn(); voxel; ++voxel) {
                    const Index i = voxel.pos();
                    const float value = phi[i];
                    view.gather(i, neighbours);
                    if (sweep == 0) {
                        target[i] = levelset::interfaceDistance(value, neighbours, h, kNotInterface);
                    }
                    const float d = target[i];
                    if (std::isfinite(d)) {
                        const float sign = d > 0.f ? 1.f : (d < 0.f ? -1.f : 0.f);
                        result[i] = value - step * (sign * std::fabs(value) - d);
                        continue;
                    }
                    const bool outside = d > 0.f;
                    // |grad phi| in world units is sqrt(differences^2) / h.
                    const float gradient =
                        std::sqrt(levelset::godunovNormSqrd(outside, value, neighbours)) / h;
                    result[i] = value - step * h * (outside ? 1.f : -1.f) * (gradient - 1.f);
                }
            }
        });
        input = output;
    }
    return input;
}

int FrontPropagator::Impl::rebuildBand(Front& front, levelset::BandLeaves& leaves)
{
    // A voxel the band gains holds +-background until the sweep; it stays
    // in the band only if the sweep moves it inside, which one sweep does
    // only where |grad Phi| > 1 there. Next to voxels no nearer the zero
    // crossing than background - h / sqrt(3) its one-sided differences are
    // at most h / sqrt(3) on each of three axes, so |grad Phi| <= 1 and the
    // trim would drop it again: growing the band from those voxels only
    // made leaves to delete. The limit is 0.57 h, just under h / sqrt(3) =
    // 0.577 h, so that rounding keeps every voxel that could matter a
    // source. Later sweeps could move it on, so with more than one sweep
    // every band voxel grows the band.
    const float sourceLimit = options.reinitIterations == 1
                                  ? background - 0.57f * voxelSize
                                  : std::numeric_limits<float>::infinity();
    levelset::dilateWithinShell(front.phi->tree(), leaves, shell->tree(), sourceLimit);
    return reinitialize(front, leaves);
}

BandSummary FrontPropagator::Impl::trimBand(Front& front, const levelset::BandLeaves& leaves,
                                            std::int32_t index, int input)
{
    const float gamma = background;
    BandSummary summary = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, leaves.size(), kLeafGrain), BandSummary{},
        [&](const tbb::blocked_range<std::size_t>& range, BandSummary partial) {
            for (std::size_t n = range.begin(); n < range.end(); ++n) {
                levelset::FloatLeaf& leaf = leaves.leaf(n);
                const auto* ownerLeaf = owners->tree().probeConstLeaf(leaf.origin());
                const std::int32_t* ownerValues = ownerLeaf ? ownerLeaf->buffer().data() : nullptr;
                // m and M over the band are the Band law's only: the other
                // laws read a fixed speed grid.
                const auto* curvatureLeaf = speed ? nullptr : curvature->tree().probeConstLeaf(leaf.origin());
                const float* curvatures = curvatureLeaf ? curvatureLeaf->buffer().data() : nullptr;
                const float* values = leaves.values(n, input);
                // Buffer and mask directly: setValueOff() would check
                // OpenVDB's delayed loading on every voxel.
                float* phi = leaf.buffer().data();
                auto& active = leaf.getValueMask();
                for (auto voxel = active.beginOn(); voxel; ++voxel) {
                    const Index i = voxel.pos();
                    const float value = values[i];
                    ++partial.reinitVoxels;
                    if (value >= gamma) {
                        phi[i] = gamma;
                        active.setOff(i);
                        continue;
                    }
                    if (value <= -gamma) {
                        phi[i] = -gamma;
                        active.setOff(i);
                    } else {
                        phi[i] = value;
                        ++partial.keptVoxels;
                    }
                    if (value > -gamma && curvatures) {
                        const float c = curvatures[i];
                        partial.minCurvature = std::min(partial.minCurvature, c);
                        partial.maxCurvature = std::max(partial.maxCurvature, c);
                    }
                    if (value <= 0.f && ownerValues && ownerValues[i] == -1) {
                        partial.claims.push_back({leaf.offsetToGlobalCoord(i), value, index});
                    }
                }
            }
            return partial;
        },
        [](BandSummary a, BandSummary b) {
            a.join(b);
            return a;
        });
    levelset::pruneBandWithinShell(front.phi->tree(), leaves, shell->tree());
    return summary;
}

void FrontPropagator::Impl::applyClaims()
{
    std::vector<Claim> all;
    for (Front& front : fronts) {
        all.insert(all.end(), front.pendingClaims.begin(), front.pendingClaims.end());
        front.pendingClaims.clear();
    }
    // Sorting makes the outcome independent of how the band passes were
    // split over threads: per voxel, the most negative Phi, then the lowest
    // front index, wins. The order is total (Claim::operator<), so the
    // parallel sort has one result.
    tbb::parallel_sort(all.begin(), all.end());
    // A step claims a few hundred to a few thousand voxels; 256 of them are
    // tens of microseconds of work, far above the cost of a task.
    constexpr std::size_t kClaimGrain = 256;
    std::vector<std::uint8_t> wins(all.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, all.size(), kClaimGrain),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        auto accessor = owners->getConstAccessor();
        for (std::size_t i = range.begin(); i < range.end(); ++i) {
            wins[i] = (i == 0 || all[i].voxel != all[i - 1].voxel) &&
                      accessor.getValue(all[i].voxel) == -1;
        }
    });
    std::vector<std::size_t> winners;
    for (std::size_t i = 0; i < all.size(); ++i) {
        if (wins[i]) winners.push_back(i);
    }
    // Path records come from the voxels owned before this step, so that the
    // order of this step's claims does not matter: every record is read
    // before any owner is written.
    std::vector<float> records(pathSpeed ? winners.size() : 0);
    if (pathSpeed) {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, winners.size(), kClaimGrain),
                          [&](const tbb::blocked_range<std::size_t>& range) {
            PathCapReader pathCap(*owners, *pathSpeed);
            for (std::size_t w = range.begin(); w < range.end(); ++w) {
                const Claim& claim = all[winners[w]];
                SpeedLookup speedOf{*this, fronts[static_cast<std::size_t>(claim.front)]};
                speedOf.moveTo(claim.voxel);
                pathCap.moveTo(claim.voxel);
                const Index offset = FloatTree::LeafNodeType::coordToOffset(claim.voxel);
                const float speed = speedOf(offset);
                const float record = pathCap(offset, claim.front);
                records[w] = record == PathCapReader::kNoRecord ? speed : std::min(speed, record);
            }
        });
    }
    // Each winner is a distinct shell voxel, and the owner and record grids
    // have the shell's topology: the writes go to existing leaves, one
    // value each, so they run concurrently without touching the tree.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, winners.size(), kClaimGrain),
                      [&](const tbb::blocked_range<std::size_t>& range) {
        auto ownerAccessor = owners->getAccessor();
        std::optional<openvdb::FloatGrid::Accessor> recordAccessor;
        if (pathSpeed) recordAccessor.emplace(pathSpeed->getAccessor());
        for (std::size_t w = range.begin(); w < range.end(); ++w) {
            const Claim& claim = all[winners[w]];
            const Index offset = FloatTree::LeafNodeType::coordToOffset(claim.voxel);
            auto* ownerLeaf = ownerAccessor.probeLeaf(claim.voxel);
            assert(ownerLeaf && ownerLeaf->isValueOn(offset));
            ownerLeaf->buffer().data()[offset] = claim.front;
            if (recordAccessor) {
                auto* recordLeaf = recordAccessor->probeLeaf(claim.voxel);
                assert(recordLeaf);
                recordLeaf->buffer().data()[offset] = records[w];
            }
        }
    });
    for (std::size_t i : winners) ++fronts[static_cast<std::size_t>(all[i].front)].report.ownedVoxels;
}

void FrontPropagator::Impl::updateStopState(Front& front, const FrontierSummary& frontier,
                                            std::size_t claimed, float dt)
{
    FrontReport& report = front.report;
    front.slowTime = frontier.speed < options.stopSpeed ? front.slowTime + dt : 0.f;
    report.moved = report.moved || frontier.speed >= options.stopSpeed;
    front.quietTime = claimed == 0 ? front.quietTime + dt : 0.f;
    if (slowWindowFilled(front.slowTime)) {
        report.reason = frontier.voxels == 0 ? FrontStop::Exhausted
                        : frontier.freeSpeed >= options.stopSpeed ? FrontStop::Blocked
                                                                  : FrontStop::Stalled;
    } else if (front.quietTime >= growthWindow) {
        report.reason = FrontStop::NoGrowth;
    } else if (statistics.steps >= maxSteps) {
        report.reason = FrontStop::StepLimit;
    }
}

bool FrontPropagator::step()
{
    Impl& impl = *mImpl;
    if (!impl.started) {
        impl.started = true;
        impl.applyClaims();
    }
    std::vector<std::size_t> running;
    for (std::size_t i = 0; i < impl.fronts.size(); ++i) {
        if (impl.fronts[i].report.reason == FrontStop::Running) running.push_back(i);
    }
    if (running.empty()) return false;
    // Progress: the share of the shell the fronts own. The step cap is far
    // above the steps most runs take, so steps / cap would read about 0%.
    std::size_t owned = 0;
    for (const Front& front : impl.fronts) owned += front.report.ownedVoxels;
    checkInterrupt(impl.interrupter,
                   static_cast<int>(100.0 * owned / std::max<std::size_t>(impl.shellVoxels, 1)));

    // Each front moves when waiting one more step as long as this one would
    // take it past its own CFL step (sized for its own frontier, as the
    // lockstep is for the fastest front's), by the engine time since it last
    // moved: the fronts at the lockstep's speed move every step, one that
    // crawls at a tenth of it every tenth step, by ten steps' time. Should
    // the next step be longer, the front's speed cap (cfl voxels per move)
    // keeps the CFL condition; it then moves a little less for that step.
    // Every front moves in the last step the cap allows, so that all end at
    // the same engine time.
    const float dt = timeStep();
    std::vector<float> elapsed(impl.fronts.size(), 0.f);
    std::vector<std::size_t> moving;
    for (std::size_t i : running) {
        Front& front = impl.fronts[i];
        const float ownStep = impl.stepFor(front.ownSpeed);
        // Nor does waiting delay a stop: a front whose stop window would run
        // out within this step moves, and updateStopState() can stop it.
        const float waited = front.lag + dt;
        const bool mayStop = impl.slowWindowFilled(front.slowTime + waited) ||
                             front.quietTime + waited >= impl.growthWindow ||
                             impl.statistics.steps + 1 >= impl.maxSteps;
        if (front.lag + 2.f * dt > ownStep || mayStop) {
            elapsed[i] = front.lag + dt;
            front.lag = 0.f;
            moving.push_back(i);
        } else {
            front.lag += dt;
        }
    }

    std::vector<FrontierSummary> frontiers(impl.fronts.size());
    // Fronts only read the shared grids (owners, speed) during a step, so
    // they advance concurrently; each one's passes are parallel as well.
    tbb::parallel_for(std::size_t(0), moving.size(), [&](std::size_t r) {
        const std::size_t i = moving[r];
        Front& front = impl.fronts[i];
        const auto index = static_cast<std::int32_t>(i);
        // A front that moves every step uses the lockstep's own figures, so
        // that rounding does not set it apart.
        const bool everyStep = elapsed[i] == dt;
        const float advance = everyStep ? impl.options.cfl / impl.stepSpeed
                                        : elapsed[i] * impl.options.speedScale;
        const float speedCap = everyStep ? impl.stepSpeed : impl.options.cfl / advance;
        const auto leaves = impl.leafLists.lend([] { return std::make_unique<levelset::BandLeaves>(); });
        {
            const detail::ScopedTimer timer(front.work.advectionSeconds);
            impl.advect(front, *leaves, index, advance, speedCap, frontiers[i]);
        }
        int values = 0;
        {
            const detail::ScopedTimer timer(front.work.bandRebuildSeconds);
            values = impl.rebuildBand(front, *leaves);
        }
        BandSummary band;
        {
            const detail::ScopedTimer timer(front.work.trimSeconds);
            band = impl.trimBand(front, *leaves, index, values);
        }
        front.work.reinitVoxels +=
            band.reinitVoxels * static_cast<std::size_t>(impl.options.reinitIterations);
        front.pendingClaims = std::move(band.claims);
        if (band.minCurvature <= band.maxCurvature) {
            front.bandMin = band.minCurvature;
            front.bandMax = band.maxCurvature;
        }
        front.report.bandVoxels = band.keptVoxels;
    });

    std::vector<std::size_t> ownedBefore(impl.fronts.size());
    for (std::size_t i = 0; i < impl.fronts.size(); ++i) {
        ownedBefore[i] = impl.fronts[i].report.ownedVoxels;
    }
    {
        const detail::ScopedTimer timer(impl.statistics.claimSeconds);
        impl.applyClaims();
    }
    ++impl.statistics.steps;
    impl.time += dt;
    impl.statistics.time = static_cast<float>(impl.time);
    for (Front& front : impl.fronts) {
        addWork(impl.statistics, front.work);
        front.work = FrontStatistics{};
    }
    const auto sizedFor = [&](float frontierSpeed, float last) {
        return std::min(1.f, std::max({frontierSpeed, 0.5f * last, impl.options.stopSpeed, 1e-3f}));
    };
    float frontierSpeed = 0.f;
    for (std::size_t i : running) {
        Front& front = impl.fronts[i];
        ++front.report.steps;
        if (elapsed[i] > 0.f) {
            ++front.report.moves;
            front.report.time = static_cast<float>(impl.time);
            impl.updateStopState(front, frontiers[i], front.report.ownedVoxels - ownedBefore[i],
                                 elapsed[i]);
            front.ownSpeed = sizedFor(frontiers[i].frontierSpeed, front.ownSpeed);
        }
        if (front.report.reason == FrontStop::Running) {
            frontierSpeed = std::max(frontierSpeed, front.ownSpeed);
        }
    }
    // Each front's own step is sized for its fastest frontier voxel, and
    // the next lockstep for the fastest front that goes on: what a front
    // does is decided at its frontier, since information travels from
    // smaller Phi to larger. Sizing it for the whole band let a fast voxel
    // deep inside a front, or on a border it shares with another, hold dt at
    // its shortest while the crossing crept. advect() caps every voxel at
    // this speed (the CFL condition). A step is at most twice as long as the
    // last and never longer than a front at the stop speed needs to cross
    // cfl voxels.
    impl.stepSpeed = sizedFor(frontierSpeed, impl.stepSpeed);
    for (std::size_t i = 0; i < impl.fronts.size(); ++i) impl.reports[i] = impl.fronts[i].report;
    return std::any_of(impl.fronts.begin(), impl.fronts.end(), [](const Front& front) {
        return front.report.reason == FrontStop::Running;
    });
}

void FrontPropagator::run()
{
    ScopedOperation operation(mImpl->interrupter, "front propagation");
    while (step()) {
    }
}

std::size_t FrontPropagator::frontCount() const { return mImpl->fronts.size(); }

openvdb::FloatGrid::ConstPtr FrontPropagator::front(std::size_t i) const
{
    return mImpl->fronts.at(i).phi;
}

openvdb::Int32Grid::ConstPtr FrontPropagator::owners() const { return mImpl->owners; }

openvdb::FloatGrid::ConstPtr FrontPropagator::speed() const { return mImpl->speed; }

std::optional<std::pair<float, float>> FrontPropagator::speedRange() const
{
    return mImpl->speedRange;
}

const std::vector<FrontReport>& FrontPropagator::reports() const { return mImpl->reports; }

const FrontStatistics& FrontPropagator::statistics() const { return mImpl->statistics; }

int FrontPropagator::maxSteps() const { return mImpl->maxSteps; }

float FrontPropagator::timeStep() const
{
    return mImpl->stepFor(mImpl->stepSpeed);
}

double FrontPropagator::time() const { return mImpl->time; }

std::vector<std::int32_t> FrontPropagator::labelPoints(
    const std::vector<Eigen::Vector3f>& positions) const
{
    const Impl& impl = *mImpl;
    std::vector<std::int32_t> labels(positions.size(), -1);
    const openvdb::math::Transform& transform = impl.shell->transform();
    const float gamma = impl.background;
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, positions.size(), 2048),
        [&](const tbb::blocked_range<std::size_t>& range) {
            auto ownerAccessor = impl.owners->getConstAccessor();
            std::vector<openvdb::FloatGrid::ConstAccessor> phiAccessors;
            phiAccessors.reserve(impl.fronts.size());
            for (const Front& front : impl.fronts) {
                phiAccessors.push_back(front.phi->getConstAccessor());
            }
            for (std::size_t p = range.begin(); p < range.end(); ++p) {
                const Eigen::Vector3f& x = positions[p];
                const openvdb::Vec3d xyz = transform.worldToIndex(openvdb::Vec3d(x.x(), x.y(), x.z()));
                const Coord base = Coord::floor(xyz);
                const openvdb::Vec3d t = xyz - base.asVec3d();
                std::int32_t cornerOwner[8];
                for (int c = 0; c < 8; ++c) {
                    const Coord corner = base.offsetBy(c >> 2 & 1, c >> 1 & 1, c & 1);
                    cornerOwner[c] = ownerAccessor.getValue(corner);
                }
                float best = 0.f;
                std::int32_t bestLabel = -1;
                for (int c = 0; c < 8; ++c) {
                    const std::int32_t k = cornerOwner[c];
                    if (k < 0 || std::find(cornerOwner, cornerOwner + c, k) != cornerOwner + c) {
                        continue;
                    }
                    // Phi of front k, with the voxels outside its band read as
                    // inside (-gamma) where k owns them and outside otherwise.
                    double phi = 0.0;
                    for (int d = 0; d < 8; ++d) {
                        const Coord corner = base.offsetBy(d >> 2 & 1, d >> 1 & 1, d & 1);
                        float value;
                        if (!phiAccessors[static_cast<std::size_t>(k)].probeValue(corner, value)) {
                            value = cornerOwner[d] == k ? -gamma : gamma;
                        }
                        const double wx = (d >> 2 & 1) ? t.x() : 1.0 - t.x();
                        const double wy = (d >> 1 & 1) ? t.y() : 1.0 - t.y();
                        const double wz = (d & 1) ? t.z() : 1.0 - t.z();
                        phi += wx * wy * wz * value;
                    }
                    if (phi <= 0.0 && (bestLabel < 0 || phi < best)) {
                        best = static_cast<float>(phi);
                        bestLabel = k;
                    }
                }
                labels[p] = bestLabel;
            }
        });
    return labels;
}

} // namespace vdbseg
