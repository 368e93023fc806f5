#pragma once
// Shared modules built with the program and loaded on first use (dlopen), so that a process that
// never needs a heavy library (OpenImageIO, the HTTP server's TLS and compression) never loads it.

#include <string>
#include <vector>

namespace pcvr {

/** dlopen of each candidate in order (a SONAME or a path; RTLD_LOCAL and flags, RTLD_NOW or
 *  RTLD_LAZY): the first that loads, never closed. nullptr when none does, with tried saying
 *  `candidate: why; ` for each. */
void* openLibrary(const std::vector<std::string>& candidates, int flags, std::string& tried);

/** Opens the module fileName (e.g. "libpcvr_image_oiio.so"): beside the running program, one
 *  folder up (test binaries live in tests/), else at buildPath, where the build put it. The
 *  handle is for dlsym and is never closed. nullptr when none loads, with error saying where it
 *  looked and why each failed. */
void* openModule(const std::string& fileName, const std::string& buildPath, std::string& error);

}  // namespace pcvr
