#pragma once
// Why a file cannot be read, in words a user can act on: shared by openReader and the readers.

#include "core/Result.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>

namespace pcvr::cloud::detail {

/** The error for a failed open of name; call right after the failing call, which set errno. */
inline Error openError(const std::string& name) {
    const int err = errno;
    if (err == ENOENT) return badInput(name, "", "no such file");
    if (err == EACCES || err == EPERM) return badInput(name, "", "permission denied");
    if (err == EISDIR) return badInput(name, "", "is a folder, not a point cloud file");
    return badInput(name, "", std::string("cannot open file: ") + std::strerror(err));
}

/** Ok when file names a regular file (or a link to one); else no such file, a folder, or not a
 *  regular file (a device or pipe). */
inline Status checkRegularFile(const std::filesystem::path& file) {
    std::error_code ec;
    const std::filesystem::file_status st = std::filesystem::status(file, ec);
    const std::string name = file.string();
    if (st.type() == std::filesystem::file_type::not_found)
        return badInput(name, "", "no such file");
    if (ec) return badInput(name, "", "cannot read file: " + ec.message());
    if (st.type() == std::filesystem::file_type::directory)
        return badInput(name, "", "is a folder, not a point cloud file");
    if (st.type() != std::filesystem::file_type::regular)
        return badInput(name, "", "not a regular file (a device, pipe or socket)");
    return Ok{};
}

}  // namespace pcvr::cloud::detail
