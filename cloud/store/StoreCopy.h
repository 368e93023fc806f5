#pragma once
// A LOD source's own tree written as a store, node for node (a COPC octree kept as it is, not
// rebuilt into a balanced kd-tree): a local copy of a remote or in-place source that the
// selector, the streamer and the renderer then read like any store.

#include "cloud/store/LodSource.h"
#include "core/Result.h"

#include <cstdint>
#include <filesystem>

namespace pcvr::cloud {

struct StoreCopyStats {
    std::uint64_t points = 0;
    std::uint32_t nodes = 0;
    std::uint64_t fileBytes = 0;
};

/** Writes every node of source (read and checked through readNode) with its box, origin, links
 *  and points into store (docs/store.md, flag bit 4: nodes of 0..K points, K the largest, at
 *  least 64), through STORE.partial and a rename. Errors: the source's reads, Other for writes;
 *  nothing is left under store's name on an error. */
Result<StoreCopyStats> copyToStore(const LodSource& source, const std::filesystem::path& store);

}  // namespace pcvr::cloud
