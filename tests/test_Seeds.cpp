// Seeds: every way to name them, every error, and automatic placement on a
// cube (one seed per face, never on a high-strength point).
#include <vdbseg/Error.h>
#include <vdbseg/Seeds.h>

#include "SyntheticSurfaces.h"
#include "TestSupport.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace {

using vdbseg::AutoSeeds;
using vdbseg::SeedRequest;

/// Runs @a call, expects an ErrorT whose one-line message contains every
/// string of @a fragments.
template <class ErrorT, class CallT>
void expectError(const CallT& call, const std::vector<std::string>& fragments)
{
    try {
        call();
        ADD_FAILURE() << "no error; expected one mentioning " << fragments.front();
    } catch (const ErrorT& error) {
        const std::string message = error.what();
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
        for (const std::string& fragment : fragments) {
            EXPECT_NE(message.find(fragment), std::string::npos) << "'" << message << "' lacks '" << fragment << "'";
        }
    }
}

TEST(SeedParsing, Indices)
{
    const std::vector<SeedRequest> seeds = vdbseg::parseSeedIndices(" 3, 17 ,42");
    ASSERT_EQ(seeds.size(), 3u);
    EXPECT_EQ(seeds[0].kind, SeedRequest::Kind::Index);
    EXPECT_EQ(seeds[0].index, 3u);
    EXPECT_EQ(seeds[1].index, 17u);
    EXPECT_EQ(seeds[2].index, 42u);
    EXPECT_EQ(seeds[1].origin, "--seeds item 2");
}

TEST(SeedParsing, IndexErrorsNameTheOptionAndItem)
{
    using vdbseg::ParameterError;
    const auto parse = [](const char* text) { return [text] { vdbseg::parseSeedIndices(text); }; };
    expectError<ParameterError>(parse(""), {"--seeds", "empty seed list"});
    expectError<ParameterError>(parse("  "), {"--seeds", "empty seed list"});
    expectError<ParameterError>(parse("1,,2"), {"--seeds", "item 2", "empty"});
    expectError<ParameterError>(parse("1,2,"), {"--seeds", "item 3", "empty"});
    expectError<ParameterError>(parse("1,abc"), {"--seeds", "item 2", "'abc'", "not a point index"});
    expectError<ParameterError>(parse("-1"), {"item 1", "'-1'"});
    expectError<ParameterError>(parse("+4"), {"item 1", "'+4'"});
    expectError<ParameterError>(parse("1.5"), {"item 1", "'1.5'"});
    expectError<ParameterError>(parse("1 2"), {"item 1", "'1 2'"});
    expectError<ParameterError>(parse("99999999999999999999999"), {"item 1"});
}

TEST(SeedParsing, Positions)
{
    const std::vector<SeedRequest> seeds = vdbseg::parseSeedPositions("0 0 1; 1.5,-2e-1, 3 ;\t4 5 6");
    ASSERT_EQ(seeds.size(), 3u);
    EXPECT_EQ(seeds[0].kind, SeedRequest::Kind::Position);
    EXPECT_EQ(seeds[0].position, Eigen::Vector3f(0.f, 0.f, 1.f));
    EXPECT_EQ(seeds[1].position, Eigen::Vector3f(1.5f, -0.2f, 3.f));
    EXPECT_EQ(seeds[2].position, Eigen::Vector3f(4.f, 5.f, 6.f));
    EXPECT_EQ(seeds[2].origin, "--seed-points item 3");
}

