// PLY: a text header of elements and their typed properties, then the
// elements' rows in order, as text lines or packed binary records.
#include "ReaderSupport.h"

#include <optional>

namespace vdbseg::io {

namespace {

enum class PlyEncoding { Ascii, BinaryLittleEndian, BinaryBigEndian };

struct PlyProperty
{
    std::string name;
    ScalarType type = ScalarType::Float32; ///< the item type of a list
    bool list = false;
    ScalarType countType = ScalarType::UInt8;
};

struct PlyElement
{
    std::string name;
    std::uint64_t count = 0;
    std::vector<PlyProperty> properties;

    bool hasList() const
    {
        for (const PlyProperty& property : properties) {
            if (property.list) return true;
        }
        return false;
    }
    /// Bytes of one binary row, counting each list as its empty form.
    std::uint64_t minBinaryRowBytes() const
    {
        std::uint64_t bytes = 0;
        for (const PlyProperty& property : properties) {
            bytes += scalarSize(property.list ? property.countType : property.type);
        }
        return bytes;
    }
};

struct PlyHeader
{
    PlyEncoding encoding = PlyEncoding::Ascii;
    std::vector<PlyElement> elements;
    std::size_t vertexElement = 0;
    std::size_t dataOffset = 0; ///< first byte after the end_header line
    std::size_t lineCount = 0;  ///< lines of the header, for ASCII line numbers
};

std::optional<ScalarType> plyScalarType(std::string_view name)
{
    static const std::pair<const char*, ScalarType> kNames[] = {
        {"char", ScalarType::Int8},      {"int8", ScalarType::Int8},
        {"uchar", ScalarType::UInt8},    {"uint8", ScalarType::UInt8},
        {"short", ScalarType::Int16},    {"int16", ScalarType::Int16},
        {"ushort", ScalarType::UInt16},  {"uint16", ScalarType::UInt16},
        {"int", ScalarType::Int32},      {"int32", ScalarType::Int32},
        {"uint", ScalarType::UInt32},    {"uint32", ScalarType::UInt32},
        {"float", ScalarType::Float32},  {"float32", ScalarType::Float32},
        {"double", ScalarType::Float64}, {"float64", ScalarType::Float64},
    };
    for (const auto& [text, type] : kNames) {
        if (name == text) return type;
    }
    return std::nullopt;
}

PlyHeader parseHeader(const ReadContext& context)
{
    LineReader lines(context.bytes);
    std::string_view line;
    if (!lines.next(line) || FieldReader(line, false).next() != "ply") {
        context.fail("bad header: the file does not start with a 'ply' line");
    }
    const auto headerError = [&](const std::string& what) {
        context.fail("bad header: line " + std::to_string(lines.lineNumber()) + ": " + what);
    };

    PlyHeader header;
    bool formatSeen = false, endSeen = false;
    while (!endSeen && lines.next(line)) {
        FieldReader fields(line, false);
        const std::string_view keyword = fields.next();
        if (keyword.empty() || keyword == "comment" || keyword == "obj_info") continue;
        if (keyword == "end_header") {
            endSeen = true;
        } else if (keyword == "format") {
            const std::string_view encoding = fields.next(), version = fields.next();
            if (formatSeen) headerError("a second format line");
            formatSeen = true;
            if (encoding == "ascii") header.encoding = PlyEncoding::Ascii;
            else if (encoding == "binary_little_endian") header.encoding = PlyEncoding::BinaryLittleEndian;
            else if (encoding == "binary_big_endian") header.encoding = PlyEncoding::BinaryBigEndian;
            else headerError("unknown format " + quoteToken(encoding));
            if (version != "1.0") headerError("unsupported PLY version " + quoteToken(version));
        } else if (keyword == "element") {
            PlyElement element;
            element.name = std::string(fields.next());
            const std::string_view count = fields.next();
            long long parsed = -1;
            if (element.name.empty() || !parseInteger(count, parsed) || parsed < 0) {
                headerError("expected 'element <name> <count>'");
            }
            element.count = static_cast<std::uint64_t>(parsed);
            for (const PlyElement& other : header.elements) {
                if (other.name == element.name) headerError("element '" + element.name + "' appears twice");
            }
            header.elements.push_back(std::move(element));
        } else if (keyword == "property") {
            if (header.elements.empty()) headerError("a property before any element");
            PlyProperty property;
            std::string_view type = fields.next();
            if (type == "list") {
                property.list = true;
                const auto countType = plyScalarType(fields.next());
                if (!countType || !isIntegerType(*countType)) {
                    headerError("a list count type must be an integer type");
                }
                property.countType = *countType;
                type = fields.next();
            }
            const auto scalarType = plyScalarType(type);
            if (!scalarType) headerError("unknown property type " + quoteToken(type));
            property.type = *scalarType;
            property.name = std::string(fields.next());
            if (property.name.empty()) headerError("a property without a name");
            header.elements.back().properties.push_back(std::move(property));
        } else {
            headerError("unknown keyword " + quoteToken(keyword));
        }
        if (!fields.next().empty() && keyword != "end_header") {
            headerError("unexpected text after " + quoteToken(keyword));
        }
    }
    if (!endSeen) context.fail("bad header: no end_header line");
    if (!formatSeen) context.fail("bad header: no format line");

    std::size_t vertexCount = 0;
    for (std::size_t i = 0; i < header.elements.size(); ++i) {
        if (header.elements[i].name == "vertex") {
            header.vertexElement = i;
            ++vertexCount;
        }
    }
    if (vertexCount == 0) context.fail("bad header: no vertex element");
    if (header.elements[header.vertexElement].count > kMaxPoints) {
        context.fail("bad header: " + std::to_string(header.elements[header.vertexElement].count) +
                     " vertices is more than vdbseg's limit of 2^32 - 1 points");
    }
    header.dataOffset = context.bytes.size() - lines.rest().size();
    header.lineCount = lines.lineNumber();
    return header;
}

std::vector<SourceProperty> sourceProperties(const PlyElement& vertex)
{
    std::vector<SourceProperty> properties;
    for (const PlyProperty& property : vertex.properties) {
        properties.push_back({property.name, property.type, property.list ? "list" : ""});
    }
    return properties;
}

std::string rowsName(const PlyElement& element)
{
    return element.name == "vertex" ? "vertices" : "'" + element.name + "' rows";
}

// ---------------------------------------------------------------------------
// Binary

class BinaryReader
{
public:
    BinaryReader(const ReadContext& context, const PlyHeader& header)
        : mContext(context),
          mData(reinterpret_cast<const unsigned char*>(context.bytes.data())),
          mSize(context.bytes.size()),
          mPos(header.dataOffset),
          mBigEndian(header.encoding == PlyEncoding::BinaryBigEndian)
    {
    }

