// Internal: the one message every writer gives when an output cannot be
// written, "PATH: cannot write (reason)", PATH as the caller named it.
#pragma once

#include <vdbseg/Error.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace vdbseg::detail {

/// @param error  the errno of the failed call (read it before any other call)
inline Error cannotWrite(const std::filesystem::path& path, int error = errno)
{
    return Error(path.string() + ": cannot write (" + std::strerror(error) + ")");
}

} // namespace vdbseg::detail