TEST(SeedParsing, PositionErrorsNameTheOptionAndItem)
{
    using vdbseg::ParameterError;
    const auto parse = [](const char* text) { return [text] { vdbseg::parseSeedPositions(text); }; };
    expectError<ParameterError>(parse(""), {"--seed-points", "empty seed list"});
    expectError<ParameterError>(parse("1 2 3;"), {"--seed-points", "item 2", "empty"});
    expectError<ParameterError>(parse("1 2 3; 1 2"), {"item 2", "needs 3 coordinates, got 2"});
    expectError<ParameterError>(parse("1 2 3 4"), {"item 1", "got 4"});
    expectError<ParameterError>(parse("1 2 x"), {"item 1", "'x'", "not a number"});
    expectError<ParameterError>(parse("1 2 3; nan 0 0"), {"item 2", "'nan'", "not finite"});
    expectError<ParameterError>(parse("inf 0 0"), {"'inf'", "not finite"});
    expectError<ParameterError>(parse("1e39 0 0"), {"'1e39'", "beyond single precision"});
}

TEST(SeedParsing, File)
{
    const vdbseg::test::TempDir folder;
    const auto path = folder.file("seeds.txt");
    vdbseg::test::writeFileBytes(path, "# seeds for the test\n12\r\n\n  0.5 1 -2  # a position\n"
                                       "7\n3,4,5\n");
    const std::vector<SeedRequest> seeds = vdbseg::readSeedsFile(path);
    ASSERT_EQ(seeds.size(), 4u);
    EXPECT_EQ(seeds[0].kind, SeedRequest::Kind::Index);
    EXPECT_EQ(seeds[0].index, 12u);
    EXPECT_EQ(seeds[0].origin, path.string() + ":2");
    EXPECT_EQ(seeds[1].kind, SeedRequest::Kind::Position);
    EXPECT_EQ(seeds[1].position, Eigen::Vector3f(0.5f, 1.f, -2.f));
    EXPECT_EQ(seeds[1].origin, path.string() + ":4");
    EXPECT_EQ(seeds[2].index, 7u);
    EXPECT_EQ(seeds[3].position, Eigen::Vector3f(3.f, 4.f, 5.f));

    // A UTF-8 byte-order mark before the first line is not part of it.
    vdbseg::test::writeFileBytes(path, "\xEF\xBB\xBF" "12\n7\n");
    const std::vector<SeedRequest> marked = vdbseg::readSeedsFile(path);
    ASSERT_EQ(marked.size(), 2u);
    EXPECT_EQ(marked[0].index, 12u);
}

TEST(SeedParsing, FileErrorsNameTheFileAndLine)
{
    using vdbseg::InputError;
    const vdbseg::test::TempDir folder;
    const auto path = folder.file("seeds.txt");
    const auto read = [&path](const std::string& content) {
        vdbseg::test::writeFileBytes(path, content);
        return [&path] { vdbseg::readSeedsFile(path); };
    };
    const std::string name = path.string();
    expectError<InputError>(read("1\n2 3\n"), {name + ":2", "expected a point index or 'x y z', got 2"});
    expectError<InputError>(read("1\nabc\n"), {name + ":2", "'abc'", "not a point index"});
    expectError<InputError>(read("-3\n"), {name + ":1", "'-3'"});
    expectError<InputError>(read("1 2 nan\n"), {name + ":1", "'nan'", "not finite"});
    expectError<InputError>(read("1 2 y\n"), {name + ":1", "'y'", "not a number"});
    // A control character in a token would end what() early (a NUL) or
    // garble the terminal: it is shown as '?', and the message is whole.
    expectError<InputError>(read(std::string("1\n20\0" "30\n", 8)), {name + ":2", "'20?30'", "not a point index"});
    expectError<InputError>(read("1 2 \x1b[2J\n"), {name + ":1", "'?[2J'", "not a number"});
    expectError<InputError>(read("# nothing\n\n"), {name, "no seed in the file"});
    expectError<InputError>(read(""), {name, "no seed in the file"});
    expectError<InputError>([&] { vdbseg::readSeedsFile(folder.file("absent.txt")); },
                            {"absent.txt", "cannot open"});
    expectError<InputError>([&] { vdbseg::readSeedsFile(folder.path()); }, {"is a directory"});
}

