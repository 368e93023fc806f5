// libFuzzer: the LAZ reader (openReader on a .laz file), every point read. Seeds: ../shared/data.

#include "tests/fuzz/FuzzSupport.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    pcvr::fuzz::quiet();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    pcvr::fuzz::readPoints(pcvr::fuzz::inputFile(data, size, ".laz"));
    return 0;
}
