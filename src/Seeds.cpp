#include <vdbseg/Seeds.h>

#include <vdbseg/Error.h>

#include "GraphSearch.h"
#include "io/ReaderSupport.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <queue>
#include <set>
#include <string_view>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

namespace vdbseg {

namespace {

std::string_view trim(std::string_view text)
{
    const auto isSpace = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
    while (!text.empty() && isSpace(text.front())) text.remove_prefix(1);
    while (!text.empty() && isSpace(text.back())) text.remove_suffix(1);
    return text;
}

/// Pieces of @a text between @a separator characters (empty pieces kept).
std::vector<std::string_view> split(std::string_view text, char separator)
{
    std::vector<std::string_view> pieces;
    for (std::size_t begin = 0;;) {
        const std::size_t end = text.find(separator, begin);
        pieces.push_back(text.substr(begin, end == std::string_view::npos ? std::string_view::npos : end - begin));
        if (end == std::string_view::npos) return pieces;
        begin = end + 1;
    }
}

/// Non-empty runs of @a text between spaces, tabs and commas.
std::vector<std::string_view> tokens(std::string_view text)
{
    std::vector<std::string_view> found;
    std::size_t begin = 0;
    const auto isSeparator = [](char c) { return c == ' ' || c == '\t' || c == ',' || c == '\r'; };
    while (begin < text.size()) {
        while (begin < text.size() && isSeparator(text[begin])) ++begin;
        std::size_t end = begin;
        while (end < text.size() && !isSeparator(text[end])) ++end;
        if (end > begin) found.push_back(text.substr(begin, end - begin));
        begin = end;
    }
    return found;
}

std::optional<std::uint64_t> parseIndex(std::string_view text)
{
    std::uint64_t value = 0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
    return value;
}

std::optional<double> parseNumber(std::string_view text)
{
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    double value = 0.0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
    return value;
}

/// "x y z" into a position request; @a where prefixes the messages.
template <class ErrorT>
SeedRequest parsePosition(const std::vector<std::string_view>& coordinates, const std::string& where,
                          std::string origin)
{
    SeedRequest request;
    request.kind = SeedRequest::Kind::Position;
    request.origin = std::move(origin);
    for (int axis = 0; axis < 3; ++axis) {
        const std::string token(coordinates[static_cast<std::size_t>(axis)]);
        const std::optional<double> value = parseNumber(token);
        if (!value) throw ErrorT(where + ": " + io::quoteToken(token) + " is not a number");
        if (!std::isfinite(*value)) {
            throw ErrorT(where + ": coordinate " + io::quoteToken(token) + " is not finite");
        }
        if (std::abs(*value) > std::numeric_limits<float>::max()) {
            throw ErrorT(where + ": coordinate " + io::quoteToken(token) +
                         " is beyond single precision, as the cloud's coordinates are");
        }
        request.position[axis] = static_cast<float>(*value);
    }
    return request;
}

SeedRequest indexRequest(std::uint64_t index, std::string origin)
{
    SeedRequest request;
    request.index = index;
    request.origin = std::move(origin);
    return request;
}

/// Otsu's threshold of @a values: the split of the sorted values that
/// maximizes the between-class variance, with values above the 99th
/// percentile clamped to it so that a few outliers cannot take a class.
float otsuThreshold(std::vector<float> values)
{
    if (values.empty()) return 0.f;
    std::sort(values.begin(), values.end());
    const std::size_t n = values.size();
    const float cap = values[(n - 1) * 99 / 100];
    for (float& value : values) value = std::min(value, cap);
    std::vector<double> prefix(n + 1, 0.0);
    for (std::size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + values[i];

    float threshold = cap; // no split: every value is low
    double bestVariance = -1.0;
    for (std::size_t k = 1; k < n; ++k) {
        if (values[k - 1] == values[k]) continue;
        const double w0 = static_cast<double>(k) / static_cast<double>(n);
        const double mean0 = prefix[k] / static_cast<double>(k);
        const double mean1 = (prefix[n] - prefix[k]) / static_cast<double>(n - k);
        const double variance = w0 * (1.0 - w0) * (mean0 - mean1) * (mean0 - mean1);
        if (variance > bestVariance) {
            bestVariance = variance;
            threshold = values[k - 1];
        }
    }
    return threshold;
}

/// Index of the largest @a score among @a candidates (ties: lowest index);
/// @a candidates must not be empty.
template <class ScoreT>
std::uint32_t argmax(const std::vector<std::uint32_t>& candidates, const ScoreT& score)
{
    std::uint32_t best = candidates.front();
    for (std::uint32_t p : candidates) {
        if (score(p) > score(best)) best = p;
    }
    return best;
}

} // namespace

std::vector<SeedRequest> parseSeedIndices(const std::string& text, const std::string& option)
{
    if (trim(text).empty()) throw ParameterError(option + ": empty seed list");
    std::vector<SeedRequest> requests;
    const std::vector<std::string_view> items = split(text, ',');
    for (std::size_t i = 0; i < items.size(); ++i) {
        const std::string item = "item " + std::to_string(i + 1);
        const std::string_view value = trim(items[i]);
        if (value.empty()) throw ParameterError(option + ": " + item + " is empty");
        const std::optional<std::uint64_t> index = parseIndex(value);
        if (!index) {
            throw ParameterError(option + ": " + item + " (" + io::quoteToken(value) +
                                 ") is not a point index (a non-negative integer)");
        }
        requests.push_back(indexRequest(*index, option + " " + item));
    }
    return requests;
}

std::vector<SeedRequest> parseSeedPositions(const std::string& text, const std::string& option)
{
    if (trim(text).empty()) throw ParameterError(option + ": empty seed list");
    std::vector<SeedRequest> requests;
    const std::vector<std::string_view> items = split(text, ';');
    for (std::size_t i = 0; i < items.size(); ++i) {
        const std::string where = option + " item " + std::to_string(i + 1);
        const std::vector<std::string_view> coordinates = tokens(items[i]);
        if (coordinates.empty()) throw ParameterError(where + " is empty");
        if (coordinates.size() != 3) {
            throw ParameterError(where + " (" + io::quoteToken(trim(items[i])) + ") needs 3 coordinates, got " +
                                 std::to_string(coordinates.size()));
        }
        requests.push_back(parsePosition<ParameterError>(coordinates, where, where));
    }
    return requests;
}

std::vector<SeedRequest> readSeedsFile(const std::filesystem::path& path)
{
    const std::string name = path.string();
    std::error_code error;
    const std::filesystem::file_status status = std::filesystem::status(path, error);
    if (std::filesystem::is_directory(status)) {
        throw InputError(name + ": is a directory, not a seeds file");
    }
    // A FIFO no one writes to would hold the open() beyond Ctrl-C's reach.
    if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
        throw InputError(name + ": not a regular file (save the seeds to a file first)");
    }
    std::ifstream file(path);
    if (!file) throw InputError(name + ": cannot open the seeds file");

