#include "ReaderSupport.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <set>

namespace vdbseg::io {

void ReadContext::fail(const std::string& what) const { throw InputError(source + ": " + what); }

void ReadContext::requireRowsFit(std::uint64_t count, std::uint64_t minRowBytes,
                                 std::uint64_t availableBytes, const std::string& what) const
{
    if (minRowBytes == 0 || count <= availableBytes / minRowBytes) return;
    fail("truncated data or bad count: the header declares " + std::to_string(count) + " " + what +
         " rows of at least " + std::to_string(minRowBytes) + " bytes, but only " +
         std::to_string(availableBytes) + " bytes follow");
}

// ---------------------------------------------------------------------------

std::size_t scalarSize(ScalarType type)
{
    switch (type) {
    case ScalarType::Int8:
    case ScalarType::UInt8: return 1;
    case ScalarType::Int16:
    case ScalarType::UInt16: return 2;
    case ScalarType::Int32:
    case ScalarType::UInt32:
    case ScalarType::Float32: return 4;
    case ScalarType::Int64:
    case ScalarType::UInt64:
    case ScalarType::Float64: return 8;
    }
    return 0;
}

const char* scalarTypeName(ScalarType type)
{
    switch (type) {
    case ScalarType::Int8: return "int8";
    case ScalarType::UInt8: return "uint8";
    case ScalarType::Int16: return "int16";
    case ScalarType::UInt16: return "uint16";
    case ScalarType::Int32: return "int32";
    case ScalarType::UInt32: return "uint32";
    case ScalarType::Int64: return "int64";
    case ScalarType::UInt64: return "uint64";
    case ScalarType::Float32: return "float32";
    case ScalarType::Float64: return "float64";
    }
    return "?";
}

bool isIntegerType(ScalarType type)
{
    return type != ScalarType::Float32 && type != ScalarType::Float64;
}

// ---------------------------------------------------------------------------

void refuseDataAfterRows(const ReadContext& context, LineReader& lines, std::uint64_t count,
                         const char* rows)
{
    std::string_view line;
    while (lines.next(line)) {
        if (!FieldReader(line, false).next().empty()) {
            context.fail("count mismatch: line " + std::to_string(lines.lineNumber()) +
                         ": data continues after the " + std::to_string(count) + " " + rows +
                         " the header declares");
        }
    }
}

std::size_t countNewlines(std::string_view text)
{
    std::size_t count = 0;
    const char* pos = text.data();
    const char* end = pos + text.size();
    while (pos != end) {
        const void* found = std::memchr(pos, '\n', static_cast<std::size_t>(end - pos));
        if (!found) break;
        ++count;
        pos = static_cast<const char*>(found) + 1;
    }
    return count;
}

namespace {

/// from_chars() refuses a leading '+', which some writers emit.
std::string_view withoutPlus(std::string_view token)
{
    if (token.size() > 1 && token[0] == '+' && token[1] != '-' && token[1] != '+') {
        token.remove_prefix(1);
    }
    return token;
}

/// The value strtod would give for a token from_chars() found out of range:
/// +-0 on underflow, +-inf on overflow.
double outOfRangeValue(std::string_view token)
{
    const bool negative = token.front() == '-';
    const std::size_t exponent = token.find_first_of("eE");
    const bool underflow = exponent != std::string_view::npos && exponent + 1 < token.size() &&
                           token[exponent + 1] == '-';
    const double magnitude = underflow ? 0.0 : std::numeric_limits<double>::infinity();
    return negative ? -magnitude : magnitude;
}

/// from_chars() over the whole of @a token, after dropping a leading '+'
/// from it: its error, or invalid_argument when the token is empty or has
/// characters left over.
template <typename T>
std::errc parseWholeToken(std::string_view& token, T& value)
{
    token = withoutPlus(token);
    if (token.empty()) return std::errc::invalid_argument;
    const char* end = token.data() + token.size();
    const auto [ptr, error] = std::from_chars(token.data(), end, value);
    return ptr == end ? error : std::errc::invalid_argument;
}

} // namespace

bool parseDouble(std::string_view token, double& value)
{
    const std::errc error = parseWholeToken(token, value);
    if (error == std::errc::result_out_of_range) {
        value = outOfRangeValue(token);
        return true;
    }
    return error == std::errc();
}

bool parseFloat(std::string_view token, float& value)
{
    const std::errc error = parseWholeToken(token, value);
    if (error == std::errc::result_out_of_range) {
        // Beyond float but maybe not double: round through double, whose
        // result saturates to +-inf or flushes towards 0 as strtof would.
        double wide = 0.0;
        if (!parseDouble(token, wide)) return false;
        const double limit = std::numeric_limits<float>::max();
        value = wide > limit    ? std::numeric_limits<float>::infinity()
                : wide < -limit ? -std::numeric_limits<float>::infinity()
                                : static_cast<float>(wide);
        return true;
    }
    return error == std::errc();
}

bool parseInteger(std::string_view token, long long& value)
{
    return parseWholeToken(token, value) == std::errc();
}

bool parseScalar(std::string_view token, ScalarType type, double& value)
{
    if (type == ScalarType::Float32) {
        float single = 0.f;
        if (!parseFloat(token, single)) return false;
        value = single;
        return true;
    }
    if (type == ScalarType::Float64) return parseDouble(token, value);
    if (type == ScalarType::UInt64) {
        unsigned long long unsignedValue = 0;
        if (parseWholeToken(token, unsignedValue) != std::errc()) return false;
        value = static_cast<double>(unsignedValue);
        return true;
    }
    long long integer = 0;
    if (!parseInteger(token, integer)) return false;
    long long low = 0, high = 0;
    switch (type) {
    case ScalarType::Int8: low = -128, high = 127; break;
    case ScalarType::UInt8: low = 0, high = 255; break;
    case ScalarType::Int16: low = -32768, high = 32767; break;
    case ScalarType::UInt16: low = 0, high = 65535; break;
    case ScalarType::Int32: low = std::numeric_limits<std::int32_t>::min(), high = std::numeric_limits<std::int32_t>::max(); break;
    case ScalarType::UInt32: low = 0, high = std::numeric_limits<std::uint32_t>::max(); break;
    default: low = std::numeric_limits<long long>::min(), high = std::numeric_limits<long long>::max(); break;
    }
    if (integer < low || integer > high) return false;
    value = static_cast<double>(integer);
    return true;
}

std::string quoteToken(std::string_view token)
{
    constexpr std::size_t kMaxShown = 24;
    std::string shown(token.substr(0, kMaxShown));
    for (char& c : shown) {
        if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
    }
    return "'" + shown + (token.size() > kMaxShown ? "...'" : "'");
}

// ---------------------------------------------------------------------------

namespace {

std::string lowerCase(std::string_view text)
{
    std::string lower(text);
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return lower;
}

// The names each role answers to, in lower case, by component.
const char* const kPositionNames[] = {"x", "y", "z"};
const char* const kNormalNames[] = {"nx", "ny", "nz", "normal_x", "normal_y", "normal_z"};
const char* const kColorNames[] = {"red", "green", "blue", "r", "g", "b",
                                   "diffuse_red", "diffuse_green", "diffuse_blue"};
const char* const kChannels[] = {"red", "green", "blue"};

/// The component (0..2) @a lowerName names in @a names, or -1.
template <std::size_t N>
int componentOf(const std::string& lowerName, const char* const (&names)[N])
{
    for (std::size_t i = 0; i < N; ++i) {
        if (lowerName == names[i]) return static_cast<int>(i % 3);
    }
    return -1;
}

bool isPackedColorName(const std::string& lowerName) { return lowerName == "rgb" || lowerName == "rgba"; }

/// Where a property with no special name goes.
Role attributeRole(ScalarType type)
{
    switch (type) {
    case ScalarType::Float32:
    case ScalarType::Float64: return Role::Float;
    case ScalarType::UInt32:
    case ScalarType::Int64:
    case ScalarType::UInt64: return Role::WideInt;
    default: return Role::Int; // every value fits int32
    }
}

bool isInt32Value(double value)
{
    return value >= static_cast<double>(std::numeric_limits<std::int32_t>::min()) &&
           value <= static_cast<double>(std::numeric_limits<std::int32_t>::max()) &&
           value == std::floor(value);
}

std::string shortestText(double value)
{
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
    return std::string(buffer, result.ptr);
}

} // namespace

bool isColorChannelName(std::string_view name) { return componentOf(lowerCase(name), kColorNames) >= 0; }

bool isGeometryPropertyName(std::string_view name)
{
    const std::string lower = lowerCase(name);
    return componentOf(lower, kPositionNames) >= 0 || componentOf(lower, kNormalNames) >= 0 ||
           componentOf(lower, kColorNames) >= 0 || isPackedColorName(lower);
}

bool isLabelName(std::string_view name) { return lowerCase(name) == "label"; }

PointColumns::PointColumns(const std::vector<SourceProperty>& properties,
                           const ReadContext& context, std::string rowName)
    : mContext(context), mRowName(std::move(rowName)), mInfoBegin(context.info.properties.size())
{
    // First pass: the role each name asks for; a component or a colour taken
    // twice (nx and normal_x...) leaves the later property a plain attribute.
    int positionSeen[3] = {-1, -1, -1}, normalSeen[3] = {-1, -1, -1}, colorSeen[3] = {-1, -1, -1};
    bool packedSeen = false, labelSeen = false;
    std::set<std::string> names;
    for (std::size_t i = 0; i < properties.size(); ++i) {
        const SourceProperty& property = properties[i];
        if (property.ignoredBecause.empty() && !names.insert(property.name).second) {
            mContext.fail("bad header: property '" + property.name + "' appears twice");
        }
        Column column;
        column.name = property.name;
        column.type = property.type;
        const std::string lower = lowerCase(property.name);
        const bool fourBytes = scalarSize(property.type) == 4;
        int component = -1;
        if (!property.ignoredBecause.empty()) {
            column.role = Role::Ignored;
        } else if ((component = componentOf(lower, kPositionNames)) >= 0 && positionSeen[component] < 0) {
            column.role = Role::Position;
            positionSeen[component] = static_cast<int>(i);
        } else if ((component = componentOf(lower, kNormalNames)) >= 0 && normalSeen[component] < 0) {
            column.role = Role::Normal;
            normalSeen[component] = static_cast<int>(i);
        } else if ((component = componentOf(lower, kColorNames)) >= 0 && colorSeen[component] < 0 &&
                   !packedSeen) {
            column.role = Role::Color;
            colorSeen[component] = static_cast<int>(i);
        } else if (isPackedColorName(lower) && fourBytes && !packedSeen &&
                   colorSeen[0] < 0 && colorSeen[1] < 0 && colorSeen[2] < 0) {
            column.role = Role::PackedColor;
            packedSeen = true;
        } else if (lower == "label" && !labelSeen) {
            column.role = Role::Label;
            column.name = "label";
            labelSeen = true;
        } else {
            column.role = attributeRole(property.type);
        }
        column.component = std::max(component, 0);
        mColumns.push_back(std::move(column));
    }

    if (positionSeen[0] < 0 || positionSeen[1] < 0 || positionSeen[2] < 0) {
        mContext.fail("bad header: the " + mRowName + " rows have no x, y and z properties");
    }
    // An incomplete normal or colour triple is kept as plain attributes.
    const auto demoteIncomplete = [&](const int (&seen)[3]) {
        const bool complete = seen[0] >= 0 && seen[1] >= 0 && seen[2] >= 0;
        if (complete) return true;
        for (int index : seen) {
            if (index < 0) continue;
            Column& column = mColumns[static_cast<std::size_t>(index)];
            column.role = attributeRole(column.type);
        }
        return false;
    };
    mHasNormals = demoteIncomplete(normalSeen);
    mHasColors = demoteIncomplete(colorSeen) || packedSeen;

    for (std::size_t i = 0; i < mColumns.size(); ++i) {
        const Column& column = mColumns[i];
        const auto c = static_cast<std::size_t>(column.component);
        std::string role;
        switch (column.role) {
        case Role::Position: role = std::string("position ") + kPositionNames[c]; break;
        case Role::Normal: role = std::string("normal ") + kPositionNames[c]; break;
        case Role::Color: role = std::string("colour ") + kChannels[c]; break;
        case Role::PackedColor: role = "colour (packed 0xRRGGBB)"; break;
        case Role::Label: role = "label (int attribute)"; break;
        case Role::Int:
        case Role::WideInt: role = "int attribute"; break;
        case Role::Float: role = "float attribute"; break;
        case Role::Ignored: role = "ignored (" + properties[i].ignoredBecause + ")"; break;
        }
        const std::string type = properties[i].ignoredBecause == "list"
                                     ? std::string("list")
                                     : std::string(scalarTypeName(column.type));
        mContext.info.properties.push_back({properties[i].name, type, role});
    }
}

void PointColumns::allocate(std::size_t rows)
{
    mPositions.resize(rows);
    if (mHasNormals) mNormals.resize(rows);
    if (mHasColors) mColors.resize(rows);
    for (Column& column : mColumns) {
        switch (column.role) {
        case Role::Label:
        case Role::Int: column.ints.resize(rows); break;
        case Role::WideInt: column.wide.resize(rows); break;
        case Role::Float: column.floats.resize(rows); break;
        default: break;
        }
    }
}

std::uint8_t colorChannel(double value, ScalarType type)
{
    double scaled = value;
    switch (type) {
    case ScalarType::UInt8: return static_cast<std::uint8_t>(value);
    case ScalarType::UInt16: scaled = value / 257.0; break; // 65535 -> 255
    case ScalarType::Float32:
    case ScalarType::Float64: scaled = value * 255.0; break; // 0..1 -> 0..255
    default: break;
    }
    if (!(scaled > 0.0)) return 0; // also NaN
    if (scaled >= 255.0) return 255;
    return static_cast<std::uint8_t>(std::lround(scaled));
}

template <bool BigEndian>
void PointColumns::setFromRecords(const unsigned char* data, std::size_t rows, std::size_t recordBytes,
                                  const std::vector<std::size_t>& offsets)
{
    for (std::size_t row = 0; row < rows; ++row) {
        mContext.progress(row, rows);
        const unsigned char* record = data + row * recordBytes;
        for (std::size_t p = 0; p < offsets.size(); ++p) setFromBinary(p, row, record + offsets[p], BigEndian);
    }
}

void PointColumns::setFromRecords(const unsigned char* data, std::size_t rows, std::size_t recordBytes,
                                  const std::vector<std::size_t>& offsets, bool bigEndian)
{
    // The byte order as a constant lets the compiler drop the swaps the
    // file does not need from the inner loop.
    if (bigEndian) setFromRecords<true>(data, rows, recordBytes, offsets);
    else setFromRecords<false>(data, rows, recordBytes, offsets);
}

bool PointColumns::setFromText(std::size_t property, std::size_t row, std::string_view token)
{
    const Column& column = mColumns[property];
    if (column.role == Role::Ignored) return true;
    if (column.role == Role::PackedColor) {
        // A colour packed into a float keeps its bits only when parsed as a
        // float, never through a double.
        std::uint32_t bits = 0;
        if (column.type == ScalarType::Float32) {
            float packed = 0.f;
            if (!parseFloat(token, packed)) return false;
            std::memcpy(&bits, &packed, sizeof(bits));
        } else {
            double value = 0.0;
            if (!parseScalar(token, column.type, value)) return false;
            bits = static_cast<std::uint32_t>(value);
        }
        setPackedColor(row, bits);
        return true;
    }
    double value = 0.0;
    if (!parseScalar(token, column.type, value)) return false;
    set(property, row, value);
    return true;
}

std::int32_t PointColumns::labelValue(double value, std::size_t row) const
{
    if (!isInt32Value(value)) {
        mContext.fail(mRowName + " " + std::to_string(row) + ": label " + shortestText(value) +
                      " is not an int32 value");
    }
    return static_cast<std::int32_t>(value);
}

PointCloud PointColumns::finish(std::size_t rows)
{
    const auto shrink = [rows](auto& values) {
        if (values.size() > rows) {
            values.resize(rows);
            values.shrink_to_fit();
        }
    };
    PointCloud cloud;
    shrink(mPositions);
    cloud.positions = std::move(mPositions);
    if (mHasNormals) {
        shrink(mNormals);
        cloud.normals = std::move(mNormals);
    }
    if (mHasColors) {
        shrink(mColors);
        cloud.colors = std::move(mColors);
    }
    for (std::size_t i = 0; i < mColumns.size(); ++i) {
        Column& column = mColumns[i];
        switch (column.role) {
        case Role::Label:
        case Role::Int:
            shrink(column.ints);
            cloud.intAttributes[column.name] = std::move(column.ints);
            break;
        case Role::Float:
            shrink(column.floats);
            cloud.floatAttributes[column.name] = std::move(column.floats);
            break;
        case Role::WideInt: {
            shrink(column.wide);
            const std::vector<double>& wide = column.wide;
            if (std::all_of(wide.begin(), wide.end(), isInt32Value)) {
                cloud.intAttributes[column.name].assign(wide.begin(), wide.end());
            } else {
                cloud.floatAttributes[column.name].assign(wide.begin(), wide.end());
                mContext.info.properties[mInfoBegin + i].role = "float attribute (values beyond int32)";
                mContext.note("property '" + column.name + "' (" + scalarTypeName(column.type) +
                              ") has values beyond int32: stored as a float attribute");
            }
            break;
        }
        default: break;
        }
    }
    return cloud;
}

} // namespace vdbseg::io