    void skip(const PlyElement& element)
    {
        mContext.requireRowsFit(element.count, element.minBinaryRowBytes(), mSize - mPos, "'" + element.name + "'");
        if (!element.hasList()) {
            mPos += static_cast<std::size_t>(element.count * element.minBinaryRowBytes());
            return;
        }
        for (std::uint64_t row = 0; row < element.count; ++row) {
            mContext.progress(row, element.count);
            for (const PlyProperty& property : element.properties) stepOver(property, element, row);
        }
    }

    PointCloud readVertices(const PlyElement& vertex, bool isLast)
    {
        PointColumns columns(sourceProperties(vertex), mContext, "vertex");
        const std::uint64_t rowBytes = vertex.minBinaryRowBytes();
        mContext.requireRowsFit(vertex.count, rowBytes, mSize - mPos, "vertex");
        const auto count = static_cast<std::size_t>(vertex.count);
        columns.allocate(count);

        if (!vertex.hasList()) {
            std::vector<std::size_t> offsets;
            std::size_t offset = 0;
            for (const PlyProperty& property : vertex.properties) {
                offsets.push_back(offset);
                offset += scalarSize(property.type);
            }
            columns.setFromRecords(mData + mPos, count, rowBytes, offsets, mBigEndian);
            mPos += count * rowBytes;
        } else {
            for (std::size_t row = 0; row < count; ++row) {
                mContext.progress(row, count);
                for (std::size_t p = 0; p < vertex.properties.size(); ++p) {
                    const PlyProperty& property = vertex.properties[p];
                    const std::size_t at = mPos;
                    stepOver(property, vertex, row);
                    if (!property.list) columns.setFromBinary(p, row, mData + at, mBigEndian);
                }
            }
        }
        if (isLast && mSize - mPos >= std::max<std::uint64_t>(rowBytes, 1)) {
            mContext.fail("count mismatch: " + std::to_string(mSize - mPos) +
                          " bytes follow the " + std::to_string(vertex.count) +
                          " vertices the header declares");
        }
        return columns.finish(count);
    }

private:
    void require(std::size_t bytes, const PlyElement& element, std::uint64_t row)
    {
        if (mSize - mPos < bytes) {
            mContext.fail("truncated data: the file ends inside row " + std::to_string(row) +
                          " of the " + rowsName(element) + " (" + std::to_string(element.count) +
                          " declared)");
        }
    }

    /// Moves past one value (a list with its items) of row @a row.
    void stepOver(const PlyProperty& property, const PlyElement& element, std::uint64_t row)
    {
        if (!property.list) {
            require(scalarSize(property.type), element, row);
            mPos += scalarSize(property.type);
            return;
        }
        require(scalarSize(property.countType), element, row);
        const double items = decodeScalar(mData + mPos, property.countType, mBigEndian);
        mPos += scalarSize(property.countType);
        if (items < 0) {
            mContext.fail("row " + std::to_string(row) + " of the " + rowsName(element) +
                          ": negative list length in '" + property.name + "'");
        }
        // items < 2^32 (count types are at most 32 bits): no overflow below.
        require(static_cast<std::size_t>(items) * scalarSize(property.type), element, row);
        mPos += static_cast<std::size_t>(items) * scalarSize(property.type);
    }