    std::vector<SeedRequest> requests;
    std::string line;
    for (std::size_t number = 1; std::getline(file, line); ++number) {
        const std::string where = name + ":" + std::to_string(number);
        // A byte-order mark, which some Windows editors put before UTF-8 text.
        constexpr std::string_view kByteOrderMark = "\xEF\xBB\xBF";
        if (number == 1 && line.compare(0, kByteOrderMark.size(), kByteOrderMark) == 0) {
            line.erase(0, kByteOrderMark.size());
        }
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.find('\r') != std::string::npos) {
            throw InputError(where + ": " + std::string(io::kLoneCarriageReturns));
        }
        const std::vector<std::string_view> fields = tokens(std::string_view(line).substr(0, line.find('#')));
        if (fields.empty()) continue;
        if (fields.size() == 1) {
            const std::optional<std::uint64_t> index = parseIndex(fields[0]);
            if (!index) {
                throw InputError(where + ": " + io::quoteToken(fields[0]) +
                                 " is not a point index (a non-negative integer)");
            }
            requests.push_back(indexRequest(*index, where));
        } else if (fields.size() == 3) {
            requests.push_back(parsePosition<InputError>(fields, where, where));
        } else {
            throw InputError(where + ": expected a point index or 'x y z', got " +
                             std::to_string(fields.size()) + " values");
        }
    }
    if (file.bad()) throw InputError(name + ": read error");
    if (requests.empty()) throw InputError(name + ": no seed in the file");
    return requests;
}

