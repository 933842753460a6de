#include <vdbseg/AtomicFile.h>

#include <vdbseg/Error.h>

#include <atomic>
#include <string>

#include <unistd.h>

namespace vdbseg {

namespace fs = std::filesystem;

fs::path linkTarget(const fs::path& path)
{
    constexpr int kMostLinks = 40; // as the kernel's ELOOP limit
    fs::path target = path;
    std::error_code error;
    for (int links = 0; fs::is_symlink(fs::symlink_status(target, error)); ++links) {
        if (links == kMostLinks) throw Error(path.string() + ": too many levels of links");
        const fs::path next = fs::read_symlink(target, error);
        if (error) throw Error(path.string() + ": cannot read the link (" + error.message() + ")");
        target = next.is_absolute() ? next : target.parent_path() / next;
    }
    return target;
}

void writeFileAtomically(const fs::path& path,
                         const std::function<void(const fs::path& temporaryPath)>& write)
{
    if (path.empty()) throw Error("an output file name is empty");
    // A device or a pipe (/dev/null, /dev/stdout on a pipe, a FIFO a reader
    // waits on) cannot be replaced by a rename and holds no file that could
    // be left half written: it is written in place.
    std::error_code error;
    const fs::file_status status = fs::status(path, error); // through links
    if (fs::is_directory(status)) throw Error(path.string() + ": is a folder");
    if (fs::exists(status) && !fs::is_regular_file(status)) {
        write(path);
        return;
    }
    // A link is written through, as a shell redirection would: the file it
    // names is replaced (or created) and the link stays.
    const fs::path target = linkTarget(path);
    // The temporary lives beside the target so that rename() stays within one
    // file system and is atomic; its name is unique per process and call.
    static std::atomic<unsigned> counter{0};
    fs::path temporary = target;
    temporary += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
    try {
        write(temporary);
    } catch (...) {
        std::error_code ignored;
        fs::remove(temporary, ignored);
        throw;
    }
    fs::rename(temporary, target, error);
    if (error) {
        std::error_code ignored;
        fs::remove(temporary, ignored);
        throw Error(path.string() + ": cannot write (" + error.message() + ")");
    }
}

} // namespace vdbseg
