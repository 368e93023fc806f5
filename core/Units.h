#pragma once
// Sizes written by people on the command line: "512M", "1G", "1.5GiB".

#include "core/Result.h"

#include <cstdint>
#include <string_view>

namespace pcvr {

/** Parses a memory size: digits with an optional K, M, G or T suffix (powers of 1024, an
 *  optional trailing B or iB), e.g. "512M", "1G", "1.5GiB", "100000". BadInput naming option
 *  otherwise, and for sizes below one byte. */
Result<std::uint64_t> parseMemorySize(std::string_view text,
                                      std::string_view option = "--max-memory");

}  // namespace pcvr