    const ReadContext& mContext;
    const unsigned char* mData;
    std::size_t mSize;
    std::size_t mPos;
    bool mBigEndian;
};

// ---------------------------------------------------------------------------
// ASCII: one row per line (blank lines are skipped).

class AsciiReader
{
public:
    AsciiReader(const ReadContext& context, const PlyHeader& header)
        : mContext(context), mLines(context.bytes.substr(header.dataOffset), header.lineCount),
          mAvailable(context.bytes.size() - header.dataOffset)
    {
    }

    void skip(const PlyElement& element)
    {
        // Rows are only stepped over; each takes a line, so the loop ends
        // with the text whatever the count says.
        if (element.properties.empty()) return;
        std::string_view line;
        for (std::uint64_t row = 0; row < element.count; ++row) {
            mContext.progress(row, element.count);
            nextRow(line, element, row, element.count);
        }
    }

    PointCloud readVertices(const PlyElement& vertex, bool isLast)
    {
        PointColumns columns(sourceProperties(vertex), mContext, "vertex");
        const std::size_t capacity = ReadContext::textRowCapacity(vertex.count, vertex.properties.size(), mAvailable);
        columns.allocate(capacity);
        const auto count = static_cast<std::size_t>(vertex.count);

        std::string_view line;
        for (std::size_t row = 0; row < count; ++row) {
            mContext.progress(row, count);
            nextRow(line, vertex, row, capacity);
            FieldReader fields(line, false);
            for (std::size_t p = 0; p < vertex.properties.size(); ++p) {
                const PlyProperty& property = vertex.properties[p];
                const std::string_view token = fields.next();
                if (token.empty()) lineError(row, "has fewer values than the header's properties");
                if (property.list) {
                    double items = 0;
                    if (!parseScalar(token, property.countType, items)) {
                        lineError(row, "bad list length " + quoteToken(token));
                    }
                    for (double i = 0; i < items; ++i) {
                        if (fields.next().empty()) lineError(row, "list '" + property.name + "' is shorter than its length");
                    }
                    continue;
                }
                if (!columns.setFromText(p, row, token)) {
                    lineError(row, "has " + quoteToken(token) + ", not a " +
                                       scalarTypeName(property.type) + " value");
                }
            }
            if (!fields.next().empty()) {
                lineError(row, "has more values than the header's properties (count mismatch)");
            }
        }
        if (isLast) refuseDataAfterRows(mContext, mLines, vertex.count, "vertices");
        return columns.finish(count);
    }

private:
    /// The next non-blank line, as row @a row of @a element; the text ends
    /// before row @a capacity (see textRowCapacity()).
    void nextRow(std::string_view& line, const PlyElement& element, std::uint64_t row, std::uint64_t capacity)
    {
        do {
            if (row == capacity || !mLines.next(line)) {
                mContext.fail("truncated data: the file ends after " + std::to_string(row) + " of " +
                              std::to_string(element.count) + " " + rowsName(element));
            }
        } while (FieldReader(line, false).next().empty());
    }

    [[noreturn]] void lineError(std::size_t row, const std::string& what) const
    {
        mContext.fail("line " + std::to_string(mLines.lineNumber()) + ": vertex " +
                      std::to_string(row) + " " + what);
    }

    const ReadContext& mContext;
    LineReader mLines;
    std::size_t mAvailable;
};

template <typename Reader>
PointCloud readElements(const ReadContext& context, const PlyHeader& header)
{
    Reader reader(context, header);
    for (std::size_t i = 0; i < header.vertexElement; ++i) reader.skip(header.elements[i]);
    const bool isLast = header.vertexElement + 1 == header.elements.size();
    return reader.readVertices(header.elements[header.vertexElement], isLast);
}

} // namespace

PointCloud readPly(const ReadContext& context)
{
    const PlyHeader header = parseHeader(context);
    static const char* const kEncodings[] = {"ascii", "binary_little_endian", "binary_big_endian"};
    context.info.encoding = kEncodings[static_cast<int>(header.encoding)];
    for (std::size_t i = 0; i < header.elements.size(); ++i) {
        if (i != header.vertexElement) {
            const std::uint64_t rows = header.elements[i].count;
            context.note("element '" + header.elements[i].name + "' (" + std::to_string(rows) +
                         (rows == 1 ? " row" : " rows") + ") ignored");
        }
    }
    if (header.encoding == PlyEncoding::Ascii) return readElements<AsciiReader>(context, header);
    return readElements<BinaryReader>(context, header);
}

} // namespace vdbseg::io
