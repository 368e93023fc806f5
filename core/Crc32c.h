#pragma once
// CRC-32C (Castagnoli), the checksum of LOD store files and of E57 pages.

#include <cstddef>
#include <cstdint>

namespace pcvr {

/** CRC-32C of bytes bytes at data, continuing from crc (0 to start); SSE 4.2 where the CPU has
 *  it. crc32c("123456789", 9) == 0xE3069283. */
std::uint32_t crc32c(const void* data, std::size_t bytes, std::uint32_t crc = 0);

}  // namespace pcvr
