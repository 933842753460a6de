/// @file AtomicFile.h
/// @brief Writing output files so that an interrupted or failed run never
///        leaves a half-written file behind.
#pragma once

#include <vdbseg/Interrupter.h>

#include <filesystem>
#include <functional>
#include <optional>
#include <string_view>

namespace vdbseg {

/// @brief The file that writing to @a path replaces or creates: @a path with
///        its symbolic links followed, a dangling one included (@a path
///        itself when it is no link).
/// @throw Error for a link that cannot be read or a loop of links
std::filesystem::path linkTarget(const std::filesystem::path& path);

/// @brief The descriptor @a path names by the conventions of /dev and /proc
///        (/dev/stdout, /dev/stderr, /dev/fd/N, /proc/self/fd/N, spelled so),
///        whether it is open or not. Such an output is written into that
///        descriptor as it is: followed as the link it is, a rename would
///        replace the file the shell redirected into (losing what `>>`
///        appends to), or recreate one deleted meanwhile.
std::optional<int> namedDescriptor(const std::filesystem::path& path);

/// @brief True when @a path (through its links) is a device, a FIFO or a
///        socket, or names a descriptor (namedDescriptor()): something a
///        rename must not replace.
bool isDeviceOrPipe(const std::filesystem::path& path);

/// @brief One output file made under a temporary name and put in place by
///        commit(); destroyed without commit(), it removes the temporary and
///        leaves the target as it was. Several of them let a run write all its
///        outputs first and commit them together (all or nothing).
///
/// The temporary lives beside the target (rename() is then atomic), under a
/// short name of its own. A symbolic link is written through: the file it
/// names is replaced or created, the link stays. A device or a FIFO (such as
/// /dev/null) is never replaced, nor is /dev/stdout or another named
/// descriptor: the content is made in a regular file of the temporary folder
/// (writers that seek need one) and copied into it, or into the descriptor,
/// by commit(), every write checked.
class StagedFile
{
public:
    /// @throw Error when @a path is empty or a folder, or names a bad link
    explicit StagedFile(const std::filesystem::path& path);
    ~StagedFile();
    StagedFile(const StagedFile&) = delete;
    StagedFile& operator=(const StagedFile&) = delete;

    /// @brief The output as given.
    const std::filesystem::path& path() const { return mPath; }
    /// @brief Where the content is to be written, by any means.
    const std::filesystem::path& temporaryPath() const { return mTemporary; }
    /// @brief True when commit() copies into a device or pipe (which cannot
    ///        be undone) rather than renaming.
    bool copiesIntoADevice() const { return mCopyInto; }
    /// @brief Renames (or copies) the content into place.
    /// @param interrupter  asked every 20 ms while a FIFO has no reader, so
    ///                     that a stop ends the wait, and when a signal
    ///                     interrupts a write into a reader that does not
    ///                     read (otherwise a FIFO or pipe whose reader is
    ///                     there is written whole); may be null (the open then
    ///                     blocks until a reader comes or a signal interrupts
    ///                     it, and interrupted writes are resumed)
    /// @throw InterruptedError when @a interrupter asks to stop while the
    ///        FIFO has no reader (nothing was written into it)
    /// @throw Error when the rename or the copy fails, or a stop came while a
    ///        reader was not reading (the message says how many bytes it
    ///        got); the temporary is then removed by the destructor
    void commit(Interrupter* interrupter = nullptr);

private:
    std::filesystem::path mPath;      ///< as given
    std::filesystem::path mTarget;    ///< mPath with its links followed
    std::filesystem::path mTemporary;
    bool mCopyInto = false;           ///< a device or pipe: copy, do not rename
    bool mCommitted = false;
};

/// @brief Produces @a path through a StagedFile: @a write receives the
///        temporary path and writes the whole file there, by any means (an
///        ofstream, openvdb::io::File, libpng...); the file is committed once
///        @a write returned normally. If it throws, the temporary is removed,
///        @a path is left as it was, and the exception propagates. When
///        @a path is itself the temporaryPath() of a live StagedFile (a
///        caller staging several outputs), @a write gets @a path, and that
///        StagedFile's owner commits it, or, should @a write throw, removes
///        it.
/// @throw Error as StagedFile
void writeFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path& temporaryPath)>& write);

/// @brief writeFileAtomically() of @a bytes as they are (a JSON text, say),
///        every write checked, the last one included.
/// @throw Error naming @a path and the reason
void writeBytesAtomically(const std::filesystem::path& path, std::string_view bytes);

} // namespace vdbseg
