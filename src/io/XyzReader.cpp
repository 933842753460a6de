// Text point files (.xyz .txt .pts .csv .asc): one point per line, values
// separated by blanks or commas, '#' comments. Columns are named by the
// caller, by a header line of names ("x,y,z,label" or CloudCompare's
// "//X,Y,Z,R,G,B"), or by the column count.
#include "ReaderSupport.h"

#include <algorithm>
#include <cctype>
#include <set>

namespace vdbseg::io {

namespace {

std::vector<std::string> fieldsOf(std::string_view line)
{
    std::vector<std::string> names;
    FieldReader fields(line, true);
    for (std::string_view field; !(field = fields.next()).empty();) {
        std::string name(field);
        name.erase(std::remove(name.begin(), name.end(), '"'), name.end());
        if (!name.empty()) names.push_back(std::move(name));
    }
    return names;
}

/// The columns a file without names most likely holds, by their count.
std::vector<std::string> defaultColumns(std::size_t count)
{
    if (count == 3) return {"x", "y", "z"};
    if (count == 4) return {"x", "y", "z", "intensity"};
    if (count == 6) return {"x", "y", "z", "nx", "ny", "nz"};
    if (count == 7) return {"x", "y", "z", "intensity", "red", "green", "blue"}; // Leica PTS
    std::vector<std::string> names = {"x", "y", "z"};
    for (std::size_t column = 4; column <= count; ++column) names.push_back("column_" + std::to_string(column));
    return names;
}

void checkCallerColumns(const std::vector<std::string>& columns)
{
    std::set<std::string> seen;
    for (const std::string& name : columns) {
        const bool plain = !name.empty() && std::none_of(name.begin(), name.end(), [](char c) {
            return std::isspace(static_cast<unsigned char>(c)) || c == ',';
        });
        if (!plain) throw ParameterError("textColumns: " + quoteToken(name) + " is not a column name");
        if (name != "_" && !seen.insert(name).second) {
            throw ParameterError("textColumns: '" + name + "' is named twice");
        }
    }
    for (const char* axis : {"x", "y", "z"}) {
        if (!seen.count(axis)) throw ParameterError(std::string("textColumns: no '") + axis + "' column");
    }
}

} // namespace

PointCloud readXyz(const ReadContext& context)
{
    context.info.encoding = "ascii";
    const std::vector<std::string>& callerColumns = context.options.textColumns;
    if (!callerColumns.empty()) checkCallerColumns(callerColumns);

    // Before the points: an optional line of names ("x,y,z,label", or
    // CloudCompare's "//X,Y,Z"), then an optional lone count (Leica PTS).
    LineReader lines(context.bytes);
    // LineReader splits at "\n" only: a file whose lines end in a lone "\r"
    // (classic Mac OS) would read as one line, a header or one point with
    // every value a column.
    std::string_view firstLine;
    if (LineReader(context.bytes).next(firstLine) && firstLine.find('\r') != std::string_view::npos) {
        context.fail("line 1: " + std::string(kLoneCarriageReturns));
    }
    LineReader dataStart = lines;
    std::string_view content;
    std::vector<std::string> headerNames;
    long long declaredCount = -1;
    bool haveData = false;
    while (!haveData && nextContentLine(lines, content, true)) {
        FieldReader fields(content, true);
        const std::string_view first = fields.next();
        double number = 0.0;
        long long count = 0;
        if (!parseDouble(first, number)) {
            if (!headerNames.empty() || declaredCount >= 0) {
                context.fail("line " + std::to_string(lines.lineNumber()) + ": " + quoteToken(first) +
                             " is not a number");
            }
            headerNames = fieldsOf(content.substr(content.substr(0, 2) == "//" ? 2 : 0));
            dataStart = lines;
        } else if (declaredCount < 0 && fields.next().empty() && parseInteger(first, count) && count >= 0) {
            declaredCount = count;
            dataStart = lines;
        } else {
            haveData = true;
        }
    }
    const std::size_t columnCount = haveData ? FieldReader(content, true).countRemaining() : 0;

    std::vector<std::string> names = !callerColumns.empty() ? callerColumns
                                     : !headerNames.empty() ? headerNames
                                                            : defaultColumns(columnCount);
    if (columnCount != 0 && names.size() != columnCount) {
        context.fail("line " + std::to_string(lines.lineNumber()) + " has " + std::to_string(columnCount) +
                     " values, but " + std::to_string(names.size()) + " columns are named");
    }
    if (columnCount != 0 && columnCount < 3) {
        context.fail("line " + std::to_string(lines.lineNumber()) + " has " + std::to_string(columnCount) +
                     " values; a point needs at least x y z");
    }
    if (callerColumns.empty() && headerNames.empty() && columnCount > 3) {
        std::string joined;
        for (const std::string& name : names) joined += (joined.empty() ? "" : " ") + name;
        context.note("no header line: columns read as '" + joined + "'");
    }

    std::vector<SourceProperty> properties;
    for (std::size_t i = 0; i < names.size(); ++i) {
        if (names[i] == "_") {
            properties.push_back({"column_" + std::to_string(i + 1), ScalarType::Float32, "skipped column"});
        } else {
            // Text colours are 0..255 integers; labels must be integral but
            // may be written "3.0".
            const ScalarType type = isColorChannelName(names[i]) ? ScalarType::UInt8
                                    : isLabelName(names[i])      ? ScalarType::Float64
                                                                 : ScalarType::Float32;
            properties.push_back({names[i], type, ""});
        }
    }
    PointColumns columns(properties, context, "point");
    if (columnCount == 0) return columns.finish(0);

    // Every point takes a line of at least two bytes a value: both bound
    // the allocation by the file size.
    const std::string_view data = dataStart.rest();
    const std::size_t capacity =
        ReadContext::textRowCapacity(countNewlines(data) + 1, columnCount, data.size());
    if (capacity > kMaxPoints) {
        context.fail("more lines than vdbseg's limit of 2^32 - 1 points");
    }
    columns.allocate(capacity);

    LineReader rows = dataStart;
    std::size_t row = 0;
    while (nextContentLine(rows, content, true)) {
        context.progress(row, capacity);
        FieldReader fields(content, true);
        const auto mismatch = [&](std::size_t found) {
            context.fail("line " + std::to_string(rows.lineNumber()) + " has " + std::to_string(found) +
                         " values, expected " + std::to_string(columnCount) + " (count mismatch)");
        };
        // No room left: the rest of the text is too short for this line to
        // hold a whole point.
        if (row == capacity) mismatch(fields.countRemaining());
        std::size_t column = 0;
        for (std::string_view token; column < columnCount && !(token = fields.next()).empty(); ++column) {
            if (!columns.setFromText(column, row, token)) {
                context.fail("line " + std::to_string(rows.lineNumber()) + ": " + quoteToken(token) +
                             " is not a " + scalarTypeName(columns.type(column)) + " value");
            }
        }
        if (column + fields.countRemaining() != columnCount) mismatch(column + fields.countRemaining());
        ++row;
    }
    if (declaredCount >= 0 && static_cast<std::size_t>(declaredCount) != row) {
        context.fail("count mismatch: the first line declares " + std::to_string(declaredCount) +
                     " points, the file has " + std::to_string(row));
    }
    return columns.finish(row);
}

} // namespace vdbseg::io
