// readPointCloud(): every format, encoding and PLY type, the property
// mapping, every error case, and robustness against damaged files.
#include <vdbseg/Error.h>
#include <vdbseg/ReadPointCloud.h>

#include "TestSupport.h"

#include <gtest/gtest.h>

#include <charconv>
#include <chrono>
#include <cstring>
#include <future>
#include <limits>
#include <random>
#include <string>
#include <thread>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace {

using vdbseg::PointCloud;
using vdbseg::PointCloudFormat;
using vdbseg::ReadOptions;
using vdbseg::test::TempDir;
using vdbseg::test::writeFileBytes;

// ---------------------------------------------------------------------------
// Building files of any layout, independently of the library's writer.

std::string number(double value, const std::string& type)
{
    char buffer[64];
    char* end = type == "float" || type == "float32" || type == "F4"
                    ? std::to_chars(buffer, buffer + 64, static_cast<float>(value)).ptr
                : type == "double" || type == "float64" || type == "F8"
                    ? std::to_chars(buffer, buffer + 64, value).ptr
                    : std::to_chars(buffer, buffer + 64, static_cast<long long>(value)).ptr;
    return std::string(buffer, end);
}

/// Appends @a value as binary of PLY type @a type.
void appendBinary(std::string& out, double value, const std::string& type, bool bigEndian)
{
    unsigned char bytes[8];
    std::size_t size = 0;
    const auto store = [&](auto typed) {
        size = sizeof(typed);
        std::memcpy(bytes, &typed, size);
    };
    if (type == "char" || type == "int8") store(static_cast<std::int8_t>(value));
    else if (type == "uchar" || type == "uint8") store(static_cast<std::uint8_t>(value));
    else if (type == "short" || type == "int16") store(static_cast<std::int16_t>(value));
    else if (type == "ushort" || type == "uint16") store(static_cast<std::uint16_t>(value));
    else if (type == "int" || type == "int32") store(static_cast<std::int32_t>(value));
    else if (type == "uint" || type == "uint32") store(static_cast<std::uint32_t>(value));
    else if (type == "float" || type == "float32") store(static_cast<float>(value));
    else if (type == "double" || type == "float64") store(value);
    else if (type == "int64") store(static_cast<std::int64_t>(value));
    else if (type == "uint64") store(static_cast<std::uint64_t>(value));
    else throw std::runtime_error("test: unknown type " + type);
    if (bigEndian) std::reverse(bytes, bytes + size);
    out.append(reinterpret_cast<const char*>(bytes), size);
}

struct Column
{
    std::string type; ///< PLY type name
    std::string name;
    std::vector<double> values;
};

/// A PLY file with one vertex element of @a columns, @a before and @a after
/// spliced in as extra header/data (elements before and after the vertices).
std::string makePly(const std::string& encoding, const std::vector<Column>& columns,
                    const std::string& headerBefore = "", const std::string& dataBefore = "",
                    const std::string& headerAfter = "", const std::string& dataAfter = "")
{
    const std::size_t rows = columns.empty() ? 0 : columns.front().values.size();
    std::string text = "ply\nformat " + encoding + " 1.0\ncomment test file\n" + headerBefore;
    text += "element vertex " + std::to_string(rows) + "\n";
    for (const Column& column : columns) text += "property " + column.type + " " + column.name + "\n";
    text += headerAfter + "end_header\n" + dataBefore;
    for (std::size_t i = 0; i < rows; ++i) {
        for (std::size_t c = 0; c < columns.size(); ++c) {
            if (encoding == "ascii") {
                text += number(columns[c].values[i], columns[c].type) + (c + 1 < columns.size() ? " " : "\n");
            } else {
                appendBinary(text, columns[c].values[i], columns[c].type, encoding == "binary_big_endian");
            }
        }
    }
    return text + dataAfter;
}

/// A face element of two triangles in the given encoding (a list property).
void facesFor(const std::string& encoding, std::string& header, std::string& data)
{
    header = "element face 2\nproperty list uchar int vertex_indices\n";
    if (encoding == "ascii") {
        data = "3 0 1 2\n3 2 1 0\n";
        return;
    }
    data.clear();
    const bool big = encoding == "binary_big_endian";
    for (int face = 0; face < 2; ++face) {
        appendBinary(data, 3, "uchar", big);
        for (int corner = 0; corner < 3; ++corner) appendBinary(data, face ? 2 - corner : corner, "int", big);
    }
}

std::vector<Column> xyzColumns(const std::string& type, const std::vector<Eigen::Vector3f>& points)
{
    std::vector<Column> columns = {{type, "x", {}}, {type, "y", {}}, {type, "z", {}}};
    for (const Eigen::Vector3f& p : points) {
        for (int axis = 0; axis < 3; ++axis) columns[static_cast<std::size_t>(axis)].values.push_back(p[axis]);
    }
    return columns;
}

const std::vector<Eigen::Vector3f> kPoints = {{0.f, 0.f, 0.f}, {1.f, 2.f, 3.f}, {-4.f, 5.f, -6.f},
                                              {7.f, -8.f, 9.f}, {100.f, 50.f, -25.f}};

// LZF, encoder side, for binary_compressed PCD files: a greedy longest
// match over the last 8 KiB, so that the decoder meets literal runs, short
// and long back-references and overlapping copies.
std::string lzfCompress(const std::string& input)
{
    std::string out;
    std::string literal;
    const auto flushLiteral = [&] {
        for (std::size_t i = 0; i < literal.size(); i += 32) {
            const std::size_t length = std::min<std::size_t>(32, literal.size() - i);
            out += static_cast<char>(length - 1);
            out += literal.substr(i, length);
        }
        literal.clear();
    };
    std::size_t pos = 0;
    while (pos < input.size()) {
        std::size_t bestLength = 0, bestDistance = 0;
        for (std::size_t distance = 1; distance <= std::min<std::size_t>(pos, 8192); ++distance) {
            std::size_t length = 0;
            while (length < 264 && pos + length < input.size() &&
                   input[pos + length] == input[pos + length - distance]) {
                ++length;
            }
            if (length > bestLength) bestLength = length, bestDistance = distance;
        }
        if (bestLength < 3) {
            literal += input[pos++];
            continue;
        }
        flushLiteral();
        const std::size_t code = bestLength - 2, offset = bestDistance - 1;
        if (code < 7) {
            out += static_cast<char>((code << 5) | (offset >> 8));
        } else {
            out += static_cast<char>((7 << 5) | (offset >> 8));
            out += static_cast<char>(code - 7);
        }
        out += static_cast<char>(offset & 0xff);
        pos += bestLength;
    }
    flushLiteral();
    return out;
}

struct PcdColumn
{
    std::string name;
    std::string type; ///< "F", "I" or "U"
    int size = 4;
    std::vector<double> values;
};

std::string pcdTypeName(const PcdColumn& column)
{
    const int bits = column.size * 8;
    if (column.type == "F") return bits == 32 ? "float" : "double";
    return (column.type == "U" ? "uint" : "int") + std::to_string(bits);
}

