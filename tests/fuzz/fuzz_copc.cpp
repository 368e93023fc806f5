// libFuzzer: COPC files opened in place (cloud::openCopc over the input's bytes: the hierarchy
// turned into a node table), then every node read, at most 256. Seeds: the COPC files of
// ../shared/data/laz and tests/cloud/data.

#include "cloud/source/Sources.h"
#include "tests/fuzz/FuzzSupport.h"

#include <algorithm>
#include <cstdlib>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    pcvr::fuzz::quiet();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    auto source = pcvr::cloud::openCopc(
        pcvr::memoryBytes("fuzz.copc.laz", std::vector<unsigned char>(data, data + size)));
    if (!source) return 0;
    pcvr::fuzz::readNodes(**source);
    return 0;
}
