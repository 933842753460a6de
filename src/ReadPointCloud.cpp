#include <vdbseg/ReadPointCloud.h>

#include "io/ReaderSupport.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <new>
#include <string>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace vdbseg {

namespace fs = std::filesystem;

const char* pointCloudFormatName(PointCloudFormat format)
{
    switch (format) {
    case PointCloudFormat::Auto: return "auto";
    case PointCloudFormat::Ply: return "ply";
    case PointCloudFormat::Off: return "off";
    case PointCloudFormat::Obj: return "obj";
    case PointCloudFormat::Xyz: return "xyz";
    case PointCloudFormat::Pcd: return "pcd";
    }
    return "?";
}

std::optional<PointCloudFormat> pointCloudFormatFromName(const std::string& name)
{
    std::string lower = name;
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    for (const PointCloudFormat format : {PointCloudFormat::Auto, PointCloudFormat::Ply, PointCloudFormat::Off,
                                          PointCloudFormat::Obj, PointCloudFormat::Xyz, PointCloudFormat::Pcd}) {
        if (lower == pointCloudFormatName(format)) return format;
    }
    return std::nullopt;
}

namespace {

/// The whole file, read into memory once: the readers parse it in place,
/// with no per-line stream overhead. Read rather than mapped: a mapped file
/// that another process truncates while it is parsed kills the reader with
/// SIGBUS, where a read simply ends early (and the reader then finds the
/// file truncated). Read to its end whatever its size says, so that a file
/// that grows meanwhile, or a virtual file that reports size 0, is read as
/// it is.
class FileBytes
{
public:
    FileBytes(const fs::path& path, const std::string& source)
    {
        // Non-blocking, so that a FIFO without a writer is refused below
        // instead of holding the open() forever; regular files ignore it.
        const Descriptor file{::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK)};
        if (file.fd < 0) throw InputError(source + ": cannot open (" + std::strerror(errno) + ")");
        struct stat status {};
        if (::fstat(file.fd, &status) != 0 || !S_ISREG(status.st_mode)) {
            throw InputError(source + ": not a regular file (the readers read whole files: save a "
                                      "pipe's or a device's content to a file first)");
        }
        try {
            // One byte beyond the size, so that the read which finds the end
            // has room and the buffer grows only for a file that grew.
            mBytes.resize(static_cast<std::size_t>(status.st_size) + 1);
            std::size_t filled = 0;
            for (;;) {
                if (filled == mBytes.size()) mBytes.resize(2 * mBytes.size());
                const ssize_t got = ::read(file.fd, mBytes.data() + filled, mBytes.size() - filled);
                if (got < 0 && errno == EINTR) continue;
                if (got < 0) throw InputError(source + ": cannot read (" + std::strerror(errno) + ")");
                if (got == 0) break;
                filled += static_cast<std::size_t>(got);
            }
            mBytes.resize(filled);
        } catch (const std::bad_alloc&) {
            throw InputError(source + ": too large to read into memory (" +
                             std::to_string(status.st_size) + " bytes)");
        }
        if (mBytes.empty()) throw InputError(source + ": the file is empty");
    }

    std::string_view bytes() const { return mBytes; }

private:
    /// Closes the file on every way out of the constructor.
    struct Descriptor
    {
        int fd;
        ~Descriptor()
        {
            if (fd >= 0) ::close(fd);
        }
    };

    std::string mBytes;
};

std::string lowerExtension(const fs::path& path)
{
    std::string extension = path.extension().string();
    for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return extension;
}

PointCloudFormat formatFromExtension(const fs::path& path)
{
    const std::string extension = lowerExtension(path);
    if (extension == ".ply") return PointCloudFormat::Ply;
    if (extension == ".off") return PointCloudFormat::Off;
    if (extension == ".obj") return PointCloudFormat::Obj;
    if (extension == ".pcd") return PointCloudFormat::Pcd;
    for (const char* text : {".xyz", ".xyzn", ".xyzrgb", ".txt", ".pts", ".csv", ".asc"}) {
        if (extension == text) return PointCloudFormat::Xyz;
    }
    return PointCloudFormat::Auto;
}

bool startsWith(std::string_view text, std::string_view prefix)
{
    return text.substr(0, prefix.size()) == prefix;
}