std::string makePcd(const std::string& data, const std::vector<PcdColumn>& columns,
                    const std::string& pointsLine = "")
{
    const std::size_t rows = columns.front().values.size();
    std::string fields, sizes, types, counts;
    for (const PcdColumn& column : columns) {
        fields += " " + column.name;
        sizes += " " + std::to_string(column.size);
        types += " " + column.type;
        counts += " 1";
    }
    std::string text = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS" + fields +
                       "\nSIZE" + sizes + "\nTYPE" + types + "\nCOUNT" + counts + "\nWIDTH " +
                       std::to_string(rows) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n" +
                       (pointsLine.empty() ? "POINTS " + std::to_string(rows) : pointsLine) +
                       "\nDATA " + data + "\n";
    if (data == "ascii") {
        for (std::size_t i = 0; i < rows; ++i) {
            for (std::size_t c = 0; c < columns.size(); ++c) {
                text += number(columns[c].values[i], columns[c].type + std::to_string(columns[c].size)) +
                        (c + 1 < columns.size() ? " " : "\n");
            }
        }
    } else if (data == "binary") {
        for (std::size_t i = 0; i < rows; ++i) {
            for (const PcdColumn& column : columns) appendBinary(text, column.values[i], pcdTypeName(column), false);
        }
    } else {
        std::string columnMajor;
        for (const PcdColumn& column : columns) {
            for (double value : column.values) appendBinary(columnMajor, value, pcdTypeName(column), false);
        }
        const std::string compressed = lzfCompress(columnMajor);
        appendBinary(text, static_cast<double>(compressed.size()), "uint", false);
        appendBinary(text, static_cast<double>(columnMajor.size()), "uint", false);
        text += compressed;
    }
    return text;
}

std::vector<PcdColumn> pcdXyz(const std::vector<Eigen::Vector3f>& points)
{
    std::vector<PcdColumn> columns = {{"x", "F", 4, {}}, {"y", "F", 4, {}}, {"z", "F", 4, {}}};
    for (const Eigen::Vector3f& p : points) {
        for (int axis = 0; axis < 3; ++axis) columns[static_cast<std::size_t>(axis)].values.push_back(p[axis]);
    }
    return columns;
}

/// Reads @a bytes written to a file named @a name.
PointCloud readBytes(const TempDir& dir, const std::string& name, const std::string& bytes,
                     const ReadOptions& options = {}, vdbseg::PointCloudFileInfo* info = nullptr)
{
    const auto path = dir.file(name);
    writeFileBytes(path, bytes);
    return vdbseg::readPointCloud(path, options, info);
}

/// The message of the InputError reading @a bytes throws ("" if none).
std::string inputError(const TempDir& dir, const std::string& name, const std::string& bytes,
                       const ReadOptions& options = {})
{
    try {
        readBytes(dir, name, bytes, options);
    } catch (const vdbseg::InputError& error) {
        return error.what();
    }
    return "";
}