AutoSeeds parseAutoSeeds(const std::string& text, const std::string& option)
{
    const std::string_view value = trim(text);
    if (value == "auto") return {true, 0};
    const std::optional<std::uint64_t> count = parseIndex(value);
    if (!count || *count == 0 || *count > std::numeric_limits<std::uint32_t>::max()) {
        throw ParameterError(option + ": expected a positive seed count or 'auto', got " +
                             io::quoteToken(value));
    }
    return {true, static_cast<std::size_t>(*count)};
}

SeedSpec parseSeedSpec(const SeedOptionStrings& options)
{
    SeedSpec spec;
    const auto append = [&spec](std::vector<SeedRequest> requests) {
        spec.explicitSeeds.insert(spec.explicitSeeds.end(), requests.begin(), requests.end());
    };
    if (options.indices) append(parseSeedIndices(*options.indices));
    if (options.positions) append(parseSeedPositions(*options.positions));
    if (options.file) append(readSeedsFile(*options.file));
    if (options.automatic) spec.automatic = parseAutoSeeds(*options.automatic);
    return spec;
}

namespace {

/// resolveSeeds() with @a nearest(position) finding the sample a position
/// snaps to.
template <class Nearest>
std::vector<Seed> resolveWith(const std::vector<SeedRequest>& requests,
                              const std::vector<Eigen::Vector3f>& positions, const Nearest& nearest)
{
    const std::size_t n = positions.size();
    std::vector<Seed> seeds;
    std::map<std::uint32_t, std::size_t> seedAt; // point -> position in seeds
    for (const SeedRequest& request : requests) {
        Seed seed;
        seed.origin = request.origin;
        if (request.kind == SeedRequest::Kind::Index) {
            if (request.index >= n) {
                throw InputError(request.origin + ": point index " + std::to_string(request.index) +
                                 " is out of range (the cloud has " + std::to_string(n) + " points)");
            }
            seed.point = static_cast<std::uint32_t>(request.index);
        } else {
            if (!request.position.allFinite()) {
                throw InputError(request.origin + ": seed position is not finite");
            }
            if (n == 0) throw InputError(request.origin + ": the cloud has no point");
            seed.point = nearest(request.position);
            seed.snapDistance = (positions[seed.point] - request.position).norm();
        }
        const auto [where, inserted] = seedAt.emplace(seed.point, seeds.size());
        if (!inserted) {
            throw InputError(request.origin + " and " + seeds[where->second].origin +
                             " are both point " + std::to_string(seed.point) +
                             " (two seeds on the same point)");
        }
        seeds.push_back(std::move(seed));
    }
    return seeds;
}

} // namespace

std::vector<Seed> resolveSeeds(const std::vector<SeedRequest>& requests,
                               const std::vector<Eigen::Vector3f>& positions,
                               const NeighborIndex& index)
{
    if (index.size() != positions.size()) {
        throw ParameterError("seeds: the neighbour index has " + std::to_string(index.size()) +
                             " points, the cloud " + std::to_string(positions.size()));
    }
    return resolveWith(requests, positions,
                       [&index](const Eigen::Vector3f& position) { return index.nearest(position); });
}

std::vector<Seed> resolveSeeds(const std::vector<SeedRequest>& requests,
                               const std::vector<Eigen::Vector3f>& positions)
{
    return resolveWith(requests, positions, [&positions](const Eigen::Vector3f& position) {
        // The nearest sample by a scan: the lowest index among equally near.
        using Best = std::pair<float, std::uint32_t>;
        return tbb::parallel_reduce(
                   tbb::blocked_range<std::size_t>(0, positions.size(), 16384),
                   Best{std::numeric_limits<float>::infinity(), 0},
                   [&](const tbb::blocked_range<std::size_t>& range, Best best) {
                       for (std::size_t i = range.begin(); i < range.end(); ++i) {
                           const float d2 = (positions[i] - position).squaredNorm();
                           if (d2 < best.first) best = {d2, static_cast<std::uint32_t>(i)};
                       }
                       return best;
                   },
                   [](const Best& a, const Best& b) { return std::min(a, b); })
            .second;
    });
}

