/// @file ReaderSupport.h
/// @brief Internal to the point-cloud readers: the file being read, binary
///        scalars, text fields, and the mapping of file properties onto a
///        PointCloud. Not installed.
#pragma once

#include <vdbseg/Error.h>
#include <vdbseg/ReadPointCloud.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace vdbseg::io {

/// @brief Largest point count a file may declare: point indices are uint32
///        everywhere in vdbseg (NeighborIndex).
constexpr std::uint64_t kMaxPoints = 0xFFFFFFFFull;

/// @brief The file being read and where the reader reports.
struct ReadContext
{
    std::string source;        ///< the file name every message starts with
    std::string_view bytes;    ///< the whole file
    const ReadOptions& options;
    PointCloudFileInfo& info;
    Interrupter* interrupter;

    /// @brief Throws InputError("<source>: <what>").
    [[noreturn]] void fail(const std::string& what) const;
    /// @brief Checks for cancellation every 64 Ki rows.
    void progress(std::size_t row, std::size_t rowCount) const
    {
        if ((row & 0xFFFF) == 0) {
            checkInterrupt(interrupter,
                           rowCount ? static_cast<int>(100.0 * double(row) / double(rowCount)) : -1);
        }
    }
    /// @brief Fails unless @a count rows of at least @a minRowBytes each fit
    ///        in @a availableBytes; call it before allocating for @a count.
    /// @param what  e.g. "vertex", used as "header declares 10 vertex rows..."
    void requireRowsFit(std::uint64_t count, std::uint64_t minRowBytes,
                        std::uint64_t availableBytes, const std::string& what) const;
    /// @brief How many rows of @a valuesPerRow text values can fit in
    ///        @a availableBytes, at most @a count: a row takes at least two
    ///        bytes a value (a digit and a separator; the last row may lack
    ///        its newline). Allocating that many, a reader runs out of text
    ///        before it runs out of room, and reports exactly where.
    static std::size_t textRowCapacity(std::uint64_t count, std::size_t valuesPerRow,
                                       std::size_t availableBytes)
    {
        if (valuesPerRow == 0) return 0;
        const std::uint64_t fit = (std::uint64_t(availableBytes) + 1) / (2 * std::uint64_t(valuesPerRow));
        return static_cast<std::size_t>(std::min<std::uint64_t>(count, fit));
    }
    /// @brief Adds a line to info.notes.
    void note(std::string text) const { info.notes.push_back(std::move(text)); }
};

// ---------------------------------------------------------------------------
// Binary scalars

/// @brief The numeric types of PLY and PCD.
enum class ScalarType : std::uint8_t {
    Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Float32, Float64
};

/// @brief Size in bytes of one value of @a type.
std::size_t scalarSize(ScalarType type);
/// @brief "int8" ... "float64".
const char* scalarTypeName(ScalarType type);
/// @brief True for the integer types.
bool isIntegerType(ScalarType type);

namespace detail {
template <typename Unsigned>
inline Unsigned loadUnsigned(const unsigned char* p, bool bigEndian)
{
    Unsigned bits;
    std::memcpy(&bits, p, sizeof(bits));
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    const bool swap = !bigEndian;
#else
    const bool swap = bigEndian;
#endif
    if (swap) {
        if constexpr (sizeof(Unsigned) == 2) bits = __builtin_bswap16(bits);
        if constexpr (sizeof(Unsigned) == 4) bits = __builtin_bswap32(bits);
        if constexpr (sizeof(Unsigned) == 8) bits = __builtin_bswap64(bits);
    }
    return bits;
}

template <typename T, typename Unsigned>
inline T load(const unsigned char* p, bool bigEndian)
{
    const Unsigned bits = loadUnsigned<Unsigned>(p, bigEndian);
    T value;
    std::memcpy(&value, &bits, sizeof(value));
    return value;
}
} // namespace detail

/// @brief The 4 bytes at @a p as an unsigned integer (packed PCD colours).
inline std::uint32_t loadUInt32(const unsigned char* p, bool bigEndian)
{
    return detail::loadUnsigned<std::uint32_t>(p, bigEndian);
}