void expectPositions(const PointCloud& cloud, const std::vector<Eigen::Vector3f>& expected)
{
    ASSERT_EQ(cloud.size(), expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(cloud.positions[i], expected[i]) << "point " << i;
}

const std::vector<std::string> kPlyEncodings = {"ascii", "binary_little_endian", "binary_big_endian"};

// ---------------------------------------------------------------------------
// PLY

struct TypeCase
{
    std::string type;
    bool integer;
    double low, high; ///< the type's extremes
};

const std::vector<TypeCase> kPlyTypes = {
    {"char", true, -128, 127},
    {"uchar", true, 0, 255},
    {"short", true, -32768, 32767},
    {"ushort", true, 0, 65535},
    {"int", true, -2147483648.0, 2147483647.0},
    {"uint", true, 0, 2147483647.0}, // beyond int32: see UInt32BeyondInt32BecomesFloat
    {"float", false, -3.4028234663852886e38, 1.17549435e-38},
    {"double", false, -1e300, 4.9406564584124654e-324},
    {"int8", true, -128, 127},
    {"uint8", true, 0, 255},
    {"int16", true, -32768, 32767},
    {"uint16", true, 0, 65535},
    {"int32", true, -2147483648.0, 2147483647.0},
    {"uint32", true, 0, 2147483647.0},
    {"float32", false, -1.5f, 2.25f},
    {"float64", false, 0.1, -0.3},
};

TEST(ReadPly, EveryTypeAndEncodingRoundTripsPositionsAndAttributes)
{
    const TempDir dir;
    for (const TypeCase& typeCase : kPlyTypes) {
        for (const std::string& encoding : kPlyEncodings) {
            SCOPED_TRACE(typeCase.type + " " + encoding);
            // Unsigned types cannot hold the negative sample coordinates.
            std::vector<Eigen::Vector3f> points = kPoints;
            if (typeCase.type.find('u') == 0) {
                for (Eigen::Vector3f& p : points) p = p.cwiseAbs();
            }
            if (typeCase.type == "char" || typeCase.type == "int8" || typeCase.type == "uchar" ||
                typeCase.type == "uint8") {
                for (Eigen::Vector3f& p : points) p = p.cwiseMin(100.f);
            }
            std::vector<Column> columns = xyzColumns(typeCase.type, points);
            columns.push_back({typeCase.type, "value", {typeCase.low, typeCase.high, 0, 1, typeCase.integer ? 7 : 0.5}});

            vdbseg::PointCloudFileInfo info;
            const PointCloud cloud = readBytes(dir, "t.ply", makePly(encoding, columns), {}, &info);
            expectPositions(cloud, points);
            EXPECT_EQ(info.format, PointCloudFormat::Ply);
            EXPECT_EQ(info.encoding, encoding);
            ASSERT_EQ(info.properties.size(), 4u);
            EXPECT_EQ(info.properties[3].name, "value");
            if (typeCase.integer) {
                ASSERT_EQ(cloud.intAttributes.count("value"), 1u);
                const std::vector<std::int32_t>& values = cloud.intAttributes.at("value");
                for (std::size_t i = 0; i < values.size(); ++i) {
                    EXPECT_EQ(values[i], static_cast<std::int32_t>(columns[3].values[i])) << i;
                }
                EXPECT_TRUE(cloud.floatAttributes.empty());
            } else {
                ASSERT_EQ(cloud.floatAttributes.count("value"), 1u);
                const std::vector<float>& values = cloud.floatAttributes.at("value");
                for (std::size_t i = 0; i < values.size(); ++i) {
                    EXPECT_EQ(values[i], static_cast<float>(columns[3].values[i])) << i;
                }
            }
        }
    }
}

TEST(ReadPly, DoublePositionsAreRoundedToFloat)
{
    const TempDir dir;
    const double precise = 0.1234567890123;
    std::vector<Column> columns = {{"double", "x", {precise}}, {"double", "y", {-precise}}, {"double", "z", {1e-3}}};
    for (const std::string& encoding : kPlyEncodings) {
        const PointCloud cloud = readBytes(dir, "d.ply", makePly(encoding, columns));
        EXPECT_EQ(cloud.positions[0], Eigen::Vector3f(static_cast<float>(precise), static_cast<float>(-precise), 1e-3f));
    }
}

TEST(ReadPly, UInt32BeyondInt32BecomesFloatAttributeWithNote)
{
    const TempDir dir;
    std::vector<Column> columns = xyzColumns("float", {{0, 0, 0}, {1, 1, 1}});
    columns.push_back({"uint", "stamp", {4294967295.0, 3}});
    columns.push_back({"uint", "small", {2147483647.0, 3}});
    for (const std::string& encoding : kPlyEncodings) {
        vdbseg::PointCloudFileInfo info;
        const PointCloud cloud = readBytes(dir, "u.ply", makePly(encoding, columns), {}, &info);
        ASSERT_EQ(cloud.floatAttributes.count("stamp"), 1u);
        EXPECT_EQ(cloud.floatAttributes.at("stamp")[0], 4294967296.f);
        EXPECT_EQ(cloud.floatAttributes.at("stamp")[1], 3.f);
        EXPECT_EQ(cloud.intAttributes.at("small"), (std::vector<std::int32_t>{2147483647, 3}));
        EXPECT_EQ(info.properties[3].role, "float attribute (values beyond int32)");
        ASSERT_EQ(info.notes.size(), 1u);
        EXPECT_NE(info.notes[0].find("stamp"), std::string::npos);
    }
}

TEST(ReadPly, NormalsColoursAndLabelsAreMapped)
{
    const TempDir dir;
    const std::vector<Eigen::Vector3f> points = {{0, 0, 0}, {1, 0, 0}};
    struct Case
    {
        std::vector<Column> extra;
        std::array<std::uint8_t, 3> secondColor;
    };
    const std::vector<Case> cases = {
        {{{"float", "nx", {0, 1}}, {"float", "ny", {1, 0}}, {"float", "nz", {0, 0}},
          {"uchar", "red", {10, 255}}, {"uchar", "green", {20, 128}}, {"uchar", "blue", {30, 0}},
          {"int", "label", {3, -1}}},
         {255, 128, 0}},
        {{{"double", "normal_x", {0, 1}}, {"double", "normal_y", {1, 0}}, {"double", "normal_z", {0, 0}},
          {"uchar", "diffuse_red", {10, 255}}, {"uchar", "diffuse_green", {20, 128}},
          {"uchar", "diffuse_blue", {30, 0}}, {"float", "label", {3, -1}}},
         {255, 128, 0}},
        // float colours are 0..1, 16-bit ones 0..65535.
        {{{"float", "nx", {0, 1}}, {"float", "ny", {1, 0}}, {"float", "nz", {0, 0}},
          {"float", "red", {10 / 255.0, 1.0}}, {"ushort", "green", {20 * 257, 65535}},
          {"double", "blue", {30 / 255.0, -0.5}}, {"uchar", "label", {3, 255}}},
         {255, 255, 0}},
    };
    for (std::size_t c = 0; c < cases.size(); ++c) {
        for (const std::string& encoding : kPlyEncodings) {
            SCOPED_TRACE("case " + std::to_string(c) + " " + encoding);
            std::vector<Column> columns = xyzColumns("float", points);
            columns.insert(columns.end(), cases[c].extra.begin(), cases[c].extra.end());
            const PointCloud cloud = readBytes(dir, "n.ply", makePly(encoding, columns));
            ASSERT_TRUE(cloud.hasNormals());
            EXPECT_EQ(cloud.normals[0], Eigen::Vector3f(0, 1, 0));
            EXPECT_EQ(cloud.normals[1], Eigen::Vector3f(1, 0, 0));
            ASSERT_TRUE(cloud.hasColors());
            EXPECT_EQ(cloud.colors[0], (std::array<std::uint8_t, 3>{10, 20, 30}));
            EXPECT_EQ(cloud.colors[1], cases[c].secondColor);
            ASSERT_EQ(cloud.intAttributes.count("label"), 1u);
            EXPECT_EQ(cloud.intAttributes.at("label")[0], 3);
            EXPECT_TRUE(cloud.floatAttributes.empty());
        }
    }
}

TEST(ReadPly, IncompleteNormalsAndColoursStayAttributes)
{
    const TempDir dir;
    std::vector<Column> columns = xyzColumns("float", kPoints);
    columns.push_back({"float", "nx", {1, 1, 1, 1, 1}});
    columns.push_back({"uchar", "red", {1, 2, 3, 4, 5}});
    const PointCloud cloud = readBytes(dir, "p.ply", makePly("ascii", columns));
    EXPECT_FALSE(cloud.hasNormals());
    EXPECT_FALSE(cloud.hasColors());
    EXPECT_EQ(cloud.floatAttributes.count("nx"), 1u);
    EXPECT_EQ(cloud.intAttributes.at("red"), (std::vector<std::int32_t>{1, 2, 3, 4, 5}));
}

TEST(ReadPly, PropertiesInAnyOrderAndOtherElementsAnywhere)
{
    const TempDir dir;
    for (const std::string& encoding : kPlyEncodings) {
        SCOPED_TRACE(encoding);
        std::string faceHeader, faceData;
        facesFor(encoding, faceHeader, faceData);
        std::vector<Column> columns = xyzColumns("float", kPoints);
        // z y x order, an attribute first, a list property inside the vertex element.
        std::vector<Column> shuffled = {{"short", "quality", {1, 2, 3, 4, 5}}, columns[2], columns[1], columns[0]};
        std::string header = "";
        for (const Column& c : shuffled) header += "property " + c.type + " " + c.name + "\n";
        header += "property list uchar float extra\n";
        std::string text = "ply\nformat " + encoding + " 1.0\n" + faceHeader + "element vertex 5\n" + header +
                           "element edge 1\nproperty int a\nproperty int b\nend_header\n" + faceData;
        const bool big = encoding == "binary_big_endian";
        for (std::size_t i = 0; i < 5; ++i) {
            if (encoding == "ascii") {
                for (const Column& c : shuffled) text += number(c.values[i], c.type) + " ";
                text += i % 2 ? "2 0.5 1.5\n" : "0\n";
            } else {
                for (const Column& c : shuffled) appendBinary(text, c.values[i], c.type, big);
                appendBinary(text, i % 2 ? 2 : 0, "uchar", big);
                for (std::size_t item = 0; item < (i % 2 ? 2u : 0u); ++item) appendBinary(text, 0.5, "float", big);
            }
        }
        if (encoding == "ascii") text += "0 1\n";
        else appendBinary(text, 0, "int", big), appendBinary(text, 1, "int", big);

        vdbseg::PointCloudFileInfo info;
        const PointCloud cloud = readBytes(dir, "o.ply", text, {}, &info);
        expectPositions(cloud, kPoints);
        EXPECT_EQ(cloud.intAttributes.at("quality"), (std::vector<std::int32_t>{1, 2, 3, 4, 5}));
        ASSERT_EQ(info.properties.size(), 5u);
        EXPECT_EQ(info.properties[4].type, "list");
        EXPECT_EQ(info.properties[4].role, "ignored (list)");
        EXPECT_EQ(info.notes.size(), 2u); // face and edge elements
    }
}

TEST(ReadPly, CrLfHeaderAndCommentsAreAccepted)
{
    const TempDir dir;
    const std::string text =
        "ply\r\nformat ascii 1.0\r\ncomment made on Windows\r\nobj_info scanner 1\r\nelement vertex 2\r\n"
        "property float x\r\nproperty float y\r\nproperty float z\r\nend_header\r\n1 2 3\r\n\r\n4 5 6\r\n";
    expectPositions(readBytes(dir, "w.ply", text), {{1, 2, 3}, {4, 5, 6}});
}

// ---------------------------------------------------------------------------
// OFF

TEST(ReadOff, VariantsGiveNormalsAndColours)
{
    const TempDir dir;
    const PointCloud plain = readBytes(dir, "a.off", "OFF\n# comment\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    expectPositions(plain, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
    EXPECT_FALSE(plain.hasNormals());

    const PointCloud sameLine = readBytes(dir, "b.off", "OFF 2 0 0\n1 2 3\n4 5 6\n");
    expectPositions(sameLine, {{1, 2, 3}, {4, 5, 6}});

    const PointCloud normals = readBytes(dir, "c.off", "NOFF\n2 0 0\n1 2 3 0 0 1\n4 5 6 1 0 0\n");
    ASSERT_TRUE(normals.hasNormals());
    EXPECT_EQ(normals.normals[1], Eigen::Vector3f(1, 0, 0));

    // Integer colours are 0..255, float colours 0..1; a fourth (alpha) value is dropped.
    const PointCloud colours = readBytes(dir, "d.off", "COFF\n2 0 0\n1 2 3 255 128 0 255\n4 5 6 1.0 0.5 0.0\n");
    ASSERT_TRUE(colours.hasColors());
    EXPECT_EQ(colours.colors[0], (std::array<std::uint8_t, 3>{255, 128, 0}));
    EXPECT_EQ(colours.colors[1], (std::array<std::uint8_t, 3>{255, 128, 0}));

    const PointCloud both = readBytes(dir, "e.off", "CNOFF\n1 0 0\n1 2 3 0 1 0 10 20 30\n");
    EXPECT_EQ(both.normals[0], Eigen::Vector3f(0, 1, 0));
    EXPECT_EQ(both.colors[0], (std::array<std::uint8_t, 3>{10, 20, 30}));

    const PointCloud homogeneous = readBytes(dir, "f.off", "4OFF\n1 0 0\n2 4 6 2\n");
    expectPositions(homogeneous, {{1, 2, 3}});

    const PointCloud textured = readBytes(dir, "g.off", "STOFF\n1 0 0\n1 2 3 0.5 0.5\n");
    expectPositions(textured, {{1, 2, 3}});
}

// ---------------------------------------------------------------------------
// OBJ

TEST(ReadObj, VerticesColoursAndNormals)
{
    const TempDir dir;
    const PointCloud plain = readBytes(dir, "a.obj",
                                       "# test\nmtllib x.mtl\no thing\nv 1 2 3\nv 4 5 6 1.0\nvt 0 0\nv 7 8 9\nf 1 2 3\n");
    expectPositions(plain, {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}});
    EXPECT_FALSE(plain.hasNormals());

    const PointCloud coloured = readBytes(dir, "b.obj", "v 1 2 3 1 0.5 0\nv 4 5 6 0 0 1\n");
    ASSERT_TRUE(coloured.hasColors());
    EXPECT_EQ(coloured.colors[0], (std::array<std::uint8_t, 3>{255, 128, 0}));

    vdbseg::PointCloudFileInfo info;
    const PointCloud byte = readBytes(dir, "c.obj", "v 1 2 3 255 128 0\nv 4 5 6 0 0 1\n", {}, &info);
    EXPECT_EQ(byte.colors[0], (std::array<std::uint8_t, 3>{255, 128, 0}));
    EXPECT_EQ(byte.colors[1], (std::array<std::uint8_t, 3>{0, 0, 1}));
    EXPECT_EQ(info.notes.size(), 1u);

    const PointCloud mixed = readBytes(dir, "d.obj", "v 1 2 3 1 0.5 0\nv 4 5 6\n", {}, &info);
    EXPECT_FALSE(mixed.hasColors());
}

TEST(ReadObj, NormalsKeptOnlyWhenOneToOne)
{
    const TempDir dir;
    vdbseg::PointCloudFileInfo info;
    // Equal counts, no face pairs them: in order.
    PointCloud cloud = readBytes(dir, "a.obj", "v 0 0 0\nv 1 0 0\nvn 0 0 1\nvn 0 1 0\n", {}, &info);
    ASSERT_TRUE(cloud.hasNormals());
    EXPECT_EQ(cloud.normals[1], Eigen::Vector3f(0, 1, 0));

    // Faces pair vertices with other normal indices (v//vn, v/vt/vn, negative).
    cloud = readBytes(dir, "b.obj",
                      "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 1 0 0\nvn 0 1 0\nvn 0 0 1\nvt 0 0\n"
                      "f 1//3 2/1/1 -1//-2\nf 3//2 1//3 2//1\n",
                      {}, &info);
    ASSERT_TRUE(cloud.hasNormals());
    EXPECT_EQ(cloud.normals[0], Eigen::Vector3f(0, 0, 1));
    EXPECT_EQ(cloud.normals[1], Eigen::Vector3f(1, 0, 0));
    EXPECT_EQ(cloud.normals[2], Eigen::Vector3f(0, 1, 0));

    // A vertex with two normals (a crease): dropped, with a note.
    cloud = readBytes(dir, "c.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 1 0 0\nvn 0 1 0\nf 1//1 2//1 3//1\nf 1//2 3//2 2//2\n", {}, &info);
    EXPECT_FALSE(cloud.hasNormals());
    ASSERT_EQ(info.notes.size(), 1u);
    EXPECT_NE(info.notes[0].find("several normals"), std::string::npos);

    // Fewer normals than vertices, no faces: dropped.
    cloud = readBytes(dir, "d.obj", "v 0 0 0\nv 1 0 0\nvn 0 0 1\n", {}, &info);
    EXPECT_FALSE(cloud.hasNormals());
    EXPECT_EQ(info.notes.size(), 1u);

    // Out-of-range face index: an error.
    EXPECT_NE(inputError(dir, "e.obj", "v 0 0 0\nvn 0 0 1\nf 1//2\n").find("refers to no vertex"), std::string::npos);
}

// ---------------------------------------------------------------------------
// XYZ text

TEST(ReadXyz, ColumnsByCountHeaderOrCaller)
{
    const TempDir dir;
    const PointCloud three = readBytes(dir, "a.xyz", "# comment\n1 2 3\n4,5,6\n\n7\t8\t9 # trailing\n");
    expectPositions(three, {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}});

    const PointCloud six = readBytes(dir, "b.txt", "1 2 3 0 0 1\n4 5 6 1 0 0\n");
    ASSERT_TRUE(six.hasNormals());
    EXPECT_EQ(six.normals[1], Eigen::Vector3f(1, 0, 0));

    vdbseg::PointCloudFileInfo info;
    const PointCloud pts = readBytes(dir, "c.pts", "2\n1 2 3 -120 255 128 0\n4 5 6 40 1 2 3\n", {}, &info);
    EXPECT_EQ(pts.colors[0], (std::array<std::uint8_t, 3>{255, 128, 0}));
    EXPECT_EQ(pts.floatAttributes.at("intensity")[0], -120.f);
    EXPECT_EQ(info.notes.size(), 1u); // the layout assumed

    const PointCloud named = readBytes(dir, "d.csv", "X,Y,Z,Label,curv\n1,2,3,7,0.5\n4,5,6,8.0,0.25\n");
    EXPECT_EQ(named.intAttributes.at("label"), (std::vector<std::int32_t>{7, 8}));
    EXPECT_EQ(named.floatAttributes.at("curv"), (std::vector<float>{0.5f, 0.25f}));
    expectPositions(named, {{1, 2, 3}, {4, 5, 6}});

    const PointCloud excel = readBytes(dir, "bom.csv", "\xEF\xBB\xBFx,y,z,label\r\n1,2,3,4\r\n");
    EXPECT_EQ(excel.intAttributes.at("label")[0], 4);

    const PointCloud cloudCompare = readBytes(dir, "e.asc", "//X,Y,Z,R,G,B\n1 2 3 10 20 30\n");
    EXPECT_EQ(cloudCompare.colors[0], (std::array<std::uint8_t, 3>{10, 20, 30}));

    ReadOptions options;
    options.textColumns = {"z", "_", "x", "y", "label"};
    const PointCloud caller = readBytes(dir, "f.xyz", "3 99 1 2 5\n", options);
    expectPositions(caller, {{1, 2, 3}});
    EXPECT_EQ(caller.intAttributes.at("label")[0], 5);

    const PointCloud wide = readBytes(dir, "g.xyz", "1 2 3 4 5\n");
    EXPECT_EQ(wide.floatAttributes.at("column_4")[0], 4.f);
    EXPECT_EQ(wide.floatAttributes.at("column_5")[0], 5.f);
}

