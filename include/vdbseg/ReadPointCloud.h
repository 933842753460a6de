/// @file ReadPointCloud.h
/// @brief Reading point clouds from PLY, OFF, OBJ, XYZ-style text and PCD
///        files into a vdbseg::PointCloud.
///
/// What each format may hold and how its properties map onto PointCloud is
/// described in docs/io.md. In short: x y z become positions; nx ny nz
/// (normal_x ... in PCD) normals; red green blue (diffuse_*, packed PCD rgb)
/// colours; a property named `label` an int attribute; every other integer
/// property an int attribute and every other floating-point property a float
/// attribute, under its name in the file.
#pragma once

#include <vdbseg/Interrupter.h>
#include <vdbseg/PointCloud.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace vdbseg {

/// @brief The file formats readPointCloud() understands.
enum class PointCloudFormat {
    Auto, ///< from the extension, else from the first bytes of the file
    Ply,  ///< Stanford PLY: ascii, binary_little_endian, binary_big_endian
    Off,  ///< Geomview OFF and its [ST][C][N][4]OFF variants (faces ignored)
    Obj,  ///< Wavefront OBJ: `v` (optionally with r g b) and `vn` lines
    Xyz,  ///< text, one point per line (.xyz .txt .pts .csv .asc .xyzn)
    Pcd   ///< Point Cloud Library PCD: ascii, binary, binary_compressed
};

/// @brief Lower-case name of @a format ("ply", "off", "obj", "xyz", "pcd",
///        "auto").
const char* pointCloudFormatName(PointCloudFormat format);

/// @brief The format named @a name, in any case ("PLY", "xyz"...): the
///        inverse of pointCloudFormatName(); nothing for an unknown name.
std::optional<PointCloudFormat> pointCloudFormatFromName(const std::string& name);

/// @brief How readPointCloud() reads a file.
struct ReadOptions
{
    /// Format of the file; Auto decides from the extension, else from the
    /// content (PLY, OFF and PCD headers, OBJ `v` lines, lines of numbers).
    PointCloudFormat format = PointCloudFormat::Auto;
    /// Xyz only: the name of each text column, as PLY property names (x y z,
    /// nx ny nz, red green blue, label, anything else becomes a float
    /// attribute; "_" skips the column). Empty: the file's header line if it
    /// has one, else the layout implied by the column count (docs/io.md).
    std::vector<std::string> textColumns;
    /// Drop the points whose position is not finite (PCD files of organized
    /// scans mark missing pixels with NaN) instead of rejecting the file.
    bool skipNonFinitePoints = false;
};

/// @brief One property as the file declared it, and what became of it.
struct FileProperty
{
    std::string name; ///< as in the file ("x", "confidence", "rgb"...)
    std::string type; ///< as read: "int8" ... "uint64", "float32", "float64", "list"
    std::string role; ///< "position x", "normal y", "colour red", "int attribute",
                      ///< "float attribute", "ignored (...)"...
};

/// @brief What readPointCloud() found in a file besides the points
///        (`vdb_segment info` prints it).
struct PointCloudFileInfo
{
    PointCloudFormat format = PointCloudFormat::Auto; ///< the format actually read
    std::string encoding;                 ///< "ascii", "binary_little_endian", ...
    std::vector<FileProperty> properties; ///< per-point properties, in file order
    std::vector<std::string> notes;       ///< what was ignored or converted, one line each
};

/// @brief Reads the point cloud in @a path.
///
/// The whole file is read into memory (it is held there, its size in bytes,
/// while it is parsed) and parsed in one pass; every count
/// a header declares is checked against the file size before anything is
/// allocated. The result passed validatePointCloud().
///
/// @param path         file to read
/// @param options      format, text columns, non-finite points
/// @param fileInfo     when not null, receives the file's properties and notes
/// @param interrupter  checked every 64 Ki points
/// @throw InputError with a one-line message naming @a path and the problem
///        (unknown format, bad header, truncated data, count mismatch,
///        non-finite coordinate, empty cloud...)
/// @throw ParameterError when @a options are inconsistent (textColumns for a
///        format other than Xyz, textColumns without x y z...)
PointCloud readPointCloud(const std::filesystem::path& path, const ReadOptions& options = {},
                          PointCloudFileInfo* fileInfo = nullptr,
                          Interrupter* interrupter = nullptr);

} // namespace vdbseg
