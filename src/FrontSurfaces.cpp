#include <vdbseg/FrontSurfaces.h>

#include <vdbseg/AtomicFile.h>
#include <vdbseg/Error.h>

#include "CannotWrite.h"

#include <openvdb/tools/TopologyToLevelSet.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <fstream>

namespace vdbseg {

openvdb::FloatGrid::Ptr frontRegionLevelSet(const openvdb::Int32Grid& owners, std::int32_t front,
                                            int halfWidth)
{
    openvdb::MaskGrid region(false);
    region.setTransform(owners.transform().copy());
    auto accessor = region.getAccessor();
    for (auto voxel = owners.cbeginValueOn(); voxel; ++voxel) {
        if (*voxel == front) accessor.setValueOn(voxel.getCoord());
    }
    // No closing, dilation or smoothing: the surface follows the owned
    // voxels exactly, so neighbouring regions do not overlap in a viewer.
    openvdb::FloatGrid::Ptr levelSet =
        openvdb::tools::topologyToLevelSet(region, halfWidth, 0, 0, 0);
    levelSet->setTransform(owners.transform().copy());
    levelSet->setGridClass(openvdb::GRID_LEVEL_SET);
    return levelSet;
}

TriangleMesh extractZeroSurface(const openvdb::FloatGrid& levelSet)
{
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(levelSet, points, triangles, quads, 0.0, 0.0, true);
    TriangleMesh mesh;
    mesh.vertices.reserve(points.size());
    for (const openvdb::Vec3s& p : points) mesh.vertices.emplace_back(p.x(), p.y(), p.z());
    // volumeToMesh orients faces clockwise seen from outside; reverse them.
    for (const openvdb::Vec3I& t : triangles) mesh.triangles.push_back({t[2], t[1], t[0]});
    for (const openvdb::Vec4I& q : quads) {
        mesh.triangles.push_back({q[3], q[2], q[1]});
        mesh.triangles.push_back({q[3], q[1], q[0]});
    }
    return mesh;
}

void writeMeshObj(const TriangleMesh& mesh, const std::filesystem::path& path)
{
    writeFileAtomically(path, [&mesh, &path](const std::filesystem::path& temporary) {
        std::ofstream out(temporary);
        if (!out) throw detail::cannotWrite(path);
        out << "# vdbseg front region: " << mesh.vertices.size() << " vertices, "
            << mesh.triangles.size() << " triangles\n";
        for (const Eigen::Vector3f& v : mesh.vertices) {
            out << "v " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
        }
        for (const auto& t : mesh.triangles) {
            out << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
        }
        // The last buffer reaches the file at close(): a full disk shows there.
        out.close();
        if (!out) throw detail::cannotWrite(path);
    });
}

} // namespace vdbseg