TEST(ReadXyz, BadCallerColumnsAreParameterErrors)
{
    const TempDir dir;
    for (const std::vector<std::string>& columns :
         {std::vector<std::string>{"x", "y"}, {"x", "y", "z", "x"}, {"x", "y", "z", ""}, {"x", "y z", "z"}}) {
        ReadOptions options;
        options.textColumns = columns;
        EXPECT_THROW(readBytes(dir, "a.xyz", "1 2 3\n", options), vdbseg::ParameterError);
    }
    ReadOptions options;
    options.textColumns = {"x", "y", "z"};
    EXPECT_THROW(readBytes(dir, "a.ply", makePly("ascii", xyzColumns("float", kPoints)), options),
                 vdbseg::ParameterError);
}

// ---------------------------------------------------------------------------
// PCD

TEST(ReadPcd, AsciiBinaryAndCompressedAgree)
{
    const TempDir dir;
    // Enough points for long LZF back-references (runs of equal bytes).
    std::vector<Eigen::Vector3f> points;
    for (int i = 0; i < 300; ++i) points.emplace_back(static_cast<float>(i % 7), 0.5f * static_cast<float>(i), -1.f);
    std::vector<PcdColumn> columns = pcdXyz(points);
    std::vector<double> nx, labels, packed, curvature, intensity;
    for (std::size_t i = 0; i < points.size(); ++i) {
        nx.push_back(i % 2 ? 1.0 : 0.0);
        labels.push_back(static_cast<double>(i / 100));
        packed.push_back(static_cast<double>((0xFFu << 24) | ((i % 256) << 16) | (17u << 8) | 200u));
        curvature.push_back(1.0 / static_cast<double>(i + 1));
        intensity.push_back(static_cast<double>(i) - 150);
    }
    columns.push_back({"normal_x", "F", 4, nx});
    columns.push_back({"normal_y", "F", 4, std::vector<double>(points.size(), 0.0)});
    columns.push_back({"normal_z", "F", 4, std::vector<double>(points.size(), 0.0)});
    columns.push_back({"rgba", "U", 4, packed});
    columns.push_back({"label", "U", 4, labels});
    columns.push_back({"curvature", "F", 8, curvature});
    columns.push_back({"intensity", "I", 2, intensity});

    for (const std::string data : {"ascii", "binary", "binary_compressed"}) {
        SCOPED_TRACE(data);
        vdbseg::PointCloudFileInfo info;
        const PointCloud cloud = readBytes(dir, "a.pcd", makePcd(data, columns), {}, &info);
        EXPECT_EQ(info.encoding, data);
        expectPositions(cloud, points);
        ASSERT_TRUE(cloud.hasNormals());
        EXPECT_EQ(cloud.normals[3], Eigen::Vector3f(1, 0, 0));
        ASSERT_TRUE(cloud.hasColors());
        EXPECT_EQ(cloud.colors[258], (std::array<std::uint8_t, 3>{2, 17, 200}));
        EXPECT_EQ(cloud.intAttributes.at("label")[299], 2);
        EXPECT_EQ(cloud.intAttributes.at("intensity")[0], -150);
        EXPECT_EQ(cloud.floatAttributes.at("curvature")[3], 0.25f);
    }
}

