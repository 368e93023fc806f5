// libFuzzer: LOD store files (cloud::Store::open, then every node's payload, at most 256).
// Seeds: stores that make_fuzz_seeds builds from ../shared/data.

#include "cloud/store/Store.h"
#include "tests/fuzz/FuzzSupport.h"

#include <algorithm>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    pcvr::fuzz::quiet();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    auto store = pcvr::cloud::Store::open(pcvr::fuzz::inputFile(data, size, ".pcvr"));
    if (!store) return 0;
    const auto nodes = (*store)->nodes();
    for (std::uint32_t i = 0; i < std::min<std::size_t>(nodes.size(), 256); ++i) {
        auto node = (*store)->readNode(i);
        if (node && node->size() != nodes[i].points) std::abort();
    }
    return 0;
}
