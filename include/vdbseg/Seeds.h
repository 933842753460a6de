/// @file Seeds.h
/// @brief Seeds of the level-set fronts: parsing the ways a user names them,
///        validating them against a cloud, and placing them automatically.
///
/// The `segment` command's options map one to one onto this header:
///
///     --seeds I,J,K            parseSeedIndices()
///     --seed-points "x y z; x y z"  parseSeedPositions() (nearest sample)
///     --seeds-file F           readSeedsFile() (an index or "x y z" a line)
///     --auto-seeds N | auto    parseAutoSeeds(), placeSeeds()
///
/// The CLI fills a SeedOptionStrings, calls parseSeedSpec() while parsing its
/// arguments (syntax errors are usage errors), then selectSeeds() once the
/// cloud, its neighbour graph and its boundary strength are known. Seed i is
/// front i: its label in the segmentation. See docs/seeds.md.
#pragma once

#include <vdbseg/Interrupter.h>
#include <vdbseg/NeighborIndex.h>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace vdbseg {

/// @brief One seed as the user gave it, before it is matched to the cloud.
struct SeedRequest
{
    enum class Kind { Index, Position };
    Kind kind = Kind::Index;
    std::uint64_t index = 0;                           ///< Kind::Index: a point index
    Eigen::Vector3f position = Eigen::Vector3f::Zero(); ///< Kind::Position: world units, finite
    /// Where it came from, for messages: "--seeds item 2", "seeds.txt:4".
    std::string origin;
};

/// @brief How many seeds automatic placement adds.
struct AutoSeeds
{
    bool enabled = false;
    /// Seeds to add; 0 means "choose the count" (`--auto-seeds auto`: one
    /// seed per flat region, see placeSeeds()).
    std::size_t count = 0;
};

/// @brief Every seed the user asked for.
struct SeedSpec
{
    /// Explicit seeds in the order given: --seeds, then --seed-points, then
    /// --seeds-file.
    std::vector<SeedRequest> explicitSeeds;
    /// Added after the explicit seeds, away from them.
    AutoSeeds automatic;

    /// @brief True when no seed at all was asked for.
    bool empty() const { return explicitSeeds.empty() && !automatic.enabled; }
};

/// @brief The raw values of the seed options; std::nullopt = option absent.
struct SeedOptionStrings
{
    std::optional<std::string> indices;   ///< --seeds
    std::optional<std::string> positions; ///< --seed-points
    std::optional<std::string> file;      ///< --seeds-file
    std::optional<std::string> automatic; ///< --auto-seeds
};

/// @brief Parses "I,J,K": non-negative integer point indices separated by
///        commas (spaces around them are allowed).
/// @param option  names the option in messages
/// @throw ParameterError naming @a option and the item, for an empty list, an
///        empty item or an item that is not a non-negative integer
std::vector<SeedRequest> parseSeedIndices(const std::string& text,
                                          const std::string& option = "--seeds");

/// @brief Parses "x y z; x y z": positions (world units) separated by
///        semicolons, three finite numbers each, separated by spaces or commas.
/// @throw ParameterError naming @a option and the item, for an empty list, an
///        empty item, a wrong number of coordinates, a bad or non-finite number
std::vector<SeedRequest> parseSeedPositions(const std::string& text,
                                            const std::string& option = "--seed-points");

/// @brief Reads a seeds file: one seed a line, either a point index or
///        "x y z" (spaces, tabs or commas between numbers). Blank lines and
///        everything after '#' are ignored; CRLF line ends are accepted.
/// @throw InputError naming the file (and line) when it cannot be read, holds
///        no seed, or a line is neither an index nor three finite numbers
std::vector<SeedRequest> readSeedsFile(const std::filesystem::path& path);

/// @brief Parses "N" (a positive count) or "auto".
/// @throw ParameterError naming @a option otherwise
AutoSeeds parseAutoSeeds(const std::string& text, const std::string& option = "--auto-seeds");

/// @brief Parses every option given (reads the seeds file).
/// @throw ParameterError for bad option text, InputError for a bad seeds file
SeedSpec parseSeedSpec(const SeedOptionStrings& options);

/// @brief A seed matched to a point of the cloud.
struct Seed
{
    std::uint32_t point = 0;  ///< index into the cloud
    std::string origin;       ///< as in SeedRequest, or "automatic"
    /// Distance from the requested position to the chosen sample (world
    /// units); 0 for indices and automatic seeds.
    float snapDistance = 0.f;
};

/// @brief Matches explicit seeds to the cloud: an index is taken as it is, a
///        position snaps to its nearest sample.
/// @param positions  the N points @a index was built over
/// @throw InputError when an index is >= N, a position is not finite, or two
///        seeds land on the same point (naming both)
std::vector<Seed> resolveSeeds(const std::vector<SeedRequest>& requests,
                               const std::vector<Eigen::Vector3f>& positions,
                               const NeighborIndex& index);

/// @brief resolveSeeds() without a k-d tree: a position snaps to its nearest
///        sample by a parallel scan of the N points (the lowest index among
///        equally near ones). For a few seeds in a large cloud that has no
///        index yet, the scans cost less than building one.
/// @throw as resolveSeeds()
std::vector<Seed> resolveSeeds(const std::vector<SeedRequest>& requests,
                               const std::vector<Eigen::Vector3f>& positions);