/// The format the first lines of @a bytes look like, for files whose
/// extension says nothing.
PointCloudFormat formatFromContent(std::string_view bytes, const std::string& source)
{
    if (bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0x1f &&
        static_cast<unsigned char>(bytes[1]) == 0x8b) {
        throw InputError(source + ": gzip-compressed file; decompress it first");
    }
    if (startsWith(bytes, "ply\n") || startsWith(bytes, "ply\r\n")) return PointCloudFormat::Ply;
    if (startsWith(bytes, "# .PCD")) return PointCloudFormat::Pcd;

    constexpr std::size_t kLinesLooked = 64;
    io::LineReader lines(bytes.substr(0, 64 * 1024));
    std::string_view line;
    for (std::size_t i = 0; i < kLinesLooked && lines.next(line); ++i) {
        const std::string_view content = io::stripComment(line);
        io::FieldReader fields(content, true);
        const std::string_view first = fields.next();
        if (first.empty()) continue;
        if (first.size() >= 3 && first.substr(first.size() - 3) == "OFF") return PointCloudFormat::Off;
        if (first == "VERSION" || first == "FIELDS") return PointCloudFormat::Pcd;
        for (const char* keyword : {"v", "vn", "vt", "f", "o", "g", "mtllib", "usemtl", "s"}) {
            if (first == keyword) return PointCloudFormat::Obj;
        }
        double number = 0.0;
        if (io::parseDouble(first, number)) return PointCloudFormat::Xyz;
        break;
    }
    throw InputError(source +
                     ": unknown format (neither the extension nor the first lines match PLY, OFF, "
                     "OBJ, XYZ or PCD; name the format explicitly)");
}

/// Removes the points without a finite position, with their attributes.
std::size_t dropNonFinitePoints(PointCloud& cloud)
{
    const std::size_t n = cloud.size();
    std::vector<std::size_t> kept;
    kept.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        if (cloud.positions[i].allFinite()) kept.push_back(i);
    }
    if (kept.size() == n) return 0;
    const auto compact = [&kept](auto& values) {
        if (values.empty()) return;
        for (std::size_t out = 0; out < kept.size(); ++out) values[out] = values[kept[out]];
        values.resize(kept.size());
    };
    compact(cloud.positions);
    compact(cloud.normals);
    compact(cloud.colors);
    for (auto& [name, values] : cloud.floatAttributes) compact(values);
    for (auto& [name, values] : cloud.intAttributes) compact(values);
    return n - kept.size();
}

} // namespace

PointCloud readPointCloud(const fs::path& path, const ReadOptions& options,
                          PointCloudFileInfo* fileInfo, Interrupter* interrupter)
{
    ScopedOperation operation(interrupter, "read point cloud");
    const std::string source = path.string();
    const FileBytes file(path, source);
    // Text exported on Windows (Excel's CSV) may start with a UTF-8 byte
    // order mark; no format gives those bytes a meaning.
    std::string_view bytes = file.bytes();
    if (startsWith(bytes, "\xEF\xBB\xBF")) bytes.remove_prefix(3);

    PointCloudFileInfo localInfo;
    PointCloudFileInfo& info = fileInfo ? *fileInfo : localInfo;
    info = PointCloudFileInfo();
    info.format = options.format;
    if (info.format == PointCloudFormat::Auto) info.format = formatFromExtension(path);
    if (info.format == PointCloudFormat::Auto) info.format = formatFromContent(bytes, source);
    if (!options.textColumns.empty() && info.format != PointCloudFormat::Xyz) {
        throw ParameterError(std::string("textColumns: only XYZ text files have columns, and ") +
                             source + " is read as " + pointCloudFormatName(info.format));
    }

    const io::ReadContext context{source, bytes, options, info, interrupter};
    PointCloud cloud;
    switch (info.format) {
    case PointCloudFormat::Ply: cloud = io::readPly(context); break;
    case PointCloudFormat::Off: cloud = io::readOff(context); break;
    case PointCloudFormat::Obj: cloud = io::readObj(context); break;
    case PointCloudFormat::Xyz: cloud = io::readXyz(context); break;
    case PointCloudFormat::Pcd: cloud = io::readPcd(context); break;
    case PointCloudFormat::Auto: break;
    }

    if (options.skipNonFinitePoints) {
        if (const std::size_t dropped = dropNonFinitePoints(cloud)) {
            context.note("dropped " + std::to_string(dropped) + (dropped == 1 ? " point" : " points") +
                         " with a non-finite coordinate");
        }
    } else {
        const auto bad = std::find_if(cloud.positions.begin(), cloud.positions.end(),
                                      [](const Eigen::Vector3f& p) { return !p.allFinite(); });
        if (bad != cloud.positions.end()) {
            context.fail("point " + std::to_string(bad - cloud.positions.begin()) +
                         " has a non-finite coordinate (the skip-non-finite option drops such "
                         "points)");
        }
    }
    validatePointCloud(cloud, source);
    return cloud;
}

} // namespace vdbseg
