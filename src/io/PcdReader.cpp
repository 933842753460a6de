// PCD (Point Cloud Library): a text header (FIELDS, SIZE, TYPE, COUNT,
// WIDTH, HEIGHT, POINTS, DATA), then the points as text lines, packed
// little-endian records, or LZF-compressed columns (binary_compressed).
#include "ReaderSupport.h"

namespace vdbseg::io {

namespace {

struct PcdField
{
    std::string name;
    ScalarType type = ScalarType::Float32;
    std::size_t count = 1; ///< values per point
};

enum class PcdData { Ascii, Binary, BinaryCompressed };

struct PcdHeader
{
    std::vector<PcdField> fields;
    std::uint64_t points = 0;
    PcdData data = PcdData::Ascii;
    std::size_t dataOffset = 0;
    std::size_t lineCount = 0;

    std::size_t rowBytes() const
    {
        std::size_t bytes = 0;
        for (const PcdField& field : fields) bytes += scalarSize(field.type) * field.count;
        return bytes;
    }
};

/// Largest COUNT and record size accepted: POINTS x record bytes then stays
/// far from overflowing.
constexpr long long kMaxFieldCount = 1 << 20;
constexpr std::size_t kMaxRowBytes = 1 << 24;

PcdHeader parseHeader(const ReadContext& context)
{
    LineReader lines(context.bytes);
    const auto headerError = [&](const std::string& what) {
        context.fail("bad header: line " + std::to_string(lines.lineNumber()) + ": " + what);
    };
    const auto integer = [&](std::string_view token, const char* key) {
        long long value = -1;
        if (!parseInteger(token, value) || value < 0) {
            headerError(std::string("bad ") + key + " value " + quoteToken(token));
        }
        return value;
    };

    std::vector<std::string> names;
    std::vector<long long> sizes, counts;
    std::vector<std::string_view> types;
    long long width = -1, height = 1, points = -1;
    bool dataSeen = false;
    PcdHeader header;
    std::string_view line;
    while (!dataSeen && lines.next(line)) {
        if (!line.empty() && line.front() == '#') continue;
        FieldReader fields(line, false);
        const std::string_view key = fields.next();
        if (key.empty() || key == "VERSION" || key == "VIEWPOINT") continue;
        std::vector<std::string_view> values;
        for (std::string_view value; !(value = fields.next()).empty();) values.push_back(value);
        const auto single = [&] {
            if (values.size() != 1) headerError(std::string(key) + " needs one value");
            return integer(values[0], std::string(key).c_str());
        };
        if (key == "FIELDS") {
            names.assign(values.begin(), values.end());
        } else if (key == "SIZE") {
            for (std::string_view value : values) sizes.push_back(integer(value, "SIZE"));
        } else if (key == "TYPE") {
            types = values;
        } else if (key == "COUNT") {
            for (std::string_view value : values) counts.push_back(integer(value, "COUNT"));
        } else if (key == "WIDTH") {
            width = single();
        } else if (key == "HEIGHT") {
            height = single();
        } else if (key == "POINTS") {
            points = single();
        } else if (key == "DATA") {
            const std::string_view kind = values.empty() ? std::string_view() : values[0];
            if (kind == "ascii") header.data = PcdData::Ascii;
            else if (kind == "binary") header.data = PcdData::Binary;
            else if (kind == "binary_compressed") header.data = PcdData::BinaryCompressed;
            else headerError("unknown DATA kind " + quoteToken(kind));
            dataSeen = true;
        } else {
            headerError("unknown keyword " + quoteToken(key));
        }
    }
    if (!dataSeen) context.fail("bad header: no DATA line");
    if (names.empty()) context.fail("bad header: no FIELDS");
    if (counts.empty()) counts.assign(names.size(), 1);
    if (sizes.size() != names.size() || types.size() != names.size() || counts.size() != names.size()) {
        context.fail("bad header: FIELDS, SIZE, TYPE and COUNT list different numbers of fields");
    }
    if (width < 0) context.fail("bad header: no WIDTH");
    if (width > 0 && static_cast<std::uint64_t>(height) > kMaxPoints / static_cast<std::uint64_t>(width)) {
        context.fail("bad header: WIDTH x HEIGHT is more than vdbseg's limit of 2^32 - 1 points");
    }
    if (points < 0) points = width * height;
    if (points != width * height) {
        context.fail("count mismatch: POINTS " + std::to_string(points) + " is not WIDTH " +
                     std::to_string(width) + " x HEIGHT " + std::to_string(height));
    }
    header.points = static_cast<std::uint64_t>(points);

    for (std::size_t i = 0; i < names.size(); ++i) {
        const std::string_view type = types[i];
        const long long size = sizes[i];
        PcdField field{names[i], ScalarType::Float32, static_cast<std::size_t>(counts[i])};
        if (counts[i] < 1 || counts[i] > kMaxFieldCount) {
            context.fail("bad header: field '" + names[i] + "' has COUNT " + std::to_string(counts[i]));
        }
        if (type == "F" && size == 4) field.type = ScalarType::Float32;
        else if (type == "F" && size == 8) field.type = ScalarType::Float64;
        else if (type == "I" && size == 1) field.type = ScalarType::Int8;
        else if (type == "I" && size == 2) field.type = ScalarType::Int16;
        else if (type == "I" && size == 4) field.type = ScalarType::Int32;
        else if (type == "I" && size == 8) field.type = ScalarType::Int64;
        else if (type == "U" && size == 1) field.type = ScalarType::UInt8;
        else if (type == "U" && size == 2) field.type = ScalarType::UInt16;
        else if (type == "U" && size == 4) field.type = ScalarType::UInt32;
        else if (type == "U" && size == 8) field.type = ScalarType::UInt64;
        else {
            context.fail("bad header: field '" + names[i] + "' has TYPE " + quoteToken(type) +
                         " with SIZE " + std::to_string(size));
        }
        header.fields.push_back(std::move(field));
    }
    if (header.rowBytes() > kMaxRowBytes) {
        context.fail("bad header: a point record of " + std::to_string(header.rowBytes()) + " bytes");
    }
    header.dataOffset = context.bytes.size() - lines.rest().size();
    header.lineCount = lines.lineNumber();
    return header;
}

std::vector<SourceProperty> sourceProperties(const PcdHeader& header)
{
    std::vector<SourceProperty> properties;
    for (const PcdField& field : header.fields) {
        std::string ignored;
        if (field.name == "_") ignored = "padding";
        else if (field.count > 1) ignored = std::to_string(field.count) + " values per point";
        properties.push_back({field.name, field.type, ignored});
    }
    return properties;
}

void readBinary(const ReadContext& context, const PcdHeader& header, PointColumns& columns)
{
    const std::size_t rowBytes = header.rowBytes();
    const std::size_t available = context.bytes.size() - header.dataOffset;
    context.requireRowsFit(header.points, rowBytes, available, "point");
    const auto count = static_cast<std::size_t>(header.points);
    columns.allocate(count);
    const auto* data = reinterpret_cast<const unsigned char*>(context.bytes.data()) + header.dataOffset;
    std::vector<std::size_t> offsets;
    std::size_t offset = 0;
    for (const PcdField& field : header.fields) {
        offsets.push_back(offset);
        offset += scalarSize(field.type) * field.count;
    }
    columns.setFromRecords(data, count, rowBytes, offsets, false);
    if (available - count * rowBytes >= std::max<std::size_t>(rowBytes, 1)) {
        context.fail("count mismatch: " + std::to_string(available - count * rowBytes) +
                     " bytes follow the " + std::to_string(count) + " points the header declares");
    }
}

void readCompressed(const ReadContext& context, const PcdHeader& header, PointColumns& columns)
{
    const std::size_t available = context.bytes.size() - header.dataOffset;
    const auto* data = reinterpret_cast<const unsigned char*>(context.bytes.data()) + header.dataOffset;
    if (available < 8) context.fail("truncated data: no binary_compressed sizes after the header");
    const std::uint64_t compressedSize = loadUInt32(data, false);
    const std::uint64_t uncompressedSize = loadUInt32(data + 4, false);
    const std::uint64_t expected = header.points * header.rowBytes();
    if (compressedSize > available - 8) {
        context.fail("truncated data: the compressed block has " + std::to_string(compressedSize) +
                     " bytes, " + std::to_string(available - 8) + " follow");
    }
    // Bytes after the block are a wrong size field or another file glued on
    // (a few bytes of padding are tolerated, as for binary data).
    constexpr std::uint64_t kMostPadding = 8;
    if (available - 8 - compressedSize >= kMostPadding) {
        context.fail("count mismatch: " + std::to_string(available - 8 - compressedSize) +
                     " bytes follow the compressed block");
    }
    if (uncompressedSize != expected) {
        context.fail("count mismatch: the compressed block unpacks to " + std::to_string(uncompressedSize) +
                     " bytes, the header's " + std::to_string(header.points) + " points need " +
                     std::to_string(expected));
    }
    // An LZF back-reference of 3 bytes yields at most 264: a larger ratio
    // is a corrupt size, caught before allocating for it.
    constexpr std::uint64_t kMaxLzfRatio = 88;
    if (uncompressedSize > compressedSize * kMaxLzfRatio) {
        context.fail("corrupt binary_compressed data: " + std::to_string(compressedSize) +
                     " bytes cannot unpack to " + std::to_string(uncompressedSize));
    }
    std::vector<unsigned char> unpacked(static_cast<std::size_t>(uncompressedSize));
    if (!lzfDecompress(data + 8, static_cast<std::size_t>(compressedSize), unpacked.data(), unpacked.size())) {
        context.fail("corrupt binary_compressed data (LZF stream does not decode)");
    }

    // Unpacked, the data is column-major: every point's value of the first
    // field, then of the second...
    const auto count = static_cast<std::size_t>(header.points);
    columns.allocate(count);
    std::size_t fieldStart = 0;
    for (std::size_t f = 0; f < header.fields.size(); ++f) {
        const std::size_t stride = scalarSize(header.fields[f].type) * header.fields[f].count;
        for (std::size_t row = 0; row < count; ++row) {
            context.progress(row, count);
            columns.setFromBinary(f, row, unpacked.data() + fieldStart + row * stride, false);
        }
        fieldStart += count * stride;
    }
}

void readAscii(const ReadContext& context, const PcdHeader& header, PointColumns& columns)
{
    std::size_t valuesPerRow = 0;
    for (const PcdField& field : header.fields) valuesPerRow += field.count;
    const std::string_view data = context.bytes.substr(header.dataOffset);
    const std::size_t capacity = ReadContext::textRowCapacity(header.points, valuesPerRow, data.size());
    columns.allocate(capacity);
    const auto count = static_cast<std::size_t>(header.points);

    LineReader lines(data, header.lineCount);
    std::string_view line;
    for (std::size_t row = 0; row < count; ++row) {
        context.progress(row, count);
        do {
            if (row == capacity || !lines.next(line)) {
                context.fail("truncated data: the file ends after " + std::to_string(row) + " of " +
                             std::to_string(count) + " points");
            }
        } while (FieldReader(line, false).next().empty());
        const auto lineError = [&](const std::string& what) {
            context.fail("line " + std::to_string(lines.lineNumber()) + ": point " +
                         std::to_string(row) + " " + what);
        };
        FieldReader values(line, false);
        const std::size_t found = values.countRemaining();
        if (found != valuesPerRow) {
            lineError("has " + std::to_string(found) + " values, expected " +
                      std::to_string(valuesPerRow) + " (count mismatch)");
        }
        for (std::size_t f = 0; f < header.fields.size(); ++f) {
            const std::string_view token = values.next();
            for (std::size_t extra = 1; extra < header.fields[f].count; ++extra) values.next();
            if (!columns.setFromText(f, row, token)) {
                lineError("has " + quoteToken(token) + ", not a " + scalarTypeName(columns.type(f)) + " value");
            }
        }
    }
    refuseDataAfterRows(context, lines, count, "points");
}

} // namespace

PointCloud readPcd(const ReadContext& context)
{
    const PcdHeader header = parseHeader(context);
    static const char* const kEncodings[] = {"ascii", "binary", "binary_compressed"};
    context.info.encoding = kEncodings[static_cast<int>(header.data)];
    PointColumns columns(sourceProperties(header), context, "point");
    switch (header.data) {
    case PcdData::Ascii: readAscii(context, header, columns); break;
    case PcdData::Binary: readBinary(context, header, columns); break;
    case PcdData::BinaryCompressed: readCompressed(context, header, columns); break;
    }
    return columns.finish(static_cast<std::size_t>(header.points));
}

} // namespace vdbseg::io