/// @brief The value of @a type stored at @a p, exact for every type except
///        64-bit integers beyond 2^53.
inline double decodeScalar(const unsigned char* p, ScalarType type, bool bigEndian)
{
    using namespace detail;
    switch (type) {
    case ScalarType::Int8: return static_cast<double>(static_cast<std::int8_t>(*p));
    case ScalarType::UInt8: return static_cast<double>(*p);
    case ScalarType::Int16: return load<std::int16_t, std::uint16_t>(p, bigEndian);
    case ScalarType::UInt16: return load<std::uint16_t, std::uint16_t>(p, bigEndian);
    case ScalarType::Int32: return load<std::int32_t, std::uint32_t>(p, bigEndian);
    case ScalarType::UInt32: return load<std::uint32_t, std::uint32_t>(p, bigEndian);
    case ScalarType::Int64: return static_cast<double>(load<std::int64_t, std::uint64_t>(p, bigEndian));
    case ScalarType::UInt64: return static_cast<double>(load<std::uint64_t, std::uint64_t>(p, bigEndian));
    case ScalarType::Float32: return load<float, std::uint32_t>(p, bigEndian);
    case ScalarType::Float64: return load<double, std::uint64_t>(p, bigEndian);
    }
    return 0.0;
}

// ---------------------------------------------------------------------------
// Text

/// @brief Splits text into lines ending in "\n" or "\r\n" (the last one may
///        lack it) and counts them, for messages.
class LineReader
{
public:
    explicit LineReader(std::string_view text, std::size_t linesBefore = 0)
        : mPos(text.data()), mEnd(text.data() + text.size()), mLineNumber(linesBefore)
    {
    }

    /// @brief The next line without its end; false at the end of the text.
    bool next(std::string_view& line)
    {
        if (mPos == mEnd) return false;
        const void* newline = std::memchr(mPos, '\n', static_cast<std::size_t>(mEnd - mPos));
        const char* lineEnd = newline ? static_cast<const char*>(newline) : mEnd;
        line = std::string_view(mPos, static_cast<std::size_t>(lineEnd - mPos));
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        mPos = newline ? lineEnd + 1 : mEnd;
        ++mLineNumber;
        return true;
    }
    /// @brief The 1-based number of the line next() returned last.
    std::size_t lineNumber() const { return mLineNumber; }
    /// @brief Everything after the line next() returned last.
    std::string_view rest() const { return std::string_view(mPos, static_cast<std::size_t>(mEnd - mPos)); }

private:
    const char* mPos;
    const char* mEnd;
    std::size_t mLineNumber;
};

/// @brief @a line without what follows a '#'.
inline std::string_view stripComment(std::string_view line)
{
    const std::size_t hash = line.find('#');
    return hash == std::string_view::npos ? line : line.substr(0, hash);
}

/// @brief Number of '\n' in @a text: with one more, a bound on its line count.
std::size_t countNewlines(std::string_view text);

/// @brief Parses a whole token as a number; false when it is not one (or
///        has trailing characters). A leading '+' is accepted. Floats out of
///        the float range become 0 or +-inf, as a C library would give.
bool parseFloat(std::string_view token, float& value);
bool parseDouble(std::string_view token, double& value);
bool parseInteger(std::string_view token, long long& value);
/// @brief Parses a token as a value of @a type (integers range-checked).
bool parseScalar(std::string_view token, ScalarType type, double& value);

/// @brief Hands out the fields of one line: separated by blanks, and also by
///        commas when asked.
class FieldReader
{
public:
    FieldReader(std::string_view line, bool commaSeparated)
        : mPos(line.data()), mEnd(line.data() + line.size()), mCommas(commaSeparated)
    {
    }

