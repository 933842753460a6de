/// @file FrontPropagation.h
/// @brief The level-set engine: one front per seed, each a narrow-band signed
///        distance grid, advanced in lockstep inside the voxel shell by the
///        first-order upwind (Godunov) scheme of Phi_t + F |grad Phi| = 0.
///
/// Every time step, for every running front:
///  1. advection: Phi <- Phi - dt F |grad Phi|_Godunov on the front's band,
///     F = F_A s(voxel) (see SpeedField.h), F = 0 on voxels another front owns,
///     s capped at the speed the step is sized for (see timeStep());
///  2. band rebuild: the band grows by one voxel (face neighbours) within
///     the shell, is re-initialized to a signed
///     distance (Godunov sweeps with the Russo-Smereka interface fix, so the
///     zero crossing does not drift) and trimmed to +-halfWidth voxels;
///  3. claims: shell voxels where Phi <= 0 that nobody owns become the
///     front's; when several fronts reach a voxel in the same step, the most
///     negative Phi wins, then the lowest seed index. Owned voxels are closed
///     to every other front, so segments never overlap.
///
/// Fronts live in the shell only: a neighbour outside the shell (or outside the
/// band) does not enter the finite differences, which is the zero-flux
/// boundary of the thin shell. The results do not depend on the thread count.
#pragma once

#include <vdbseg/Interrupter.h>
#include <vdbseg/SpeedField.h>

#include <Eigen/Core>
#include <openvdb/openvdb.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace vdbseg {

/// @brief Parameters of the front evolution. Lengths in voxels, times in the
///        engine's time unit (in which F_A = speedScale voxels per unit).
struct FrontOptions
{
    SpeedLaw law;                ///< how the curvature field becomes a speed
    float speedScale = 1.f;      ///< F_A, voxels per unit time (> 0)
    float cfl = 0.5f;            ///< the fastest voxel moves cfl voxels per step, in (0, 0.9]
    int halfWidth = 4;           ///< narrow band half width, voxels (the paper's +-4), 2..16
    float seedRadius = 2.f;      ///< radius of each seed's initial sphere, voxels, in [0.5, 16]
    int reinitIterations = 1;    ///< re-initialization sweeps per time step, 1..8
    /// A front stops once the speed on its frontier (the voxels just outside
    /// its zero crossing) stays below stopSpeed x F_A for as long as
    /// stopWindow steps take at full speed (stopWindow cfl / F_A),
    /// or once it claimed no voxel for as long as a front at stopSpeed needs
    /// to cross two voxels.
    float stopSpeed = 0.1f;
    int stopWindow = 8;          ///< full-speed steps, >= 1
    int maxSteps = 0;            ///< global cap; 0: 20 x the shell's extent in voxels / cfl
    /// A front never runs faster than the slowest speed on the path it took
    /// to get there: each voxel a front claims records min(its speed, the
    /// record of the front's voxels next to it), and the front's speed at its
    /// frontier is capped by the records behind it. A front that squeezes
    /// through a gap of a crease then crawls on at the gap's speed instead of
    /// flooding the next part (docs/segmentation.md measures the effect).
    bool pathSpeedCap = true;
};

/// @brief Checks every field of @a options.
/// @throw ParameterError naming the first invalid one
void validateFrontOptions(const FrontOptions& options);

/// @brief Why a front stopped.
enum class FrontStop
{
    Running,   ///< not stopped yet
    Stalled,   ///< its frontier speed stayed below the threshold (high curvature ahead)
    Blocked,   ///< what is ahead of it belongs to other fronts
    Exhausted, ///< nothing of the shell is left ahead of it
    NoGrowth,  ///< it claimed no voxel for the growth window
    StepLimit, ///< the global step cap stopped it
};

/// @brief A short lower-case name ("stalled", "blocked", ...).
const char* frontStopName(FrontStop reason);

/// @brief What happened to one front.
struct FrontReport
{
    /// The position given to addSeed(): where the front started, world units.
    Eigen::Vector3f seed = Eigen::Vector3f::Zero();
    FrontStop reason = FrontStop::Running;
    int steps = 0;                 ///< lockstep time steps it ran for
    /// Times it moved: every step when it is as fast as the fastest front,
    /// less often when slower (it then moves by the time since its last
    /// move, within its own CFL step; FrontPropagator::step()).
    int moves = 0;
    float time = 0.f;              ///< engine time when it stopped
    std::size_t ownedVoxels = 0;   ///< shell voxels it owns
    std::size_t bandVoxels = 0;    ///< active voxels of its narrow band at the end
    /// Whether its zero crossing ever moved at the stop speed or faster; a
    /// front that stops without is one that never left where it started.
    bool moved = false;
};

/// @brief Totals of a run, for reports and benchmarks.
struct FrontStatistics
{
    int steps = 0;                    ///< lockstep time steps taken
    float time = 0.f;                 ///< engine time reached
    std::size_t advectedVoxels = 0;   ///< sum over steps and fronts of band voxels advected
    std::size_t reinitVoxels = 0;     ///< sum of voxels touched by re-initialization sweeps

