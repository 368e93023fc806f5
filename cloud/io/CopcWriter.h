#pragma once
// Writes COPC 1.0 (cloud-optimized LAZ) from point cloud files, out of core: a LAS 1.4 LAZ file
// whose chunks are the nodes of an octree, each node a subsample of its cube at the COPC spacing
// of its level, with the hierarchy that lists them. Potree, QGIS, PDAL and pcvr read it in place.

#include "core/Result.h"

#include <cstdint>
#include <filesystem>
#include <span>

namespace pcvr::cloud {

/** How a COPC file is written. */
struct CopcWriteOptions {
    /** Bound on the writer's buffers in bytes (> 0): inputs whose records do not fit go through
     *  temporary files, one per octree subtree that fits. */
    std::uint64_t maxMemoryBytes = std::uint64_t{1} << 30;
    /** A node of at most this many points keeps them all (a leaf); larger ones keep a subsample
     *  and hand the rest to their children. 64 to 1,000,000. */
    std::uint32_t leafPoints = 16384;
    /** A hierarchy of more entries than this is written as pages: the root page the levels
     *  0-2, one page per level-3 subtree. */
    std::uint32_t pageEntries = 8192;
    unsigned threads = 0;           ///< chunk encoders, 0: hardware concurrency; same file
    std::filesystem::path tempDir;  ///< temporary files; empty: the output's folder
};

/** What a written file holds. */
struct CopcWriteStats {
    std::uint64_t points = 0;
    std::uint32_t nodes = 0;     ///< hierarchy entries with points
    std::uint32_t depth = 0;     ///< deepest level with points
    std::uint32_t subtrees = 0;  ///< built one after the other from temporary files (0: in memory)
    std::uint32_t pages = 1;     ///< hierarchy pages
    int pointFormat = 6;
    std::uint64_t fileBytes = 0;
};

/** Writes every point of the inputs (one coordinate frame, as their files hold it) exactly once
 *  into a COPC file at `out`: point format 8 where every input has RGB and NIR, 7 where they
 *  have RGB, else 6; scale 0.001 (coarser where the extent needs it), offset the box's centre;
 *  the WKT CRS of the first input that has one. The root cube is the points' box made cubic;
 *  the root spacing its edge / 128, halved per level. The file appears only when complete
 *  (written as OUT.partial, renamed at the end); temporary files are removed on success and
 *  failure alike. Reader errors as they are; BadInput when there is no point or a coordinate is
 *  not finite; Other on I/O failures. */
Result<CopcWriteStats> writeCopc(std::span<const std::filesystem::path> inputs,
                                 const std::filesystem::path& out, const CopcWriteOptions& options);

}  // namespace pcvr::cloud
