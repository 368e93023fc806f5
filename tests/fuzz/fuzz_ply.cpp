// libFuzzer: the PLY reader (openReader on a .ply file), every point read. Seeds: ../shared/data.

#include "tests/fuzz/FuzzSupport.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    pcvr::fuzz::quiet();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    pcvr::fuzz::readPoints(pcvr::fuzz::inputFile(data, size, ".ply"));
    return 0;
}
