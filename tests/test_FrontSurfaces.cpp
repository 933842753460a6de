// Front regions as level sets and meshes, and the .vdb export.
#include "TestSupport.h"

#include <vdbseg/Error.h>
#include <vdbseg/FrontSurfaces.h>
#include <vdbseg/Segmentation.h>
#include <vdbseg/Shapes.h>
#include <vdbseg/VdbExport.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/points/PointCount.h>
#include <openvdb/points/PointDataGrid.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <set>

namespace {

using namespace vdbseg;

/// Owners of a 20^3 block of voxels: front 0 owns a 6^3 cube in it.
openvdb::Int32Grid::Ptr cubeOwners(float voxelSize)
{
    openvdb::initialize();
    auto owners = openvdb::Int32Grid::create(-1);
    owners->setTransform(openvdb::math::Transform::createLinearTransform(voxelSize));
    auto accessor = owners->getAccessor();
    for (int x = 0; x < 20; ++x)
        for (int y = 0; y < 20; ++y)
            for (int z = 0; z < 20; ++z) {
                const bool inside = x >= 7 && x < 13 && y >= 7 && y < 13 && z >= 7 && z < 13;
                accessor.setValueOn(openvdb::Coord(x, y, z), inside ? 0 : -1);
            }
    return owners;
}

/// Signed volume enclosed by a closed triangle mesh (divergence theorem).
double enclosedVolume(const TriangleMesh& mesh)
{
    double volume = 0.0;
    for (const auto& t : mesh.triangles) {
        const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
        const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>();
        const Eigen::Vector3d c = mesh.vertices[t[2]].cast<double>();
        volume += a.dot(b.cross(c)) / 6.0;
    }
    return volume;
}

TEST(FrontSurfaces, RegionLevelSetEnclosesTheOwnedVoxels)
{
    const float h = 0.1f;
    const auto owners = cubeOwners(h);
    const openvdb::FloatGrid::Ptr region = frontRegionLevelSet(*owners, 0);
    EXPECT_EQ(region->getGridClass(), openvdb::GRID_LEVEL_SET);
    const auto accessor = region->getConstAccessor();
    EXPECT_LT(accessor.getValue(openvdb::Coord(10, 10, 10)), 0.f);
    EXPECT_GT(accessor.getValue(openvdb::Coord(2, 2, 2)), 0.f);
    EXPECT_GT(accessor.getValue(openvdb::Coord(14, 10, 10)), 0.f);
    EXPECT_TRUE(frontRegionLevelSet(*owners, 3)->tree().empty());
}

TEST(FrontSurfaces, MeshIsClosedOutwardAndOfTheRegionsSize)
{
    const float h = 0.1f;
    const TriangleMesh mesh = extractZeroSurface(*frontRegionLevelSet(*cubeOwners(h), 0));
    ASSERT_FALSE(mesh.triangles.empty());
    // Outward (counter-clockwise) faces give a positive volume; the owned
    // block is 6 voxels wide, its surface within a voxel of that.
    const double volume = enclosedVolume(mesh);
    EXPECT_GT(volume, std::pow(5.0 * h, 3));
    EXPECT_LT(volume, std::pow(7.0 * h, 3));
    // Closed: every edge is shared by exactly two triangles.
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
    for (const auto& t : mesh.triangles) {
        for (int e = 0; e < 3; ++e) {
            const std::uint32_t a = t[e], b = t[(e + 1) % 3];
            ++edges[{std::min(a, b), std::max(a, b)}];
        }
    }
    for (const auto& [edge, count] : edges) EXPECT_EQ(count, 2);
}

TEST(FrontSurfaces, ObjFileHoldsTheMesh)
{
    const test::TempDir dir;
    const TriangleMesh mesh = extractZeroSurface(*frontRegionLevelSet(*cubeOwners(0.1f), 0));
    writeMeshObj(mesh, dir.file("front.obj"));
    const std::string text = test::readFileBytes(dir.file("front.obj"));
    std::size_t vertices = 0, faces = 0;
    for (std::size_t at = 0; at < text.size();) {
        const std::size_t end = text.find('\n', at);
        if (text.compare(at, 2, "v ") == 0) ++vertices;
        if (text.compare(at, 2, "f ") == 0) ++faces;
        at = end == std::string::npos ? text.size() : end + 1;
    }
    EXPECT_EQ(vertices, mesh.vertices.size());
    EXPECT_EQ(faces, mesh.triangles.size());
}

/// The generated cube of @a points points.
PointCloud generatedCube(std::size_t points)
{
    ShapeOptions shapeOptions;
    shapeOptions.pointCount = points;
    return generateShape("cube", shapeOptions);
}

/// One seed on each face of @a cube (its true parts).
SeedSpec seedPerFace(const PointCloud& cube)
{
    SeedSpec seeds;
    seeds.explicitSeeds = seedsFromLabels(cube.positions, cube.intAttributes.at("label"));
    return seeds;
}

// A VDB that cannot be written whole is an error, and the file it would
// replace stays: OpenVDB's own writer does not check its stream, so a
// file size limit (as a full disk) gave a truncated file and success.
TEST(VdbExport, AWriteThatCannotCompleteFailsAndLeavesTheTarget)
{
    openvdb::initialize();
    const PointCloud cube = generatedCube(3000);
    const SegmentationResult result = segmentPointCloud(cube, seedPerFace(cube), {});
    const test::TempDir dir;
    const auto path = dir.file("cube.vdb");
    test::writeFileBytes(path, "an earlier run's");

    {
        const test::FileSizeLimit limit(64 * 1024); // as a full disk would
        try {
            writeSegmentationVdb(path, result, cube.positions, {});
            ADD_FAILURE() << "a VDB cut at 64 KiB was written without an error";
        } catch (const Error& error) {
            EXPECT_NE(std::string(error.what()).find("cube.vdb"), std::string::npos) << error.what();
        }
    }
    EXPECT_EQ(test::readFileBytes(path), "an earlier run's");
    std::size_t entries = 0;
    for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir.path())) ++entries;
    EXPECT_EQ(entries, 1u) << "a temporary was left behind";

    // Without the limit the same write succeeds and is larger than it.
    writeSegmentationVdb(path, result, cube.positions, {});
    EXPECT_GT(std::filesystem::file_size(path), 64u * 1024u);
}

