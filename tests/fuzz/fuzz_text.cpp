// libFuzzer: the text readers (PTS, PTX, XYZ, CSV, TXT). The first byte chooses the extension
// (and so the reader), the rest is the file; tools/fuzz.sh prefixes the seeds accordingly.

#include "tests/fuzz/FuzzSupport.h"

#include <array>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    pcvr::fuzz::quiet();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const std::array<const char*, 5> kExt = {".pts", ".ptx", ".xyz", ".csv", ".txt"};
    if (size == 0) return 0;
    const char* ext = kExt[data[0] % kExt.size()];
    // Odd chunk sizes reach the readers' line splitting across reads.
    pcvr::fuzz::readPoints(pcvr::fuzz::inputFile(data + 1, size - 1, ext), 1 + data[0] / 5);
    return 0;
}