SeedPlacement placeSeeds(const NeighborGraph& neighbors, const std::vector<float>& strength,
                         const AutoSeeds& howMany, const std::vector<std::uint32_t>& existing,
                         const SeedPlacementOptions& options, Interrupter* interrupter)
{
    ScopedOperation operation(interrupter, "seed placement");
    const std::size_t n = neighbors.size();
    if (!howMany.enabled) throw ParameterError("seed placement: automatic seeds were not requested");
    if (strength.size() != n) {
        throw ParameterError("seed placement: " + std::to_string(strength.size()) +
                             " boundary strengths for " + std::to_string(n) + " points");
    }
    for (std::size_t i = 0; i < n; ++i) {
        if (!(strength[i] >= 0.f) || !std::isfinite(strength[i])) {
            throw InputError("seed placement: boundary strength of point " + std::to_string(i) +
                             " is negative or not finite (" + std::to_string(strength[i]) + ")");
        }
    }
    std::vector<char> taken(n, 0);
    for (std::uint32_t seed : existing) {
        if (seed >= n) {
            throw ParameterError("seed placement: existing seed " + std::to_string(seed) +
                                 " is out of range for " + std::to_string(n) + " points");
        }
        taken[seed] = 1;
    }
    if (!std::isfinite(options.lowStrengthThreshold)) {
        throw ParameterError("seed placement: lowStrengthThreshold is not finite");
    }
    if (!(options.minRegionFraction >= 0.0 && options.minRegionFraction <= 1.0)) {
        throw ParameterError("seed placement: minRegionFraction must be in [0, 1], got " +
                             std::to_string(options.minRegionFraction));
    }

    const NeighborGraph graph = symmetrizeNeighborGraph(neighbors);
    SeedPlacement placement;
    placement.lowStrengthThreshold =
        options.lowStrengthThreshold >= 0.f ? options.lowStrengthThreshold : otsuThreshold(strength);
    std::vector<char> low(n, 0);
    std::vector<std::uint32_t> highPoints;
    for (std::uint32_t i = 0; i < n; ++i) {
        low[i] = strength[i] <= placement.lowStrengthThreshold;
        if (!low[i]) highPoints.push_back(i);
    }
    placement.lowStrengthPoints = n - highPoints.size();

    checkInterrupt(interrupter, 10);
    std::vector<float> depth(n, detail::kUnreached);
    detail::lowerGeodesicDistances(graph, highPoints, depth);

    // Flat regions are components of the low points eroded by one graph
    // step: k-NN edges reach over a thin band of high points (two points
    // either side of a crease are neighbours), but a point whose neighbours
    // reach over the band has band points among them.
    checkInterrupt(interrupter, 40);
    std::vector<char> core(low);
    for (std::uint32_t p = 0; p < n; ++p) {
        for (std::size_t e = graph.offsets[p]; core[p] && e < graph.offsets[p + 1]; ++e) {
            core[p] = low[graph.indices[e]];
        }
    }
    const detail::Components regions = detail::findComponents(graph, core);
    const std::size_t minRegionSize = std::max<std::size_t>(
        options.minRegionPoints,
        static_cast<std::size_t>(std::ceil(options.minRegionFraction * static_cast<double>(n))));
    for (const auto& region : regions.points) {
        if (region.size() >= minRegionSize) ++placement.flatRegions;
    }
    const auto deeper = [&depth](std::uint32_t p) { return depth[p]; };

    if (howMany.count > 0) {
        std::vector<std::uint32_t> candidates;
        for (std::uint32_t i = 0; i < n; ++i) {
            if (low[i] && !taken[i]) candidates.push_back(i);
        }
        if (howMany.count > candidates.size()) {
            throw ParameterError("seed placement: " + std::to_string(howMany.count) +
                                 " automatic seeds asked for, but only " + std::to_string(candidates.size()) +
                                 " free low-strength points (threshold " +
                                 std::to_string(placement.lowStrengthThreshold) + ")");
        }
        std::vector<float> toSeeds(n, detail::kUnreached);
        detail::lowerGeodesicDistances(graph, existing, toSeeds);
        for (std::size_t s = 0; s < howMany.count; ++s) {
            checkInterrupt(interrupter, static_cast<int>(40 + 60 * s / howMany.count));
            const std::uint32_t seed = argmax(candidates, [&](std::uint32_t p) {
                return taken[p] ? -1.f : std::min(toSeeds[p], depth[p]);
            });
            taken[seed] = 1;
            placement.seeds.push_back(seed);
            detail::lowerGeodesicDistances(graph, {seed}, toSeeds);
        }
        return placement;
    }

    // A low existing seed claims the region of its geodesically nearest core
    // point, so that a seed picked near a region's border still counts.
    std::vector<char> seeded(regions.points.size(), 0);
    if (!existing.empty()) {
        std::vector<std::int32_t> region(regions.componentOf);
        std::vector<std::uint32_t> corePoints;
        for (std::uint32_t p = 0; p < n; ++p) {
            if (core[p]) corePoints.push_back(p);
        }
        std::vector<float> toCore(n, detail::kUnreached);
        detail::lowerGeodesicDistances(graph, corePoints, toCore, &region);
        for (std::uint32_t seed : existing) {
            if (low[seed] && region[seed] >= 0) seeded[static_cast<std::size_t>(region[seed])] = 1;
        }
    }
    for (std::size_t r = 0; r < regions.points.size(); ++r) {
        if (regions.points[r].size() < minRegionSize || seeded[r]) continue;
        placement.seeds.push_back(argmax(regions.points[r], deeper));
    }
    if (placement.seeds.empty() && existing.empty() && placement.lowStrengthPoints > 0) {
        // Nothing large enough: the largest region, or when erosion left
        // nothing, the deepest low point.
        std::vector<std::uint32_t> fallback;
        for (const auto& candidate : regions.points) {
            if (candidate.size() > fallback.size()) fallback = candidate;
        }
        if (fallback.empty()) {
            for (std::uint32_t p = 0; p < n; ++p) {
                if (low[p]) fallback.push_back(p);
            }
        }
        placement.seeds.push_back(argmax(fallback, deeper));
    }
    return placement;
}