TEST(SeedParsing, AutoSeeds)
{
    const AutoSeeds automatic = vdbseg::parseAutoSeeds("auto");
    EXPECT_TRUE(automatic.enabled);
    EXPECT_EQ(automatic.count, 0u);
    const AutoSeeds six = vdbseg::parseAutoSeeds("6");
    EXPECT_TRUE(six.enabled);
    EXPECT_EQ(six.count, 6u);
    for (const char* bad : {"0", "-3", "x", "", "2.5", "Auto", "99999999999"}) {
        expectError<vdbseg::ParameterError>([bad] { vdbseg::parseAutoSeeds(bad); },
                                            {"--auto-seeds", "positive seed count or 'auto'"});
    }
}

TEST(SeedParsing, SpecCombinesTheOptionsInOrder)
{
    const vdbseg::test::TempDir folder;
    vdbseg::test::writeFileBytes(folder.file("s.txt"), "9\n");
    vdbseg::SeedOptionStrings options;
    EXPECT_TRUE(vdbseg::parseSeedSpec(options).empty());
    options.file = folder.file("s.txt").string();
    options.positions = "1 1 1";
    options.indices = "4,5";
    options.automatic = "3";
    const vdbseg::SeedSpec spec = vdbseg::parseSeedSpec(options);
    ASSERT_EQ(spec.explicitSeeds.size(), 4u);
    EXPECT_EQ(spec.explicitSeeds[0].index, 4u);
    EXPECT_EQ(spec.explicitSeeds[1].index, 5u);
    EXPECT_EQ(spec.explicitSeeds[2].kind, SeedRequest::Kind::Position);
    EXPECT_EQ(spec.explicitSeeds[3].index, 9u);
    EXPECT_TRUE(spec.automatic.enabled);
    EXPECT_EQ(spec.automatic.count, 3u);
    // An option given with an empty value is an error, not "absent".
    options.indices = "";
    EXPECT_THROW(vdbseg::parseSeedSpec(options), vdbseg::ParameterError);
}

/// A 10 x 10 grid in the plane z = 0 with spacing 1.
std::vector<Eigen::Vector3f> gridPositions()
{
    std::vector<Eigen::Vector3f> positions;
    for (int i = 0; i < 10; ++i) {
        for (int j = 0; j < 10; ++j) positions.emplace_back(static_cast<float>(i), static_cast<float>(j), 0.f);
    }
    return positions;
}

TEST(SeedResolution, IndicesAndNearestSamples)
{
    const std::vector<Eigen::Vector3f> positions = gridPositions();
    const vdbseg::NeighborIndex index(positions);
    const std::vector<vdbseg::Seed> seeds = vdbseg::resolveSeeds(
        vdbseg::parseSeedSpec({std::string("5"), std::string("2.2 3.1 0.4; 9 9 9"), {}, {}}).explicitSeeds, positions,
        index);
    ASSERT_EQ(seeds.size(), 3u);
    EXPECT_EQ(seeds[0].point, 5u);
    EXPECT_EQ(seeds[0].snapDistance, 0.f);
    EXPECT_EQ(seeds[1].point, 23u); // (2, 3, 0)
    EXPECT_NEAR(seeds[1].snapDistance, std::sqrt(0.04f + 0.01f + 0.16f), 1e-6f);
    EXPECT_EQ(seeds[2].point, 99u);
    EXPECT_EQ(seeds[2].origin, "--seed-points item 2");
    EXPECT_EQ(vdbseg::seedPoints(seeds), (std::vector<std::uint32_t>{5, 23, 99}));

    // Without a k-d tree, the scan finds the same samples.
    const std::vector<vdbseg::Seed> scanned = vdbseg::resolveSeeds(
        vdbseg::parseSeedSpec({std::string("5"), std::string("2.2 3.1 0.4; 9 9 9"), {}, {}}).explicitSeeds,
        positions);
    ASSERT_EQ(scanned.size(), seeds.size());
    for (std::size_t k = 0; k < seeds.size(); ++k) {
        EXPECT_EQ(scanned[k].point, seeds[k].point) << k;
        EXPECT_EQ(scanned[k].snapDistance, seeds[k].snapDistance) << k;
        EXPECT_EQ(scanned[k].origin, seeds[k].origin) << k;
    }
}

