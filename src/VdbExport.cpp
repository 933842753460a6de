#include <vdbseg/VdbExport.h>

#include <vdbseg/AtomicFile.h>
#include <vdbseg/Error.h>
#include <vdbseg/FrontSurfaces.h>

#include "CannotWrite.h"

#include <openvdb/io/Archive.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointDataGrid.h>
#include <openvdb/tools/PointIndexGrid.h>

#include <cstdio>
#include <fstream>

namespace vdbseg {

namespace {

/// The archive openvdb::io::File writes (seekable: each grid's offset is
/// recorded, so readers can jump to it), written into a stream the caller
/// checks. io::File::write() never looks at its stream once it has written,
/// so a full disk or a file size limit gave a truncated file and no error.
class CheckedVdbArchive : public openvdb::io::Archive
{
public:
    void write(std::ostream& out, const openvdb::GridPtrVec& grids, const openvdb::MetaMap& metadata) const
    {
        Archive::write(out, grids, /*seekable=*/true, metadata);
    }
};

void describe(openvdb::GridBase& grid, float voxelSize,
              const std::map<std::string, std::string>& parameters)
{
    grid.insertMeta("voxel_size", openvdb::FloatMetadata(voxelSize));
    for (const auto& [name, value] : parameters) grid.insertMeta(name, openvdb::StringMetadata(value));
}

openvdb::points::PointDataGrid::Ptr pointGrid(const std::vector<Eigen::Vector3f>& positions,
                                              const std::vector<std::int32_t>& labels,
                                              const std::vector<float>& curvature,
                                              const openvdb::math::Transform& transform)
{
    using namespace openvdb;
    std::vector<Vec3f> xyz;
    xyz.reserve(positions.size());
    for (const Eigen::Vector3f& p : positions) xyz.emplace_back(p.x(), p.y(), p.z());
    const points::PointAttributeVector<Vec3f> wrapper(xyz);
    const tools::PointIndexGrid::Ptr index =
        tools::createPointIndexGrid<tools::PointIndexGrid>(wrapper, transform);
    points::PointDataGrid::Ptr grid =
        points::createPointDataGrid<points::NullCodec, points::PointDataGrid>(*index, wrapper,
                                                                              transform);
    points::appendAttribute<std::int32_t>(grid->tree(), "label");
    points::populateAttribute(grid->tree(), index->tree(), "label",
                              points::PointAttributeVector<std::int32_t>(labels));
    points::appendAttribute<float>(grid->tree(), "curvature");
    points::populateAttribute(grid->tree(), index->tree(), "curvature",
                              points::PointAttributeVector<float>(curvature));
    grid->setName("points");
    return grid;
}

} // namespace

void writeSegmentationVdb(const std::filesystem::path& path, const SegmentationResult& result,
                          const std::vector<Eigen::Vector3f>& positions,
                          const std::map<std::string, std::string>& parameters,
                          const std::vector<FrontSnapshot>& snapshots)
{
    if (!result.curvatureField || !result.voxelLabels) {
        throw ParameterError("writeSegmentationVdb: the result holds no grids");
    }
    openvdb::GridPtrVec grids;
    grids.push_back(result.curvatureField->deepCopyGrid());
    if (result.speedField) grids.push_back(result.speedField->deepCopyGrid());
    grids.push_back(result.voxelLabels->deepCopyGrid());
    for (std::size_t k = 0; k < result.fronts.size(); ++k) {
        const auto front = static_cast<std::int32_t>(k);
        openvdb::FloatGrid::Ptr region = frontRegionLevelSet(*result.voxelLabels, front);
        region->setName("phi_" + std::to_string(k));
        grids.push_back(region);
        openvdb::GridBase::Ptr band = result.fronts[k]->deepCopyGrid();
        band->setName("front_band_" + std::to_string(k));
        grids.push_back(band);
    }
    for (const FrontSnapshot& snapshot : snapshots) {
        char step[16];
        std::snprintf(step, sizeof step, "%05d", snapshot.step);
        for (std::size_t k = 0; k < result.fronts.size(); ++k) {
            openvdb::FloatGrid::Ptr region =
                frontRegionLevelSet(*snapshot.owners, static_cast<std::int32_t>(k));
            region->setName("phi_" + std::to_string(k) + "_step" + step);
            grids.push_back(region);
        }
    }
    grids.push_back(pointGrid(positions, result.labels, result.speedCurvature,
                              result.curvatureField->transform()));
    for (const openvdb::GridBase::Ptr& grid : grids) describe(*grid, result.voxelSize, parameters);

    openvdb::MetaMap fileMetadata;
    for (const auto& [name, value] : parameters) {
        fileMetadata.insertMeta(name, openvdb::StringMetadata(value));
    }
    writeFileAtomically(path, [&](const std::filesystem::path& temporary) {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        if (!out) throw detail::cannotWrite(path);
        try {
            CheckedVdbArchive().write(out, grids, fileMetadata);
        } catch (const openvdb::Exception& e) {
            throw Error(path.string() + ": cannot write the VDB file (" + e.what() + ")");
        }
        out.close();
        if (!out) throw detail::cannotWrite(path);
    });
}

} // namespace vdbseg