/// @brief Tuning of placeSeeds(). The defaults suit clouds of 10^4 to 10^6
///        points.
struct SeedPlacementOptions
{
    /// Points with strength <= this are "low" (flat) and may hold a seed.
    /// Negative: chosen by Otsu's method on the strengths (values above the
    /// 99th percentile clamped to it first, so that outliers cannot set it).
    float lowStrengthThreshold = -1.f;
    /// With automatic counting, a flat region holds a seed only if it has at
    /// least max(minRegionPoints, minRegionFraction * N) points.
    std::size_t minRegionPoints = 20;
    double minRegionFraction = 0.005;
};

/// @brief What placeSeeds() did.
struct SeedPlacement
{
    std::vector<std::uint32_t> seeds;  ///< the new seeds, in placement order
    float lowStrengthThreshold = 0.f;  ///< threshold used
    std::size_t lowStrengthPoints = 0; ///< points at or below it
    /// Flat regions (connected low points) large enough to count.
    std::size_t flatRegions = 0;
};

/// @brief Places seeds automatically, in low-strength points far from each
///        other and from boundaries.
///
/// Low points are those with strength <= the threshold; "depth" is the
/// geodesic (graph) distance from a point to the nearest high point.
/// - A count N: farthest-point sampling over the low points with the score
///   min(geodesic distance to the nearest seed, depth): the first seed is the
///   deepest low point (when there are no @a existing seeds), each next one
///   the low point of highest score.
/// - Automatic count: one seed at the deepest point of each flat region (a
///   connected component of the low points eroded by one graph step, of the
///   minimum size) that holds no existing seed; a low existing seed counts
///   for the region nearest to it. If that leaves no seed at all, the
///   largest region gets one.
/// Ties go to the lowest point index: the result depends only on the data.
///
/// @param neighbors  neighbour graph over the N points (symmetrized here);
///                   its distances are the geodesic edge lengths
/// @param strength   N values >= 0, high = likely part boundary (e.g. a
///                   curvature magnitude)
/// @param existing   seeds already chosen (e.g. explicit ones); the new
///                   seeds avoid them
/// @throw ParameterError when @a howMany is not enabled or asks for more
///        seeds than there are free low points, when the sizes disagree, an
///        existing seed is out of range or an option is out of range;
///        InputError when a strength is negative or not finite
SeedPlacement placeSeeds(const NeighborGraph& neighbors, const std::vector<float>& strength,
                         const AutoSeeds& howMany, const std::vector<std::uint32_t>& existing = {},
                         const SeedPlacementOptions& options = {}, Interrupter* interrupter = nullptr);

/// @brief All seeds of @a spec: the explicit ones resolved, then the
///        automatic ones placed around them.
/// @param strength  N boundary strengths; used (and required) only when
///                  @a spec asks for automatic seeds
/// @throw ParameterError when @a spec is empty (no seed given); otherwise
///        see resolveSeeds() and placeSeeds()
std::vector<Seed> selectSeeds(const SeedSpec& spec, const std::vector<Eigen::Vector3f>& positions,
                              const NeighborIndex& index, const NeighborGraph& neighbors,
                              const std::vector<float>& strength,
                              const SeedPlacementOptions& options = {},
                              Interrupter* interrupter = nullptr);

/// @brief The point indices of @a seeds, in order (what the fronts take).
std::vector<std::uint32_t> seedPoints(const std::vector<Seed>& seeds);

/// @brief Where each seed's front starts. A seed on a slow point (speed below
///        @a minSpeed: inside a crease zone, where its front would stall
///        within a few steps and leave its part to the neighbouring segments)
///        starts instead from the point nearest to it along @a neighbors
///        (shortest path, edge lengths = graph distances) whose speed is at
///        least @a minSpeed and that is no other seed's point or start
///        (seeds are taken in order), searched within the path length
///        @a reach; a seed with no such point within reach starts where it
///        is. The nearest fast point lies on the seed's side of the crease it
///        sits in: a path to the other side crosses the crease's slow centre
///        first. Ties go to the lower point index.
/// @param neighbors  neighbour graph over the N points (rows need not be
///                   symmetric)
/// @param speed      N normalized speeds in [0, 1] (see SpeedField.h)
/// @param reach      world units, >= 0 (0: every seed starts where it is)
/// @return one point index per seed, in seed order
/// @throw ParameterError when the sizes disagree or a seed is out of range
std::vector<std::uint32_t> frontStartPoints(const std::vector<Seed>& seeds,
                                            const NeighborGraph& neighbors,
                                            const std::vector<float>& speed, float minSpeed,
                                            float reach);

/// @brief One seed per part of a known labeling (e.g. a generated shape's
///        ground truth): for each label >= 0, in increasing label order, the
///        point nearest to the part's centroid among the points at least half
///        as far (Euclidean) from every other part as the part's farthest
///        point; ties go to the lowest index. This is how the benchmarks and
///        the demo place "one seed per true part".
/// @param positions  N points, world units
/// @param labels     N labels; negative ones are ignored
/// @throw ParameterError when the sizes differ or no label is >= 0
std::vector<SeedRequest> seedsFromLabels(const std::vector<Eigen::Vector3f>& positions,
                                         const std::vector<std::int32_t>& labels);

} // namespace vdbseg