TEST(SeedResolution, InvalidSeedsAreClearErrors)
{
    using vdbseg::InputError;
    const std::vector<Eigen::Vector3f> positions = gridPositions();
    const vdbseg::NeighborIndex index(positions);
    const auto resolve = [&](const vdbseg::SeedOptionStrings& options) {
        return [&positions, &index, options] {
            vdbseg::resolveSeeds(vdbseg::parseSeedSpec(options).explicitSeeds, positions, index);
        };
    };
    expectError<InputError>(resolve({std::string("3,100"), {}, {}, {}}),
                            {"--seeds item 2", "point index 100", "out of range", "100 points"});
    expectError<InputError>(resolve({std::string("3,7,3"), {}, {}, {}}),
                            {"--seeds item 3", "--seeds item 1", "both point 3", "same point"});
    expectError<InputError>(resolve({std::string("23"), std::string("2.4 2.9 0"), {}, {}}),
                            {"--seed-points item 1", "--seeds item 1", "both point 23"});
    SeedRequest notFinite;
    notFinite.kind = SeedRequest::Kind::Position;
    notFinite.position = Eigen::Vector3f(NAN, 0.f, 0.f);
    notFinite.origin = "made by hand";
    expectError<InputError>([&] { vdbseg::resolveSeeds({notFinite}, positions, index); },
                            {"made by hand", "not finite"});
    expectError<InputError>([&] { vdbseg::resolveSeeds({notFinite}, positions); },
                            {"made by hand", "not finite"});
    expectError<InputError>(
        [&] { vdbseg::resolveSeeds(vdbseg::parseSeedSpec({std::string("23"), std::string("2.4 2.9 0"), {}, {}}).explicitSeeds, positions); },
        {"--seed-points item 1", "--seeds item 1", "both point 23"});
    const std::vector<Eigen::Vector3f> none;
    const vdbseg::NeighborIndex emptyIndex(none);
    expectError<InputError>([&] { vdbseg::resolveSeeds(vdbseg::parseSeedIndices("0"), none, emptyIndex); },
                            {"out of range", "0 points"});
}

/// The cube [-1, 1]^3 with surface variation over 16 neighbours as the
/// boundary strength: high along the 12 edges, near 0 on the faces.
struct StrengthCube
{
    vdbseg::test::SyntheticSurface surface;
    vdbseg::NeighborGraph graph;
    std::vector<float> strength;
};

StrengthCube makeStrengthCube(float noise)
{
    StrengthCube cube;
    cube.surface = vdbseg::test::sampleCubeSurface(40, 0.3f, 17);
    std::mt19937 random(4);
    std::normal_distribution<float> offset(0.f, noise);
    for (std::size_t i = 0; i < cube.surface.positions.size(); ++i) {
        const int axis = cube.surface.part[i] / 2;
        if (noise > 0.f) cube.surface.positions[i][axis] += offset(random);
    }
    const vdbseg::NeighborIndex index(cube.surface.positions);
    cube.graph = vdbseg::computeKNearestGraph(index, cube.surface.positions, 16);
    std::vector<Eigen::Vector3f> normals;
    vdbseg::test::estimatePcaNormals(cube.surface.positions, cube.graph,
                                     [](const Eigen::Vector3f& p) { return p; }, normals, cube.strength);
    return cube;
}

