#include <vdbseg/AtomicFile.h>

#include <vdbseg/Error.h>

#include "CannotWrite.h"

#include <atomic>
#include <charconv>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <time.h>
#include <sys/stat.h>
#include <unistd.h>

namespace vdbseg {

namespace fs = std::filesystem;

namespace {

/// A name for a temporary in @a folder, unique per process and call, and
/// short whatever the target's name (a long target name plus a suffix could
/// exceed the file system's 255 bytes).
fs::path temporaryIn(const fs::path& folder)
{
    static std::atomic<unsigned> counter{0};
    return folder / (".vdbseg-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".tmp");
}

/// Opens the device or pipe @a to for writing. A FIFO is opened without
/// blocking and, while it has no reader, tried again every 20 ms with
/// @a interrupter asked in between: a blocking open() ends on a stop signal
/// only if the signal arrives during the call, so a stop requested just
/// before it would be missed. Without an interrupter the open blocks (a
/// signal during it still ends it, as EINTR).
int openForCopy(const fs::path& to, Interrupter* interrupter)
{
    struct stat status {};
    const bool fifo = ::stat(to.c_str(), &status) == 0 && S_ISFIFO(status.st_mode);
    if (!fifo || !interrupter) {
        const int descriptor = ::open(to.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
        if (descriptor < 0) throw detail::cannotWrite(to, errno);
        return descriptor;
    }
    for (;;) {
        const int descriptor = ::open(to.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
        if (descriptor >= 0) {
            const int flags = ::fcntl(descriptor, F_GETFL);
            if (flags < 0 || ::fcntl(descriptor, F_SETFL, flags & ~O_NONBLOCK) < 0) {
                const int error = errno;
                ::close(descriptor);
                throw detail::cannotWrite(to, error);
            }
            return descriptor;
        }
        if (errno != ENXIO && errno != EINTR) throw detail::cannotWrite(to, errno); // ENXIO: no reader yet
        // Only now: a stop in the write stage does not cut short an output
        // whose reader is there.
        checkInterrupt(interrupter);
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
}

/// Holds SIGPIPE off this thread while a copy writes into a pipe, so that a
/// reader that leaves makes write() fail with EPIPE (an error the caller
/// reports, removing its temporaries) instead of killing the process; a
/// SIGPIPE raised meanwhile is taken off before the mask is restored.
class SigpipeHeldOff
{
public:
    SigpipeHeldOff()
    {
        sigemptyset(&mSigpipe);
        sigaddset(&mSigpipe, SIGPIPE);
        pthread_sigmask(SIG_BLOCK, &mSigpipe, &mPrevious);
    }
    ~SigpipeHeldOff()
    {
        sigset_t pending;
        if (!sigismember(&mPrevious, SIGPIPE) && sigpending(&pending) == 0 &&
            sigismember(&pending, SIGPIPE)) {
            const timespec now{0, 0};
            sigtimedwait(&mSigpipe, nullptr, &now);
        }
        pthread_sigmask(SIG_SETMASK, &mPrevious, nullptr);
    }
    SigpipeHeldOff(const SigpipeHeldOff&) = delete;
    SigpipeHeldOff& operator=(const SigpipeHeldOff&) = delete;

private:
    sigset_t mSigpipe, mPrevious;
};

/// Copies @a from into the open @a descriptor, checking every write (a full
/// device, a reader gone); @a named is the output as the user gave it. A
/// descriptor its opener left non-blocking (a shell's stdout may be) is
/// waited for. A write a signal interrupts is resumed (a stop does not cut
/// an output short), unless @a interrupter asks to stop: a reader that does
/// not read would otherwise hold the run for ever.
void copyInto(const fs::path& from, int descriptor, const fs::path& named, Interrupter* interrupter)
{
    std::ifstream in(from, std::ios::binary);
    if (!in) throw Error(from.string() + ": cannot read (" + std::strerror(errno) + ")");
    std::vector<char> buffer(1 << 16);
    std::size_t copied = 0;
    const auto stopIfAsked = [&] {
        if (interrupter && interrupter->wasInterrupted()) {
            throw Error(named.string() + ": cannot write (stopped after " + std::to_string(copied) +
                        " bytes had been written)");
        }
    };
    while (in) {
        in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
        const char* next = buffer.data();
        auto left = static_cast<std::size_t>(in.gcount());
        while (left > 0) {
            const ssize_t written = ::write(descriptor, next, left);
            if (written < 0 && errno == EINTR) {
                stopIfAsked();
                continue;
            }
            if (written < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
                pollfd ready{descriptor, POLLOUT, 0};
                if (::poll(&ready, 1, -1) < 0 && errno != EINTR) throw detail::cannotWrite(named, errno);
                stopIfAsked();
                continue;
            }
            if (written < 0) throw detail::cannotWrite(named, errno);
            next += written;
            left -= static_cast<std::size_t>(written);
            copied += static_cast<std::size_t>(written);
        }
    }
    if (in.bad()) throw Error(from.string() + ": cannot read (" + std::strerror(errno) + ")");
}

/// The temporaries of the StagedFiles alive in this process. Each is private
/// to the output that made it, so writeFileAtomically() writes one in place:
/// a second temporary would only add a rename, and a writer's message would
/// name a file its caller never saw.
class LiveTemporaries
{
public:
    void add(const fs::path& path)
    {
        const std::lock_guard<std::mutex> lock(mMutex);
        mPaths.insert(path);
    }
    void remove(const fs::path& path)
    {
        const std::lock_guard<std::mutex> lock(mMutex);
        mPaths.erase(path);
    }
    bool contains(const fs::path& path) const
    {
        const std::lock_guard<std::mutex> lock(mMutex);
        return mPaths.count(path) > 0;
    }

private:
    mutable std::mutex mMutex;
    std::set<fs::path> mPaths;
};

LiveTemporaries& liveTemporaries()
{
    // Never destroyed: a StagedFile on a thread still running at exit may
    // outlive the statics.
    static auto* const temporaries = new LiveTemporaries;
    return *temporaries;
}

} // namespace

std::optional<int> namedDescriptor(const fs::path& path)
{
    const std::string name = path.lexically_normal().string();
    if (name == "/dev/stdout") return 1;
    if (name == "/dev/stderr") return 2;
    for (const std::string_view folder : {"/dev/fd/", "/proc/self/fd/"}) {
        if (name.size() <= folder.size() || name.compare(0, folder.size(), folder) != 0) continue;
        int descriptor = -1;
        const char* begin = name.data() + folder.size();
        const char* end = name.data() + name.size();
        const auto [last, error] = std::from_chars(begin, end, descriptor);
        if (error == std::errc() && last == end && descriptor >= 0) return descriptor;
    }
    return std::nullopt;
}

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

bool isDeviceOrPipe(const fs::path& path)
{
    if (namedDescriptor(path)) return true;
    std::error_code error;
    const fs::file_status status = fs::status(path, error); // through links
    return fs::exists(status) && !fs::is_regular_file(status) && !fs::is_directory(status);
}

StagedFile::StagedFile(const fs::path& path) : mPath(path)
{
    if (path.empty()) throw Error("an output file name is empty");
    std::error_code error;
    if (fs::is_directory(path, error)) throw Error(path.string() + ": is a folder");
    if (isDeviceOrPipe(path)) {
        // A rename would replace the device node; and a writer may need to
        // seek (OpenVDB's files do): the content is made in a regular file
        // first and copied in at commit().
        mCopyInto = true;
        mTemporary = temporaryIn(fs::temp_directory_path());
        liveTemporaries().add(mTemporary);
        return;
    }
    // A link is written through, as a shell redirection would: the file it
    // names is replaced (or created) and the link stays. The temporary lives
    // beside it so that rename() stays within one file system and is atomic.
    mTarget = linkTarget(path);
    mTemporary = temporaryIn(mTarget.parent_path().empty() ? fs::path(".") : mTarget.parent_path());
    liveTemporaries().add(mTemporary);
}

StagedFile::~StagedFile()
{
    liveTemporaries().remove(mTemporary);
    if (mCommitted) return;
    std::error_code ignored;
    fs::remove(mTemporary, ignored);
}

void StagedFile::commit(Interrupter* interrupter)
{
    if (mCommitted) return;
    if (mCopyInto) {
        const SigpipeHeldOff sigpipeHeldOff;
        if (const std::optional<int> named = namedDescriptor(mPath)) {
            copyInto(mTemporary, *named, mPath, interrupter);
        } else {
            const int descriptor = openForCopy(mPath, interrupter);
            try {
                copyInto(mTemporary, descriptor, mPath, interrupter);
            } catch (...) {
                ::close(descriptor);
                throw;
            }
            if (::close(descriptor) != 0) throw detail::cannotWrite(mPath, errno);
        }
        std::error_code ignored;
        fs::remove(mTemporary, ignored);
    } else {
        std::error_code error;
        fs::rename(mTemporary, mTarget, error);
        if (error) throw Error(mPath.string() + ": cannot write (" + error.message() + ")");
    }
    mCommitted = true;
    liveTemporaries().remove(mTemporary);
}

void writeFileAtomically(const fs::path& path,
                         const std::function<void(const fs::path& temporaryPath)>& write)
{
    if (liveTemporaries().contains(path)) {
        write(path); // staged by the caller, who commits it
        return;
    }
    StagedFile staged(path);
    write(staged.temporaryPath());
    staged.commit();
}

void writeBytesAtomically(const fs::path& path, std::string_view bytes)
{
    writeFileAtomically(path, [&](const fs::path& temporary) {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        if (!out) throw detail::cannotWrite(path, errno);
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        // The last buffer reaches the file at close(): a full disk shows there.
        out.close();
        if (!out) throw detail::cannotWrite(path, errno);
    });
}

} // namespace vdbseg