    /// @brief The next field, or an empty view when the line has no more.
    std::string_view next()
    {
        while (mPos != mEnd && isSeparator(*mPos)) ++mPos;
        const char* begin = mPos;
        while (mPos != mEnd && !isSeparator(*mPos)) ++mPos;
        return std::string_view(begin, static_cast<std::size_t>(mPos - begin));
    }
    /// @brief Number of fields left (consumes none).
    std::size_t countRemaining() const
    {
        FieldReader copy = *this;
        std::size_t count = 0;
        while (!copy.next().empty()) ++count;
        return count;
    }

private:
    bool isSeparator(char c) const
    {
        return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f' || (mCommas && c == ',');
    }
    const char* mPos;
    const char* mEnd;
    bool mCommas;
};

/// @brief Advances @a lines to the next line with a field besides a '#'
///        comment and sets @a content to it, comment stripped; false at the
///        end of the text.
inline bool nextContentLine(LineReader& lines, std::string_view& content, bool commaSeparated)
{
    std::string_view line;
    while (lines.next(line)) {
        content = stripComment(line);
        if (!FieldReader(content, commaSeparated).next().empty()) return true;
    }
    return false;
}

/// @brief Fails with a count mismatch at the first line left in @a lines
///        that holds a field: the text declared @a count @a rows ("points",
///        "vertices") and they have all been read.
void refuseDataAfterRows(const ReadContext& context, LineReader& lines, std::uint64_t count,
                         const char* rows);

/// @brief Why a text file whose lines end in a lone '\r' is refused (its
///        lines split at '\n' would run together).
inline constexpr std::string_view kLoneCarriageReturns =
    "lines end in a lone carriage return (\\r, classic Mac OS); convert them to \\n";

/// @brief Shortens @a token for a message ("'1.2.3'" or "'abcdefgh...'").
std::string quoteToken(std::string_view token);

// ---------------------------------------------------------------------------
// Mapping file properties onto a PointCloud

/// @brief One per-point property of a file, in file order.
struct SourceProperty
{
    std::string name;
    ScalarType type = ScalarType::Float32;
    /// Not stored; the reason is reported in PointCloudFileInfo (a PLY list,
    /// PCD padding, a PCD field of several values...). Readers still step
    /// over its values.
    std::string ignoredBecause;
};

/// @brief True for the names PointColumns takes as colour channels (red,
///        r, diffuse_red...; any case).
bool isColorChannelName(std::string_view name);
/// @brief A colour channel in 0..255 from a value of @a type: 8-bit values
///        as they are, 16-bit ones scaled from 0..65535, floating-point ones
///        from 0..1, other integers clamped.
std::uint8_t colorChannel(double value, ScalarType type);
/// @brief True for the names PointColumns takes as a position, normal or
///        colour component (any case), or as a packed colour (rgb, rgba).
bool isGeometryPropertyName(std::string_view name);
/// @brief True for "label" in any case.
bool isLabelName(std::string_view name);

/// @brief Where the values of a property go.
enum class Role : std::uint8_t {
    Position,    ///< x y z
    Normal,      ///< nx ny nz, normal_x normal_y normal_z
    Color,       ///< red green blue, diffuse_*, r g b
    PackedColor, ///< PCD rgb / rgba: 0x00RRGGBB in 4 bytes; use setPackedColor()
    Label,       ///< `label`: int32, integral values required
    Int,         ///< an integer type that always fits int32
    WideInt,     ///< uint32 / int64 / uint64: int32 when every value fits, else float
    Float,       ///< float32 / float64
    Ignored
};

/// @brief Holds the values of a file's per-point properties while a reader
///        fills them row by row, then moves them into a PointCloud.
class PointColumns
{
public:
    /// @brief Assigns a role to every property and lists them in
    ///        context.info.properties.
    /// @param rowName  what a row is called in messages ("vertex", "point")
    /// @throw InputError when x, y or z is missing or a name repeats
    PointColumns(const std::vector<SourceProperty>& properties, const ReadContext& context,
                 std::string rowName);

    /// @brief Makes room for @a rows rows; call only with a count checked
    ///        against the file size (or bounded by its line count).
    void allocate(std::size_t rows);
    Role role(std::size_t property) const { return mColumns[property].role; }
    ScalarType type(std::size_t property) const { return mColumns[property].type; }