/// Expects one seed on each face, well inside it, on a low-strength point.
void expectOneSeedPerFace(const StrengthCube& cube, const vdbseg::SeedPlacement& placement,
                          const std::vector<std::uint32_t>& existing = {})
{
    std::multiset<int> faces;
    for (std::uint32_t seed : existing) faces.insert(cube.surface.part[seed]);
    for (std::uint32_t seed : placement.seeds) {
        faces.insert(cube.surface.part[seed]);
        EXPECT_LE(cube.strength[seed], placement.lowStrengthThreshold) << "seed " << seed;
        // Far from the edges: the deepest flat points are near face centres.
        EXPECT_GT(cube.surface.creaseDistance[seed], 0.6f) << "seed " << seed;
    }
    EXPECT_EQ(faces, (std::multiset<int>{0, 1, 2, 3, 4, 5}));
}

TEST(SeedPlacement, AutoPutsOneSeedPerFaceOfACube)
{
    for (float noise : {0.f, 0.01f}) {
        SCOPED_TRACE("noise " + std::to_string(noise));
        const StrengthCube cube = makeStrengthCube(noise);
        const vdbseg::SeedPlacement placement = vdbseg::placeSeeds(cube.graph, cube.strength, {true, 0});
        EXPECT_EQ(placement.seeds.size(), 6u);
        EXPECT_EQ(placement.flatRegions, 6u);
        expectOneSeedPerFace(cube, placement);
        // The threshold separates the faces' insides from the edges.
        for (std::size_t i = 0; i < cube.strength.size(); ++i) {
            if (cube.surface.creaseDistance[i] < 0.01f) {
                EXPECT_GT(cube.strength[i], placement.lowStrengthThreshold);
            }
        }
    }
}

TEST(SeedPlacement, CountPutsOneSeedPerFaceOfACube)
{
    const StrengthCube cube = makeStrengthCube(0.01f);
    const vdbseg::SeedPlacement placement = vdbseg::placeSeeds(cube.graph, cube.strength, {true, 6});
    ASSERT_EQ(placement.seeds.size(), 6u);
    expectOneSeedPerFace(cube, placement);
    // Deterministic: the same data gives the same seeds.
    EXPECT_EQ(vdbseg::placeSeeds(cube.graph, cube.strength, {true, 6}).seeds, placement.seeds);
}

TEST(SeedPlacement, NewSeedsAvoidExistingOnes)
{
    const StrengthCube cube = makeStrengthCube(0.f);
    // An explicit seed in the middle of face +x (part 1).
    std::uint32_t explicitSeed = 0;
    for (std::uint32_t i = 0; i < cube.surface.positions.size(); ++i) {
        if (cube.surface.part[i] == 1 && cube.surface.creaseDistance[i] > 0.9f) explicitSeed = i;
    }
    for (std::size_t count : {std::size_t(0), std::size_t(5)}) {
        const vdbseg::SeedPlacement placement =
            vdbseg::placeSeeds(cube.graph, cube.strength, {true, count}, {explicitSeed});
        EXPECT_EQ(placement.seeds.size(), 5u) << "count " << count;
        expectOneSeedPerFace(cube, placement, {explicitSeed});
    }
}

TEST(SeedPlacement, NeverOnAHighStrengthPointWithAGivenThreshold)
{
    const StrengthCube cube = makeStrengthCube(0.01f);
    vdbseg::SeedPlacementOptions options;
    options.lowStrengthThreshold = 0.01f;
    const vdbseg::SeedPlacement placement =
        vdbseg::placeSeeds(cube.graph, cube.strength, {true, 40}, {}, options);
    ASSERT_EQ(placement.seeds.size(), 40u);
    EXPECT_EQ(placement.lowStrengthThreshold, 0.01f);
    std::set<std::uint32_t> distinct(placement.seeds.begin(), placement.seeds.end());
    EXPECT_EQ(distinct.size(), 40u);
    for (std::uint32_t seed : placement.seeds) EXPECT_LE(cube.strength[seed], 0.01f);
}