    /// Where the band's work goes: of advectedVoxels, those with Phi > 0
    /// (ahead of their front), those deeper inside than Phi < -1.5 voxels
    /// (behind the crossing's stencil), and those on voxels another front
    /// owns (speed 0 there), each by its Phi and owner at the start of the
    /// step. The three overlap. Deterministic, like every count here.
    std::size_t outsideVoxels = 0;
    std::size_t deepInsideVoxels = 0;
    std::size_t otherFrontVoxels = 0;

    /// Seconds of the step's passes: the advection (with its leaf list),
    /// the band's rebuild (growth, leaf list, re-initialization sweeps), the trim, each
    /// summed over the fronts, and the settling of the claims. Fronts that
    /// run at once overlap, so with more than one thread the first three
    /// add up to more than the evolution's wall time; compare them as shares.
    double advectionSeconds = 0.0;
    double bandRebuildSeconds = 0.0;
    double trimSeconds = 0.0;
    double claimSeconds = 0.0;
};

/// @brief The engine. Typical use: construct, addSeed() per seed, run(),
///        then read fronts(), owners() and labelPoints().
class FrontPropagator
{
public:
    /// @param shell      active voxels = the domain (see Shell.h); uniform voxels
    /// @param curvature  the extended curvature measure c >= 0 on the shell's
    ///                   voxels (see CurvatureField.h), same transform
    /// @throw ParameterError for invalid options or mismatched grids
    FrontPropagator(openvdb::MaskGrid::ConstPtr shell, openvdb::FloatGrid::ConstPtr curvature,
                    const FrontOptions& options, Interrupter* interrupter = nullptr);
    ~FrontPropagator();
    FrontPropagator(const FrontPropagator&) = delete;
    FrontPropagator& operator=(const FrontPropagator&) = delete;

    /// @brief Adds a front: a sphere of options.seedRadius voxels around
    ///        @a position (world units), restricted to the shell voxels
    ///        connected to the seed's voxel. Front i is the i-th seed added.
    /// @throw ParameterError when @a position is not finite or its voxel is
    ///        not in the shell, or after the first step()
    void addSeed(const Eigen::Vector3f& position);

    /// @brief Advances the engine by one time step (timeStep(), sized for the
    ///        fastest front). A running front moves in it unless it is slower
    ///        than half that speed and can wait: it then moves later, by the
    ///        time since its last move, within its own CFL step
    ///        (FrontReport::moves counts its moves).
    /// @return false once every front has stopped
    /// @throw InterruptedError when the interrupter asks to stop
    bool step();

    /// @brief step() until every front stopped or the step cap is reached.
    void run();

    /// @brief Number of fronts (seeds).
    std::size_t frontCount() const;
    /// @brief The signed-distance grid of front @a i (world units, level-set
    ///        class, named "phi_<i>"); its band lies in the shell.
    openvdb::FloatGrid::ConstPtr front(std::size_t i) const;
    /// @brief Owner of every shell voxel: front index, or -1 where no front
    ///        arrived. Named "labels".
    openvdb::Int32Grid::ConstPtr owners() const;
    /// @brief The normalized speed s on the shell (named "speed") for the
    ///        Global and Fixed laws; empty for the Band law, whose speed
    ///        depends on the front.
    openvdb::FloatGrid::ConstPtr speed() const;
    /// @brief m and M of the Global and Fixed laws (what speed() was built
    ///        with; also its metadata speed_m, speed_M); std::nullopt for
    ///        the Band law, whose m and M are each front's band's.
    std::optional<std::pair<float, float>> speedRange() const;
    /// @brief Per-front reports, in seed order.
    const std::vector<FrontReport>& reports() const;
    /// @brief Totals of the run so far.
    const FrontStatistics& statistics() const;
    /// @brief The effective step cap (options.maxSteps or the derived one).
    int maxSteps() const;
    /// @brief Engine time of the next step: cfl / (speedScale s_max), where
    ///        s_max is the largest normalized speed on the running fronts'
    ///        frontiers (unowned voxels with 0 < Phi <= h next to a voxel the
    ///        front owns, where the path speed cap applies) in the last step,
    ///        so steps lengthen when every front is slow. Band voxels faster
    ///        than s_max are advected at s_max, so no voxel moves more than
    ///        cfl voxels (the CFL condition).
    float timeStep() const;
    /// @brief Engine time reached (sum of the steps taken).
    double time() const;

    /// @brief The label of each point: the front whose Phi, sampled
    ///        trilinearly at the point, is <= 0 (the most negative when
    ///        several; candidates are the owners of the 8 voxels around the
    ///        point, so segments never share a point), or -1.
    /// @param positions  N points, world units
    /// @return N labels in [-1, frontCount())
    std::vector<std::int32_t> labelPoints(const std::vector<Eigen::Vector3f>& positions) const;

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

} // namespace vdbseg
