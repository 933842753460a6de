#include <vdbseg/WritePointCloud.h>

#include <vdbseg/AtomicFile.h>
#include <vdbseg/Error.h>
#include <vdbseg/Version.h>

#include "CannotWrite.h"

#include "io/ReaderSupport.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstring>
#include <fstream>

namespace vdbseg {

namespace fs = std::filesystem;

namespace {

/// One attribute column, int or float, in the order it is written.
struct AttributeColumn
{
    const std::string* name;
    const std::vector<std::int32_t>* ints = nullptr;
    const std::vector<float>* floats = nullptr;
};

/// Refuses the names that are no PLY property name, or that the reader would
/// not give back as the same attribute.
void checkAttributeName(const std::string& name, bool isInt)
{
    const bool plain = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
        return std::isgraph(static_cast<unsigned char>(c)) != 0;
    });
    if (!plain) throw ParameterError("attribute name '" + name + "' is not a valid PLY property name");
    if (io::isGeometryPropertyName(name)) {
        throw ParameterError("attribute name '" + name + "' would read back as a position, normal or colour");
    }
    if (io::isLabelName(name) && !(isInt && name == "label")) {
        throw ParameterError("attribute name '" + name + "' is kept for the int attribute 'label'");
    }
}

std::vector<AttributeColumn> attributeColumns(const PointCloud& cloud)
{
    std::vector<AttributeColumn> columns;
    for (const auto& [name, values] : cloud.intAttributes) {
        checkAttributeName(name, true);
        columns.push_back({&name, &values, nullptr});
    }
    for (const auto& [name, values] : cloud.floatAttributes) {
        checkAttributeName(name, false);
        if (cloud.intAttributes.count(name)) {
            throw ParameterError("attribute name '" + name + "' is used by an int and a float attribute");
        }
        columns.push_back({&name, nullptr, &values});
    }
    std::sort(columns.begin(), columns.end(),
              [](const AttributeColumn& a, const AttributeColumn& b) { return *a.name < *b.name; });
    return columns;
}

std::string header(const PointCloud& cloud, const std::vector<AttributeColumn>& columns,
                   const PlyWriteOptions& options)
{
    std::string text = "ply\nformat ";
    text += options.encoding == PlyEncoding::Ascii ? "ascii" : "binary_little_endian";
    text += " 1.0\ncomment written by vdbseg ";
    text += versionString();
    text += '\n';
    for (const std::string& comment : options.comments) {
        if (comment.find_first_of("\r\n") != std::string::npos) {
            throw ParameterError("PLY comment holds a line break: '" + comment + "'");
        }
        text += "comment " + comment + '\n';
    }
    text += "element vertex " + std::to_string(cloud.size()) + '\n';
    text += "property float x\nproperty float y\nproperty float z\n";
    if (cloud.hasNormals()) text += "property float nx\nproperty float ny\nproperty float nz\n";
    if (cloud.hasColors()) text += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    for (const AttributeColumn& column : columns) {
        text += std::string("property ") + (column.ints ? "int " : "float ") + *column.name + '\n';
    }
    text += "end_header\n";
    return text;
}

/// Appends the little-endian bytes of a 4-byte value.
template <typename T>
char* putLittleEndian(char* out, T value)
{
    static_assert(sizeof(T) == 4, "4-byte values only");
    std::uint32_t bits;
    std::memcpy(&bits, &value, sizeof(bits));
    for (int byte = 0; byte < 4; ++byte) *out++ = static_cast<char>(bits >> (8 * byte));
    return out;
}

/// Appends @a value as text and a blank.
template <typename T>
char* putText(char* out, T value)
{
    // 32 bytes hold any shortest float or int32 text.
    out = std::to_chars(out, out + 32, value).ptr;
    *out++ = ' ';
    return out;
}

/// Writes the rows in chunks through @a writeRow(i, out) -> end of row.
template <typename WriteRow>
void writeRows(std::ofstream& out, std::size_t count, std::size_t maxRowBytes, WriteRow writeRow)
{
    constexpr std::size_t kRowsPerChunk = 4096;
    std::vector<char> buffer(kRowsPerChunk * maxRowBytes);
    for (std::size_t begin = 0; begin < count; begin += kRowsPerChunk) {
        char* end = buffer.data();
        const std::size_t stop = std::min(count, begin + kRowsPerChunk);
        for (std::size_t i = begin; i < stop; ++i) end = writeRow(i, end);
        out.write(buffer.data(), end - buffer.data());
    }
}

} // namespace

void writePly(const PointCloud& cloud, const fs::path& path, const PlyWriteOptions& options)
{
    validatePointCloud(cloud, "writing " + path.string());
    const std::vector<AttributeColumn> columns = attributeColumns(cloud);
    const std::string headerText = header(cloud, columns, options);
    const bool normals = cloud.hasNormals(), colors = cloud.hasColors();
    const std::size_t values = 3 + (normals ? 3 : 0) + (colors ? 3 : 0) + columns.size();

    writeFileAtomically(path, [&](const fs::path& temporary) {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        if (!out) throw detail::cannotWrite(path);
        out.write(headerText.data(), static_cast<std::streamsize>(headerText.size()));

        if (options.encoding == PlyEncoding::BinaryLittleEndian) {
            writeRows(out, cloud.size(), 4 * values, [&](std::size_t i, char* row) {
                for (int axis = 0; axis < 3; ++axis) row = putLittleEndian(row, cloud.positions[i][axis]);
                if (normals) {
                    for (int axis = 0; axis < 3; ++axis) row = putLittleEndian(row, cloud.normals[i][axis]);
                }
                if (colors) {
                    for (std::uint8_t channel : cloud.colors[i]) *row++ = static_cast<char>(channel);
                }
                for (const AttributeColumn& column : columns) {
                    row = column.ints ? putLittleEndian(row, (*column.ints)[i])
                                      : putLittleEndian(row, (*column.floats)[i]);
                }
                return row;
            });
        } else {
            writeRows(out, cloud.size(), 33 * values, [&](std::size_t i, char* row) {
                for (int axis = 0; axis < 3; ++axis) row = putText(row, cloud.positions[i][axis]);
                if (normals) {
                    for (int axis = 0; axis < 3; ++axis) row = putText(row, cloud.normals[i][axis]);
                }
                if (colors) {
                    for (std::uint8_t channel : cloud.colors[i]) row = putText(row, unsigned(channel));
                }
                for (const AttributeColumn& column : columns) {
                    row = column.ints ? putText(row, (*column.ints)[i]) : putText(row, (*column.floats)[i]);
                }
                row[-1] = '\n'; // the last separator ends the line
                return row;
            });
        }
        out.close();
        if (!out) throw detail::cannotWrite(path);
    });
}

} // namespace vdbseg