TEST(ReadPcd, PackedFloatRgbPaddingAndMultiValueFields)
{
    const TempDir dir;
    const std::uint32_t bits = 0x00FF8010u; // r 255, g 128, b 16
    float packed = 0.f;
    std::memcpy(&packed, &bits, sizeof(packed));
    char text[64];
    *std::to_chars(text, text + 64, packed).ptr = '\0';
    const std::string ascii = "VERSION .7\nFIELDS x y z rgb _ fpfh\nSIZE 4 4 4 4 1 4\nTYPE F F F F U F\n"
                              "COUNT 1 1 1 1 1 3\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3 " +
                              std::string(text) + " 0 0.1 0.2 0.3\n";
    vdbseg::PointCloudFileInfo info;
    const PointCloud cloud = readBytes(dir, "a.pcd", ascii, {}, &info);
    expectPositions(cloud, {{1, 2, 3}});
    EXPECT_EQ(cloud.colors[0], (std::array<std::uint8_t, 3>{255, 128, 16}));
    EXPECT_TRUE(cloud.floatAttributes.empty());
    EXPECT_EQ(info.properties[4].role, "ignored (padding)");
    EXPECT_EQ(info.properties[5].role, "ignored (3 values per point)");

    std::string binary = "VERSION .7\nFIELDS x y z rgb _ fpfh\nSIZE 4 4 4 4 1 4\nTYPE F F F F U F\n"
                         "COUNT 1 1 1 1 1 3\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n";
    for (double v : {1.0, 2.0, 3.0}) appendBinary(binary, v, "float", false);
    binary.append(reinterpret_cast<const char*>(&bits), 4);
    binary += '\0';
    for (double v : {0.1, 0.2, 0.3}) appendBinary(binary, v, "float", false);
    const PointCloud fromBinary = readBytes(dir, "b.pcd", binary);
    EXPECT_EQ(fromBinary.colors[0], (std::array<std::uint8_t, 3>{255, 128, 16}));
}

TEST(ReadPcd, NanPointsOfOrganizedScansCanBeSkipped)
{
    const TempDir dir;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::vector<PcdColumn> columns = pcdXyz({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}});
    columns[0].values[1] = nan;
    columns.push_back({"label", "I", 4, {0, 1, 2, 3}});
    for (const std::string data : {"ascii", "binary", "binary_compressed"}) {
        const std::string bytes = makePcd(data, columns);
        EXPECT_NE(inputError(dir, "n.pcd", bytes).find("point 1 has a non-finite coordinate"), std::string::npos);
        ReadOptions options;
        options.skipNonFinitePoints = true;
        vdbseg::PointCloudFileInfo info;
        const PointCloud cloud = readBytes(dir, "n.pcd", bytes, options, &info);
        expectPositions(cloud, {{0, 0, 0}, {2, 2, 2}, {3, 3, 3}});
        EXPECT_EQ(cloud.intAttributes.at("label"), (std::vector<std::int32_t>{0, 2, 3}));
        EXPECT_EQ(info.notes.back(), "dropped 1 point with a non-finite coordinate");
    }
}

// ---------------------------------------------------------------------------
// Every format carries the same cloud exactly