    /// @brief Stores @a value as property @a property of row @a row.
    void set(std::size_t property, std::size_t row, double value)
    {
        Column& column = mColumns[property];
        switch (column.role) {
        case Role::Position: mPositions[row][column.component] = static_cast<float>(value); break;
        case Role::Normal: mNormals[row][column.component] = static_cast<float>(value); break;
        case Role::Color:
            mColors[row][static_cast<std::size_t>(column.component)] = colorChannel(value, column.type);
            break;
        case Role::Label: column.ints[row] = labelValue(value, row); break;
        case Role::Int: column.ints[row] = static_cast<std::int32_t>(value); break;
        case Role::WideInt: column.wide[row] = value; break;
        case Role::Float: column.floats[row] = static_cast<float>(value); break;
        case Role::PackedColor: // readers call setPackedColor() for these
        case Role::Ignored: break;
        }
    }
    /// @brief Stores the binary value at @a at as property @a property of
    ///        row @a row (nothing for an ignored property).
    void setFromBinary(std::size_t property, std::size_t row, const unsigned char* at, bool bigEndian)
    {
        switch (mColumns[property].role) {
        case Role::Ignored: break;
        case Role::PackedColor: setPackedColor(row, loadUInt32(at, bigEndian)); break;
        default: set(property, row, decodeScalar(at, mColumns[property].type, bigEndian)); break;
        }
    }
    /// @brief Stores @a rows fixed-size binary records: property p of row r
    ///        is at @a data + r * @a recordBytes + @a offsets[p]. The caller
    ///        checked that they lie inside the file.
    void setFromRecords(const unsigned char* data, std::size_t rows, std::size_t recordBytes,
                        const std::vector<std::size_t>& offsets, bool bigEndian);
    /// @brief Parses @a token as property @a property of row @a row.
    /// @return false when it is not a value of the property's type
    bool setFromText(std::size_t property, std::size_t row, std::string_view token);
    /// @brief Stores a packed 0xAARRGGBB colour as the colour of row @a row.
    void setPackedColor(std::size_t row, std::uint32_t bits)
    {
        mColors[row] = {static_cast<std::uint8_t>(bits >> 16), static_cast<std::uint8_t>(bits >> 8),
                        static_cast<std::uint8_t>(bits)};
    }

    /// @brief The first @a rows rows as a PointCloud (not yet validated).
    PointCloud finish(std::size_t rows);

private:
    template <bool BigEndian>
    void setFromRecords(const unsigned char* data, std::size_t rows, std::size_t recordBytes,
                        const std::vector<std::size_t>& offsets);

    struct Column
    {
        std::string name;
        ScalarType type = ScalarType::Float32;
        Role role = Role::Ignored;
        int component = 0; ///< 0..2 for positions, normals and colours
        std::vector<float> floats;
        std::vector<std::int32_t> ints;
        std::vector<double> wide;
    };

    std::int32_t labelValue(double value, std::size_t row) const;

    const ReadContext& mContext;
    std::string mRowName;
    std::vector<Column> mColumns;
    std::size_t mInfoBegin; ///< index of this element's first entry in info.properties
    bool mHasNormals = false;
    bool mHasColors = false;
    std::vector<Eigen::Vector3f> mPositions;
    std::vector<Eigen::Vector3f> mNormals;
    std::vector<std::array<std::uint8_t, 3>> mColors;
};

// ---------------------------------------------------------------------------
// The readers, one per format (each in its own source file)

PointCloud readPly(const ReadContext& context);
PointCloud readOff(const ReadContext& context);
PointCloud readObj(const ReadContext& context);
PointCloud readXyz(const ReadContext& context);
PointCloud readPcd(const ReadContext& context);

/// @brief Decompresses the LZF stream @a in into exactly @a outSize bytes.
/// @return false when the stream is malformed or does not produce exactly
///         @a outSize bytes
bool lzfDecompress(const unsigned char* in, std::size_t inSize, unsigned char* out,
                   std::size_t outSize);

} // namespace vdbseg::io