TEST(SeedPlacement, UniformStrengthGivesOneSeedPerComponent)
{
    // Two separate grids, strength 0 everywhere: each is one flat region.
    std::vector<Eigen::Vector3f> positions = gridPositions();
    for (const Eigen::Vector3f& p : gridPositions()) positions.push_back(p + Eigen::Vector3f(100.f, 0.f, 0.f));
    const vdbseg::NeighborIndex index(positions);
    const vdbseg::NeighborGraph graph = vdbseg::computeKNearestGraph(index, positions, 4);
    const vdbseg::SeedPlacement placement =
        vdbseg::placeSeeds(graph, std::vector<float>(positions.size(), 0.f), {true, 0});
    ASSERT_EQ(placement.seeds.size(), 2u);
    EXPECT_LT(placement.seeds[0], 100u);
    EXPECT_GE(placement.seeds[1], 100u);
}

TEST(SeedPlacement, Errors)
{
    const StrengthCube cube = makeStrengthCube(0.f);
    using vdbseg::ParameterError;
    expectError<ParameterError>([&] { vdbseg::placeSeeds(cube.graph, cube.strength, {false, 0}); },
                                {"not requested"});
    expectError<ParameterError>(
        [&] { vdbseg::placeSeeds(cube.graph, cube.strength, {true, cube.strength.size()}); },
        {"automatic seeds asked for", "free low-strength points"});
    expectError<ParameterError>([&] { vdbseg::placeSeeds(cube.graph, {1.f, 2.f}, {true, 0}); },
                                {"2 boundary strengths", "9600 points"});
    expectError<ParameterError>([&] { vdbseg::placeSeeds(cube.graph, cube.strength, {true, 0}, {9600}); },
                                {"existing seed 9600", "out of range"});
    vdbseg::SeedPlacementOptions options;
    options.minRegionFraction = NAN;
    expectError<ParameterError>([&] { vdbseg::placeSeeds(cube.graph, cube.strength, {true, 0}, {}, options); },
                                {"minRegionFraction"});
    options = {};
    options.lowStrengthThreshold = INFINITY;
    expectError<ParameterError>([&] { vdbseg::placeSeeds(cube.graph, cube.strength, {true, 0}, {}, options); },
                                {"lowStrengthThreshold"});
    std::vector<float> bad = cube.strength;
    bad[12] = -1.f;
    expectError<vdbseg::InputError>([&] { vdbseg::placeSeeds(cube.graph, bad, {true, 0}); },
                                    {"point 12", "negative or not finite"});
    bad[12] = NAN;
    expectError<vdbseg::InputError>([&] { vdbseg::placeSeeds(cube.graph, bad, {true, 0}); }, {"point 12"});
}

TEST(SeedSelection, ExplicitThenAutomatic)
{
    const StrengthCube cube = makeStrengthCube(0.f);
    const vdbseg::NeighborIndex index(cube.surface.positions);
    vdbseg::SeedOptionStrings options;
    options.positions = "1.2 0 0"; // snaps to the middle of face +x
    options.automatic = "auto";
    const std::vector<vdbseg::Seed> seeds =
        vdbseg::selectSeeds(vdbseg::parseSeedSpec(options), cube.surface.positions, index, cube.graph, cube.strength);
    ASSERT_EQ(seeds.size(), 6u);
    EXPECT_EQ(cube.surface.part[seeds[0].point], 1);
    EXPECT_NEAR(seeds[0].snapDistance, 0.2f, 0.05f);
    for (std::size_t s = 1; s < seeds.size(); ++s) EXPECT_EQ(seeds[s].origin, "automatic");
    std::set<int> faces;
    for (const vdbseg::Seed& seed : seeds) faces.insert(cube.surface.part[seed.point]);
    EXPECT_EQ(faces.size(), 6u);

    expectError<vdbseg::ParameterError>(
        [&] { vdbseg::selectSeeds({}, cube.surface.positions, index, cube.graph, cube.strength); },
        {"no seeds", "--auto-seeds"});
}

