/// @file AtomicFile.h
/// @brief Writing output files so that an interrupted or failed run never
///        leaves a half-written file behind.
#pragma once

#include <filesystem>
#include <functional>

namespace vdbseg {

/// @brief The file that writing to @a path replaces or creates: @a path with
///        its symbolic links followed, a dangling one included (@a path
///        itself when it is no link).
/// @throw Error for a link that cannot be read or a loop of links
std::filesystem::path linkTarget(const std::filesystem::path& path);

/// @brief Produces @a path through a temporary file in the same folder that is
///        renamed into place only once @a write returned normally.
///
/// @a write receives the temporary path and writes the whole file there, by
/// any means (an ofstream, openvdb::io::File, libpng...). If it throws, the
/// temporary file is removed, @a path is left as it was, and the exception
/// propagates. A symbolic link is written through (the file it names is
/// replaced, the link stays); a path that names a device or a FIFO (such as
/// /dev/null) is handed to @a write itself, since a rename would replace the
/// device and there is no file to leave half written.
/// @throw Error when @a path is empty or a folder, or the temporary file
///        cannot be renamed to @a path
void writeFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path& temporaryPath)>& write);

} // namespace vdbseg
