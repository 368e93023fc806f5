// libFuzzer: the E57 reader. Every page's CRC-32C is recomputed before the file is written, so
// mutations reach the XML, the section headers and the packets rather than stopping at the first
// page's checksum (the checksum check itself is a plain comparison, tested in test_E57Reader).

#include "core/Crc32c.h"
#include "tests/fuzz/FuzzSupport.h"

#include <cstring>
#include <vector>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    pcvr::fuzz::quiet();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::vector<std::uint8_t> file(data, data + size);
    // The file header: "ASTM-E57", ..., the page size (uint64, little-endian) at byte 40.
    if (size >= 48 && std::memcmp(data, "ASTM-E57", 8) == 0) {
        std::uint64_t page = 0;
        std::memcpy(&page, data + 40, 8);
        if (page >= 64 && page <= (1u << 20))
            for (std::size_t at = 0; at + page <= size; at += page) {
                const std::uint32_t crc = pcvr::crc32c(file.data() + at, page - 4);
                for (int i = 0; i < 4; ++i)
                    file[at + page - 4 + i] = static_cast<std::uint8_t>(crc >> (24 - 8 * i));
            }
    }
    pcvr::fuzz::readPoints(pcvr::fuzz::inputFile(file.data(), file.size(), ".e57"));
    return 0;
}