/// A path of @a n points one unit apart (each linked to the one before and
/// after) whose speed dips to 0 at point @a centre: a crease zone of
/// half-width @a halfWidth points across a line.
struct CreaseLine
{
    vdbseg::NeighborGraph graph;
    std::vector<float> speed;
};

CreaseLine makeCreaseLine(std::uint32_t n, std::uint32_t centre, std::uint32_t halfWidth)
{
    CreaseLine line;
    line.graph.offsets.push_back(0);
    for (std::uint32_t i = 0; i < n; ++i) {
        if (i > 0) {
            line.graph.indices.push_back(i - 1);
            line.graph.distances.push_back(1.f);
        }
        if (i + 1 < n) {
            line.graph.indices.push_back(i + 1);
            line.graph.distances.push_back(1.f);
        }
        line.graph.offsets.push_back(line.graph.indices.size());
        const float offset = std::fabs(float(i) - float(centre)) / float(halfWidth);
        line.speed.push_back(std::min(1.f, offset));
    }
    return line;
}

std::vector<vdbseg::Seed> seedsAt(const std::vector<std::uint32_t>& points)
{
    std::vector<vdbseg::Seed> seeds;
    for (std::uint32_t point : points) seeds.push_back({point, "test", 0.f});
    return seeds;
}

TEST(FrontStarts, ASeedInACreaseZoneStartsOnItsOwnSide)
{
    // Speed 0 at 50, 0.5 at 45 and 55, 1 beyond 40 and 60.
    const CreaseLine line = makeCreaseLine(100, 50, 10);
    const std::vector<std::uint32_t> starts =
        vdbseg::frontStartPoints(seedsAt({48, 53, 20, 80}), line.graph, line.speed, 0.5f, 30.f);
    EXPECT_EQ(starts, (std::vector<std::uint32_t>{45, 55, 20, 80}));
}

TEST(FrontStarts, NoFastPointWithinReachKeepsTheSeed)
{
    const CreaseLine line = makeCreaseLine(100, 50, 10);
    EXPECT_EQ(vdbseg::frontStartPoints(seedsAt({49}), line.graph, line.speed, 0.5f, 3.f),
              (std::vector<std::uint32_t>{49}));
    EXPECT_EQ(vdbseg::frontStartPoints(seedsAt({49}), line.graph, line.speed, 0.5f, 4.f),
              (std::vector<std::uint32_t>{45}));
    EXPECT_EQ(vdbseg::frontStartPoints(seedsAt({49}), line.graph, line.speed, 0.5f, 0.f),
              (std::vector<std::uint32_t>{49}));
    // A seed at the very centre is as far from both sides: the lower index wins.
    EXPECT_EQ(vdbseg::frontStartPoints(seedsAt({50}), line.graph, line.speed, 0.5f, 30.f),
              (std::vector<std::uint32_t>{45}));
}

TEST(FrontStarts, TwoFrontsNeverShareAStart)
{
    const CreaseLine line = makeCreaseLine(100, 50, 10);
    // 47 and 48 both find 45 first; the second seed takes the next fast point
    // on its side, and none lands on a seed's own point (44).
    const std::vector<std::uint32_t> starts =
        vdbseg::frontStartPoints(seedsAt({47, 48, 44}), line.graph, line.speed, 0.5f, 30.f);
    EXPECT_EQ(starts, (std::vector<std::uint32_t>{45, 43, 44}));
}

TEST(FrontStarts, Errors)
{
    const CreaseLine line = makeCreaseLine(10, 5, 2);
    expectError<vdbseg::ParameterError>(
        [&] { vdbseg::frontStartPoints(seedsAt({1}), line.graph, {1.f, 1.f}, 0.5f, 3.f); },
        {"2 speeds for 10 points"});
    expectError<vdbseg::ParameterError>(
        [&] { vdbseg::frontStartPoints(seedsAt({10}), line.graph, line.speed, 0.5f, 3.f); },
        {"seed point 10"});
}

} // namespace
