#pragma once
// Joins the tile stores of a subset build (`pcvr build --subset I/N`, one job per tile) into one
// store under an overarching tree (docs/store.md, "Subset builds and merging").

#include "core/Result.h"

#include <cstdint>
#include <filesystem>
#include <span>

namespace pcvr::cloud {

/** What a merge did. */
struct MergeStats {
    std::uint64_t points = 0;
    std::uint32_t nodes = 0;
    std::uint32_t depth = 0;
    std::uint32_t tiles = 0;       ///< tiles given (all N of the subset build)
    std::uint32_t emptyTiles = 0;  ///< tiles that held no point
    std::uint32_t upperNodes = 0;  ///< nodes of the tree above the tiles' roots
    std::uint64_t fileBytes = 0;
};

/** Merges all N tiles of one subset build into `store`. The tiles' nodes are kept as they are
 *  (payloads copied after their checksums are verified); above their roots a kd-tree over the
 *  tile grid (two levels per quadtree level: columns and rows halved in turn) takes, for each
 *  of its nodes, half of each child's points, chosen every second along a Morton curve of the
 *  child's points, so every level still shows a stratified subsample and every input point is
 *  stored exactly once. BadInput naming the file when a tile is damaged, not a tile, of another
 *  build (tiling, inputs, K or attributes differ), given twice, or missing; the store appears
 *  only when complete. */
Result<MergeStats> mergeStores(std::span<const std::filesystem::path> tiles,
                               const std::filesystem::path& store);

}  // namespace pcvr::cloud
