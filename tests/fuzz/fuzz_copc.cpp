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
    const auto nodes = (*source)->nodes();
    for (std::uint32_t i = 0; i < std::min<std::size_t>(nodes.size(), 256); ++i) {
        const auto& n = nodes[i];
        // The table's own rules: breadth first, at most two children, after their parent.
        if (n.childCount > 2 || (n.childCount > 0 && n.firstChild <= static_cast<std::int32_t>(i)))
            std::abort();
        auto node = (*source)->readNode(i);
        if (node && node->size() != n.points) std::abort();
    }
    return 0;
}