TEST(VdbExport, FileHoldsEveryNamedGridAndThePoints)
{
    openvdb::initialize();
    const PointCloud cube = generatedCube(8000);
    const SeedSpec seeds = seedPerFace(cube);
    std::vector<FrontSnapshot> snapshots;
    EvolutionObserver observer;
    observer.interval = 20;
    observer.onStep = [&snapshots](int step, const FrontPropagator& engine) {
        if (snapshots.size() < 2) snapshots.push_back({step, engine.owners()->deepCopy()});
    };
    const SegmentationResult result = segmentPointCloud(cube, seeds, {}, nullptr, observer);
    ASSERT_EQ(snapshots.size(), 2u);

    const test::TempDir dir;
    const auto path = dir.file("cube.vdb");
    writeSegmentationVdb(path, result, cube.positions, {{"vdbseg_test", "yes"}}, snapshots);

    openvdb::io::File file(path.string());
    file.open();
    std::set<std::string> names;
    for (auto name = file.beginName(); name != file.endName(); ++name) names.insert(name.gridName());
    for (const char* expected : {"curvature", "speed", "labels", "points", "phi_0", "phi_5",
                                 "front_band_0", "front_band_5", "phi_0_step00020",
                                 "phi_5_step00040"}) {
        EXPECT_TRUE(names.count(expected)) << expected;
    }
    const auto points = openvdb::gridPtrCast<openvdb::points::PointDataGrid>(file.readGrid("points"));
    ASSERT_TRUE(points);
    EXPECT_EQ(openvdb::points::pointCount(points->tree()), cube.size());
    const auto leaf = points->tree().cbeginLeaf();
    ASSERT_TRUE(leaf);
    EXPECT_TRUE(leaf->hasAttribute("label"));
    EXPECT_TRUE(leaf->hasAttribute("curvature"));
    const openvdb::GridBase::Ptr labels = file.readGrid("labels");
    EXPECT_EQ(labels->metaValue<std::string>("vdbseg_test"), "yes");
    EXPECT_FLOAT_EQ(labels->metaValue<float>("voxel_size"), result.voxelSize);
    file.close();

    // vdb_print (Debian's libopenvdb-tools) lists the grids when installed.
    if (std::system("command -v vdb_print > /dev/null 2>&1") == 0) {
        const std::string listing = dir.file("listing.txt").string();
        ASSERT_EQ(std::system(("vdb_print " + path.string() + " > " + listing).c_str()), 0);
        const std::string text = test::readFileBytes(listing);
        EXPECT_NE(text.find("phi_0"), std::string::npos);
        EXPECT_NE(text.find("points"), std::string::npos);
    }
}

} // namespace