std::vector<Seed> selectSeeds(const SeedSpec& spec, const std::vector<Eigen::Vector3f>& positions,
                              const NeighborIndex& index, const NeighborGraph& neighbors,
                              const std::vector<float>& strength, const SeedPlacementOptions& options,
                              Interrupter* interrupter)
{
    if (spec.empty()) {
        throw ParameterError("no seeds: give --seeds, --seed-points, --seeds-file or --auto-seeds");
    }
    std::vector<Seed> seeds = resolveSeeds(spec.explicitSeeds, positions, index);
    if (spec.automatic.enabled) {
        const SeedPlacement placement =
            placeSeeds(neighbors, strength, spec.automatic, seedPoints(seeds), options, interrupter);
        for (std::uint32_t point : placement.seeds) seeds.push_back({point, "automatic", 0.f});
    }
    if (seeds.empty()) throw InputError("seeds: automatic placement found no low-strength point");
    return seeds;
}

std::vector<std::uint32_t> seedPoints(const std::vector<Seed>& seeds)
{
    std::vector<std::uint32_t> points;
    points.reserve(seeds.size());
    for (const Seed& seed : seeds) points.push_back(seed.point);
    return points;
}

std::vector<std::uint32_t> frontStartPoints(const std::vector<Seed>& seeds,
                                            const NeighborGraph& neighbors,
                                            const std::vector<float>& speed, float minSpeed,
                                            float reach)
{
    const std::size_t n = neighbors.size();
    if (speed.size() != n) {
        throw ParameterError("front starts: " + std::to_string(speed.size()) + " speeds for " +
                             std::to_string(n) + " points");
    }
    std::set<std::uint32_t> taken;
    for (const Seed& seed : seeds) {
        if (seed.point >= n) {
            throw ParameterError("front starts: seed point " + std::to_string(seed.point) +
                                 " is out of range");
        }
        taken.insert(seed.point);
    }
    std::vector<std::uint32_t> starts;
    starts.reserve(seeds.size());
    using Entry = std::pair<float, std::uint32_t>; // path length, point: ties by index
    for (const Seed& seed : seeds) {
        std::uint32_t start = seed.point;
        if (speed[seed.point] < minSpeed && reach > 0.f) {
            // Dijkstra from the seed, bounded by reach; only the few points
            // within reach are ever stored.
            std::set<std::uint32_t> settled;
            std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
            queue.push({0.f, seed.point});
            while (!queue.empty()) {
                const auto [length, point] = queue.top();
                queue.pop();
                if (!settled.insert(point).second) continue;
                if (speed[point] >= minSpeed && taken.count(point) == 0) {
                    start = point;
                    break;
                }
                for (std::size_t e = neighbors.offsets[point]; e < neighbors.offsets[point + 1]; ++e) {
                    const float next = length + neighbors.distances[e];
                    if (next <= reach && settled.count(neighbors.indices[e]) == 0) {
                        queue.push({next, neighbors.indices[e]});
                    }
                }
            }
        }
        taken.insert(start);
        starts.push_back(start);
    }
    return starts;
}