TEST(ReadAllFormats, OneCloudRoundTripsThroughEveryFormat)
{
    std::mt19937 random(3);
    std::uniform_real_distribution<float> uniform(-10.f, 10.f);
    const std::size_t n = 1000;
    std::vector<Eigen::Vector3f> points, normals;
    std::vector<std::array<std::uint8_t, 3>> colors;
    for (std::size_t i = 0; i < n; ++i) {
        points.emplace_back(uniform(random), uniform(random) * 1e-3f, uniform(random) * 1e4f);
        normals.push_back(Eigen::Vector3f(uniform(random), uniform(random), uniform(random)).normalized());
        colors.push_back({static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(i / 4), static_cast<std::uint8_t>(255 - i % 256)});
    }
    const auto text = [&](const std::string& header, const std::string& prefix, bool withNormals, bool withColors,
                          const std::string& separator) {
        std::string out = header;
        for (std::size_t i = 0; i < n; ++i) {
            out += prefix;
            for (int axis = 0; axis < 3; ++axis) out += number(points[i][axis], "float") + separator;
            if (withNormals) {
                for (int axis = 0; axis < 3; ++axis) out += number(normals[i][axis], "float") + separator;
            }
            if (withColors) {
                for (std::uint8_t channel : colors[i]) out += std::to_string(channel) + separator;
            }
            out.back() = '\n';
        }
        return out;
    };
    std::string obj = text("# generated\n", "v ", false, false, " ");
    for (std::size_t i = 0; i < n; ++i) {
        obj += "vn " + number(normals[i].x(), "float") + " " + number(normals[i].y(), "float") + " " +
               number(normals[i].z(), "float") + "\n";
    }
    std::vector<Column> plyColumns = xyzColumns("float", points);
    std::vector<PcdColumn> pcdColumns = pcdXyz(points);
    for (int axis = 0; axis < 3; ++axis) {
        Column column{"float", std::string("n") + "xyz"[axis], {}};
        for (const Eigen::Vector3f& normal : normals) column.values.push_back(normal[axis]);
        plyColumns.push_back(column);
        pcdColumns.push_back({std::string("normal_") + "xyz"[axis], "F", 4, column.values});
    }
    for (std::size_t channel = 0; channel < 3; ++channel) {
        const char* const names[] = {"red", "green", "blue"};
        Column column{"uchar", names[channel], {}};
        for (const auto& color : colors) column.values.push_back(color[channel]);
        plyColumns.push_back(column);
    }
    std::vector<double> packed;
    for (const auto& color : colors) packed.push_back((color[0] << 16) | (color[1] << 8) | color[2]);
    pcdColumns.push_back({"rgb", "U", 4, packed});

    struct Format
    {
        std::string name, bytes;
        bool colours;
    };
    const std::vector<Format> formats = {
        {"a.ply", makePly("ascii", plyColumns), true},
        {"b.ply", makePly("binary_little_endian", plyColumns), true},
        {"c.ply", makePly("binary_big_endian", plyColumns), true},
        {"d.off", text("CNOFF\n" + std::to_string(n) + " 0 0\n", "", true, true, " "), true},
        {"e.obj", obj, false},
        {"f.xyz", text("", "", true, false, " "), false},
        {"g.csv", text("x,y,z,nx,ny,nz,red,green,blue\n", "", true, true, ","), true},
        {"h.pcd", makePcd("ascii", pcdColumns), true},
        {"i.pcd", makePcd("binary", pcdColumns), true},
        {"j.pcd", makePcd("binary_compressed", pcdColumns), true},
    };
    const TempDir dir;
    for (const Format& format : formats) {
        SCOPED_TRACE(format.name);
        const PointCloud cloud = readBytes(dir, format.name, format.bytes);
        expectPositions(cloud, points);
        ASSERT_TRUE(cloud.hasNormals());
        EXPECT_EQ(cloud.normals, normals);
        EXPECT_EQ(cloud.hasColors(), format.colours);
        if (format.colours) {
            EXPECT_EQ(cloud.colors, colors);
        }
    }
}

// ---------------------------------------------------------------------------
// Format choice

TEST(ReadFormat, DetectedFromContentWhenTheExtensionSaysNothing)
{
    const TempDir dir;
    const std::vector<std::pair<std::string, PointCloudFormat>> files = {
        {makePly("binary_little_endian", xyzColumns("float", kPoints)), PointCloudFormat::Ply},
        {"# a mesh\nOFF\n1 0 0\n1 2 3\n", PointCloudFormat::Off},
        {makePcd("ascii", pcdXyz(kPoints)), PointCloudFormat::Pcd},
        {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n", PointCloudFormat::Pcd},
        {"# exported\nv 1 2 3\n", PointCloudFormat::Obj},
        {"1.5 2 3\n", PointCloudFormat::Xyz},
    };
    for (const auto& [bytes, format] : files) {
        vdbseg::PointCloudFileInfo info;
        EXPECT_NO_THROW(readBytes(dir, "noextension", bytes, {}, &info)) << bytes.substr(0, 20);
        EXPECT_EQ(info.format, format);
        EXPECT_NO_THROW(readBytes(dir, "cloud.dat", bytes, {}, &info));
        EXPECT_EQ(info.format, format);
    }
    // An explicit format wins over the extension.
    ReadOptions options;
    options.format = PointCloudFormat::Xyz;
    EXPECT_EQ(readBytes(dir, "points.ply", "1 2 3\n", options).size(), 1u);
    for (const PointCloudFormat format : {PointCloudFormat::Auto, PointCloudFormat::Ply, PointCloudFormat::Off,
                                          PointCloudFormat::Obj, PointCloudFormat::Xyz, PointCloudFormat::Pcd}) {
        EXPECT_EQ(vdbseg::pointCloudFormatFromName(vdbseg::pointCloudFormatName(format)), format);
    }
    EXPECT_EQ(vdbseg::pointCloudFormatFromName("PCD"), PointCloudFormat::Pcd);
    EXPECT_EQ(vdbseg::pointCloudFormatFromName("las"), std::nullopt);
}

TEST(ReadFormat, InterrupterStopsTheRead)
{
    struct StopAtOnce : vdbseg::Interrupter
    {
        bool wasInterrupted(int) override { return true; }
    } stop;
    const TempDir dir;
    const auto path = dir.file("a.ply");
    writeFileBytes(path, makePly("ascii", xyzColumns("float", kPoints)));
    EXPECT_THROW(vdbseg::readPointCloud(path, {}, nullptr, &stop), vdbseg::InterruptedError);
}

// ---------------------------------------------------------------------------
// Errors: each names the file, says what is wrong, in one line.

struct ErrorCase
{
    std::string name;
    std::string bytes;
    std::string expected; ///< a part of the message
};

std::vector<ErrorCase> errorCases()
{
    const std::string ascii = makePly("ascii", xyzColumns("float", kPoints));
    const std::string binary = makePly("binary_little_endian", xyzColumns("float", kPoints));
    std::vector<Column> nanColumns = xyzColumns("float", kPoints);
    nanColumns[1].values[2] = std::numeric_limits<double>::infinity();
    std::string sixPointsClaimed = makePcd("binary_compressed", pcdXyz(kPoints));
    sixPointsClaimed.replace(sixPointsClaimed.find("WIDTH 5"), 7, "WIDTH 6");
    sixPointsClaimed.replace(sixPointsClaimed.find("POINTS 5"), 8, "POINTS 6");
    return {
        // unknown format
        {"cloud.dat", "hello world\n", "unknown format"},
        {"cloud", std::string("\x1f\x8b\x08\x00", 4), "gzip"},
        // bad header
        {"a.ply", "plyx\nformat ascii 1.0\nend_header\n", "does not start with a 'ply' line"},
        {"a.ply", "ply\nformat ascii 2.0\nend_header\n", "unsupported PLY version"},
        {"a.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n", "unknown format 'binary_middle_endian'"},
        {"a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n", "unknown property type"},
        {"a.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n", "a property before any element"},
        {"a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "no end_header"},
        {"a.ply", "ply\nformat ascii 1.0\nelement face 0\nend_header\n", "no vertex element"},
        {"a.ply", "ply\nformat ascii 1.0\nelement vertex -3\nend_header\n", "element <name> <count>"},
        {"a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n", "no x, y and z"},
        {"a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float x\nend_header\n", "appears twice"},
        {"a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty list float int x\nend_header\n", "list count type"},
        {"a.ply", "ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\nproperty float y\nproperty float z\nend_header\n", "more than vdbseg's limit"},
        {"a.off", "OFX\n1 0 0\n1 2 3\n", "not an OFF keyword"},
        {"a.off", "nOFF\n3\n1 0 0\n1 2 3\n", "nOFF"},
        {"a.off", "OFF BINARY\n", "binary OFF"},
        {"a.off", "OFF\nmany 0 0\n", "bad vertex count"},
        {"a.pcd", "FIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n", "SIZE 3"},
        {"a.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n1 2 3\n", "different numbers of fields"},
        {"a.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA lzma\n", "unknown DATA kind"},
        {"a.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\n", "no DATA line"},
        {"a.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nFOO 3\nDATA ascii\n", "unknown keyword 'FOO'"},
        {"a.obj", "v 1 2\n", "'v' has 2 values"},
        {"a.obj", "v 1 2 abc\n", "bad number 'abc'"},
        {"a.xyz", "x y z\n1 2 3\nfoo bar baz\n", "'foo' is not a float32 value"},
        // truncated data
        {"a.ply", binary.substr(0, binary.size() - 5), "truncated data"},
        {"a.ply", ascii.substr(0, ascii.size() - 12), "truncated data: the file ends after 4 of 5 vertices"},
        {"a.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty double x\nproperty double y\nproperty double z\nend_header\nabc", "the header declares 4000000000 vertex rows"},
        {"a.ply", "ply\nformat ascii 1.0\nelement face 900000000000\nproperty list uchar int v\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n3 0 0 0\n", "the file ends after 1 of 900000000000 'face' rows"},
        {"a.off", "OFF\n3 0 0\n1 2 3\n4 5 6\n", "the file ends after 2 of 3 vertices"},
        {"a.off", "OFF\n300000000 0 0\n1 2 3\n", "the file ends after 1 of 300000000 vertices"},
        {"a.pcd", makePcd("binary", pcdXyz(kPoints)).substr(0, 200), "truncated data"},
        {"a.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\nDATA ascii\n1 2 3\n", "ends after 1 of 3 points"},
        // count mismatch
        {"a.ply", ascii + "7 8 9\n", "count mismatch"},
        {"a.ply", binary + std::string(12, '\0'), "count mismatch"},
        {"a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3 4\n", "more values than the header's properties"},
        {"a.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1.5 2.5 3.5\n1.5 2.5\n", "fewer values"},
        {"a.xyz", "1 2 3\n4 5 6 7\n", "line 2 has 4 values, expected 3"},
        {"a.xyz", "1 2 3\n4", "line 2 has 1 values, expected 3"},
        {"a.pts", "3\n1 2 3\n4 5 6\n", "declares 3 points, the file has 2"},
        {"a.pcd", makePcd("ascii", pcdXyz(kPoints), "POINTS 6"), "POINTS 6 is not WIDTH 5 x HEIGHT 1"},
        {"a.pcd", makePcd("binary", pcdXyz(kPoints)) + std::string(12, '\0'), "count mismatch"},
        {"a.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3 4\n", "has 4 values, expected 3"},
        {"a.pcd", sixPointsClaimed, "unpacks to 60 bytes, the header's 6 points need 72"},
        {"a.pcd", makePcd("ascii", pcdXyz(kPoints)) + "7 8 9\n", "data continues after the 5 points"},
        {"a.pcd", makePcd("binary_compressed", pcdXyz(kPoints)) + std::string(12, '\0'), "12 bytes follow the compressed block"},
        {"a.xyz", "1 2 3\r4 5 6\r7 8 9\r", "lone carriage return"},
        {"a.xyz", "x,y,z\r1,2,3\r4,5,6\r", "lone carriage return"},
        // non-finite coordinate
        {"a.ply", makePly("binary_big_endian", nanColumns), "point 2 has a non-finite coordinate"},
        {"a.xyz", "1 2 3\nnan 1 1\n", "point 1 has a non-finite coordinate"},
        {"a.xyz", "1 2 1e999\n", "point 0 has a non-finite coordinate"},
        {"a.off", "4OFF\n1 0 0\n1 2 3 0\n", "non-finite"},
        // empty cloud
        {"a.ply", makePly("ascii", xyzColumns("float", {})), "the point cloud is empty"},
        {"a.xyz", "# nothing here\n\n", "the point cloud is empty"},
        {"a.obj", "vt 0 0\n", "the point cloud is empty"},
        {"a.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 0\nDATA binary\n", "the point cloud is empty"},
        {"a.xyz", "", "the file is empty"},
        // bad values
        {"a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty uchar x\nproperty float y\nproperty float z\nend_header\n300 2 3\n", "'300', not a uint8 value"},
        {"a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty float label\nend_header\n1 2 3 2.5\n", "label 2.5 is not an int32 value"},
        {"a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty uint label\nend_header\n1 2 3 4294967295\n", "label 4294967295 is not an int32 value"},
    };
}

TEST(ReadErrors, EachCaseGivesAOneLineMessageNamingTheFile)
{
    const TempDir dir;
    for (const ErrorCase& errorCase : errorCases()) {
        SCOPED_TRACE(errorCase.name + ": expecting '" + errorCase.expected + "'");
        const std::string message = inputError(dir, errorCase.name, errorCase.bytes);
        ASSERT_FALSE(message.empty()) << "no InputError";
        EXPECT_EQ(message.rfind(dir.file(errorCase.name).string() + ": ", 0), 0u) << message;
        EXPECT_NE(message.find(errorCase.expected), std::string::npos) << message;
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
}

TEST(ReadErrors, FifoWithoutAWriterIsRefusedAtOnce)
{
    const TempDir dir;
    const auto fifo = dir.file("pipe.ply");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    auto read = std::async(std::launch::async, [&fifo]() -> std::string {
        try {
            vdbseg::readPointCloud(fifo);
        } catch (const vdbseg::InputError& error) {
            return error.what();
        }
        return "read";
    });
    if (read.wait_for(std::chrono::seconds(20)) == std::future_status::timeout) {
        // Lets a reader blocked in open() go on, so the test ends.
        const int writer = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
        if (writer >= 0) ::close(writer);
        ADD_FAILURE() << "the read waited for a writer";
    }
    EXPECT_NE(read.get().find("not a regular file"), std::string::npos);
}

TEST(ReadErrors, AFileTruncatedWhileItIsReadIsAnErrorNotACrash)
{
    // A mapped file that shrinks under the parser raises SIGBUS, which would
    // end this test program; a file read into memory ends early instead,
    // and is then read whole or found truncated. The truncation comes at
    // several moments of a read that takes tens of milliseconds.
    const TempDir dir;
    const auto path = dir.file("big.ply");
    std::string content = "ply\nformat ascii 1.0\nelement vertex 600000\nproperty float x\n"
                          "property float y\nproperty float z\nend_header\n";
    for (int i = 0; i < 600000; ++i) {
        content += std::to_string(i % 1000) + ".125 " + std::to_string(i / 1000) + ".5 0.0625\n";
    }
    for (const int delayMs : {0, 2, 5, 10, 20, 40}) {
        writeFileBytes(path, content);
        std::thread truncate([&] {
            std::this_thread::sleep_for(std::chrono::milliseconds(delayMs));
            EXPECT_EQ(::truncate(path.c_str(), 1000), 0);
        });
        try {
            const PointCloud cloud = vdbseg::readPointCloud(path);
            EXPECT_EQ(cloud.size(), 600000u);
        } catch (const vdbseg::InputError& error) {
            EXPECT_EQ(std::string(error.what()).find('\n'), std::string::npos) << error.what();
        }
        truncate.join();
    }
}

TEST(ReadErrors, MissingFileAndDirectory)
{
    const TempDir dir;
    EXPECT_THROW(vdbseg::readPointCloud(dir.file("absent.ply")), vdbseg::InputError);
    try {
        vdbseg::readPointCloud(dir.path());
        FAIL() << "a directory was read";
    } catch (const vdbseg::InputError& error) {
        EXPECT_NE(std::string(error.what()).find("not a regular file"), std::string::npos);
    }
}

TEST(ReadErrors, CorruptCompressedPcd)
{
    const TempDir dir;
    std::string good = makePcd("binary_compressed", pcdXyz(kPoints));
    const std::size_t data = good.find("DATA binary_compressed\n") + 23;
    // The uncompressed size claims more than 88 times the compressed size.
    std::string tooLarge = makePcd("binary_compressed", pcdXyz(std::vector<Eigen::Vector3f>(1000, {1, 1, 1})));
    const std::size_t data2 = tooLarge.find("DATA binary_compressed\n") + 23;
    tooLarge[data2] = 1, tooLarge[data2 + 1] = 0, tooLarge[data2 + 2] = 0, tooLarge[data2 + 3] = 0;
    tooLarge.resize(data2 + 9);
    EXPECT_NE(inputError(dir, "a.pcd", tooLarge).find("cannot unpack"), std::string::npos);
    // A back-reference before the start of the output.
    std::string backwards = good;
    backwards[data + 8] = static_cast<char>(0xE0);
    EXPECT_NE(inputError(dir, "b.pcd", backwards).find("corrupt binary_compressed data"), std::string::npos);
}

// ---------------------------------------------------------------------------
// Robustness: damaged versions of every kind of file must fail cleanly.

std::vector<std::pair<std::string, std::string>> sampleFiles()
{
    std::vector<std::pair<std::string, std::string>> files;
    for (const std::string& encoding : kPlyEncodings) {
        std::string faceHeader, faceData;
        facesFor(encoding, faceHeader, faceData);
        std::vector<Column> columns = xyzColumns("float", kPoints);
        columns.push_back({"double", "nx", {0, 1, 0, 1, 0}});
        columns.push_back({"double", "ny", {0, 1, 0, 1, 0}});
        columns.push_back({"double", "nz", {0, 1, 0, 1, 0}});
        columns.push_back({"uchar", "red", {1, 2, 3, 4, 5}});
        columns.push_back({"uchar", "green", {1, 2, 3, 4, 5}});
        columns.push_back({"uchar", "blue", {1, 2, 3, 4, 5}});
        columns.push_back({"uint", "label", {1, 2, 3, 4, 5}});
        files.emplace_back("s.ply", makePly(encoding, columns, faceHeader, faceData));
        files.emplace_back("t.ply", makePly(encoding, columns, "", "", faceHeader, faceData));
    }
    files.emplace_back("s.off", "CNOFF\n# c\n3 1 0\n0 0 0 0 0 1 255 0 0\n1 0 0 0 0 1 0 255 0\n0 1 0 0 0 1 0 0 255\n3 0 1 2\n");
    files.emplace_back("s.obj", "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nvn 0 0 1\nvn 0 1 0\nvn 1 0 0\nf 1//1 2//2 3//3\n");
    files.emplace_back("s.xyz", "# c\nx,y,z,label\n0,0,0,1\n1,0,0,2\n0,1,0,3\n");
    files.emplace_back("s.pts", "3\n0 0 0 1 2 3 4\n1 0 0 1 2 3 4\n0 1 0 1 2 3 4\n");
    std::vector<PcdColumn> pcd = pcdXyz(kPoints);
    pcd.push_back({"rgb", "F", 4, {1e-39, 2e-39, 0, 0, 0}});
    pcd.push_back({"label", "U", 4, {1, 2, 3, 4, 5}});
    for (const std::string data : {"ascii", "binary", "binary_compressed"}) files.emplace_back("s.pcd", makePcd(data, pcd));
    return files;
}

/// Reads @a bytes; true when it succeeded, false on a vdbseg::Error; any
/// other exception fails the test.
bool readsCleanly(const TempDir& dir, const std::string& name, const std::string& bytes)
{
    try {
        readBytes(dir, name, bytes);
        return true;
    } catch (const vdbseg::Error&) {
        return false;
    } catch (const std::exception& e) {
        ADD_FAILURE() << name << ": unexpected " << typeid(e).name() << ": " << e.what();
        return false;
    }
}

TEST(ReadRobustness, SampleFilesReadAndEveryTruncatedPrefixFailsCleanly)
{
    const TempDir dir;
    std::size_t failures = 0, prefixes = 0;
    for (const auto& [name, bytes] : sampleFiles()) {
        ASSERT_TRUE(readsCleanly(dir, name, bytes)) << name << " does not read";
        for (std::size_t length = 0; length < bytes.size(); ++length) {
            ++prefixes;
            if (!readsCleanly(dir, name, bytes.substr(0, length))) ++failures;
        }
    }
    // Text files cut at a line end are valid smaller clouds; most prefixes are not.
    EXPECT_GT(failures, prefixes * 3 / 4);
}

TEST(ReadRobustness, RandomByteChangesFailCleanly)
{
    const TempDir dir;
    std::mt19937 random(20240613);
    const std::string interesting = "0123456789 \n\r-+.eE#/,abcdefnxyzOFFply\x00\xff";
    for (const auto& [name, bytes] : sampleFiles()) {
        const std::size_t headerEnd = std::min(bytes.size(), std::max(bytes.find("end_header"), bytes.find("DATA")) + 40);
        for (int trial = 0; trial < 250; ++trial) {
            std::string damaged = bytes;
            const int changes = 1 + static_cast<int>(random() % 4);
            for (int change = 0; change < changes; ++change) {
                // Mostly inside the header, where counts and types live.
                const std::size_t limit = trial % 4 == 0 ? damaged.size() : std::min(headerEnd, damaged.size());
                const std::size_t at = random() % limit;
                damaged[at] = random() % 2 ? static_cast<char>(random() % 256)
                                           : interesting[random() % interesting.size()];
            }
            readsCleanly(dir, name, damaged);
        }
    }
}

// ---------------------------------------------------------------------------
// The real scans, when present.

TEST(ReadSharedScans, StanfordBunnyAndIgea)
{
    VDBSEG_REQUIRE_SHARED_DATA(bunny, "bun_zipper.ply");
    vdbseg::PointCloudFileInfo info;
    const PointCloud cloud = vdbseg::readPointCloud(bunny, {}, &info);
    EXPECT_EQ(cloud.size(), 35947u);
    EXPECT_EQ(info.encoding, "ascii");
    EXPECT_EQ(cloud.floatAttributes.count("confidence"), 1u);
    EXPECT_EQ(cloud.floatAttributes.count("intensity"), 1u);
    // First vertex line of the file: -0.0378297 0.12794 0.00447467 0.850855 0.5
    EXPECT_EQ(cloud.positions[0], Eigen::Vector3f(-0.0378297f, 0.12794f, 0.00447467f));
    EXPECT_EQ(cloud.floatAttributes.at("confidence")[0], 0.850855f);

    VDBSEG_REQUIRE_SHARED_DATA(igea, "igea.ply");
    const PointCloud head = vdbseg::readPointCloud(igea, {}, &info);
    EXPECT_EQ(head.size(), 134345u);
    EXPECT_EQ(info.encoding, "binary_little_endian");
    EXPECT_EQ(info.notes.size(), 1u); // the tristrips element
}

TEST(ReadSharedScans, OtherScansHaveTheirDocumentedCounts)
{
    const std::vector<std::tuple<std::string, std::size_t, bool>> scans = {
        {"horse.ply", 48485, true},           {"armadillo_pts38k.ply", 38294, true},
        {"armadillo_libigl.obj", 43243, false}, {"nefertiti.obj", 49971, false},
        {"max_planck_decimated.obj", 5272, false}, {"bunny_scans/bun000.ply", 40256, false},
        {"dragon_stand/dragonStandRight_0.ply", 41841, false},
    };
    std::size_t found = 0;
    for (const auto& [name, count, normals] : scans) {
        const auto path = vdbseg::test::sharedDataFile(name);
        if (!path) continue;
        ++found;
        const PointCloud cloud = vdbseg::readPointCloud(*path);
        EXPECT_EQ(cloud.size(), count) << name;
        EXPECT_EQ(cloud.hasNormals(), normals) << name;
    }
    if (found == 0) GTEST_SKIP() << "no shared scan present";
}

} // namespace