std::vector<SeedRequest> seedsFromLabels(const std::vector<Eigen::Vector3f>& positions,
                                         const std::vector<std::int32_t>& labels)
{
    if (positions.size() != labels.size()) {
        throw ParameterError("seedsFromLabels: " + std::to_string(labels.size()) + " labels for " +
                             std::to_string(positions.size()) + " points");
    }
    std::map<std::int32_t, std::vector<std::uint32_t>> members;
    for (std::size_t i = 0; i < labels.size(); ++i) {
        if (labels[i] >= 0) members[labels[i]].push_back(static_cast<std::uint32_t>(i));
    }
    if (members.empty()) throw ParameterError("seedsFromLabels: no point has a label >= 0");

    std::vector<SeedRequest> seeds;
    for (const auto& [label, points] : members) {
        // Distance to the other labels' points through one k-d tree over
        // them; a part alone in the cloud takes its first point.
        std::vector<Eigen::Vector3f> others;
        for (std::size_t i = 0; i < labels.size(); ++i) {
            if (labels[i] >= 0 && labels[i] != label) others.push_back(positions[i]);
        }
        // Among the points at least half as far from the other parts as the
        // farthest one, the one nearest to the part's centroid: the tip of an
        // elongated part (a tail) is the farthest point but a poor seed.
        std::vector<float> clearance(points.size(), std::numeric_limits<float>::max());
        if (!others.empty()) {
            const NeighborIndex index(others);
            std::vector<std::uint32_t> found;
            std::vector<float> distances2;
            for (std::size_t j = 0; j < points.size(); ++j) {
                index.knn(positions[points[j]], 1, found, distances2);
                clearance[j] = distances2[0];
            }
        }
        const float widest = *std::max_element(clearance.begin(), clearance.end());
        Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
        for (std::uint32_t p : points) centroid += positions[p].cast<double>();
        centroid /= static_cast<double>(points.size());
        std::uint32_t best = points.front();
        double bestDistance = std::numeric_limits<double>::max();
        for (std::size_t j = 0; j < points.size(); ++j) {
            if (clearance[j] < 0.25f * widest) continue; // squared: half the distance
            const double d = (positions[points[j]].cast<double>() - centroid).squaredNorm();
            if (d < bestDistance) {
                bestDistance = d;
                best = points[j];
            }
        }
        SeedRequest request;
        request.kind = SeedRequest::Kind::Index;
        request.index = best;
        request.origin = "part " + std::to_string(label);
        seeds.push_back(request);
    }
    return seeds;
}

} // namespace vdbseg
