#pragma once
// LOD sources opened where they lie (docs/sources.md): pcvr stores, COPC files and EPT datasets
// behind one seam (cloud/store/LodSource.h), so that a session selects, streams and draws them
// all alike without building a store first.

#include "cloud/source/Http.h"
#include "cloud/store/LodSource.h"
#include "core/ByteSource.h"
#include "core/Result.h"

#include <filesystem>
#include <memory>
#include <string>

namespace pcvr::cloud {

/** How a source's coordinates are taken. */
struct SourceOptions {
    /** z is multiplied by this as points and boxes are read (heights in another length unit
     *  than x and y: cloud/io/Transformed.h's rule); 1 leaves them as they are. */
    double zScale = 1.0;
    /** For URLs. */
    HttpSettings http;
};

/** Opens a COPC file in place: its octree (every hierarchy page) as a node table, each octree
 *  node whose children are more than two as binary splits of 0-point nodes (x, then y, then z
 *  halves), boxes the octree cubes clipped to the header's bounds, each node's spacing the
 *  COPC spacing of its level (the info VLR's root spacing halved per level). Colours are kept
 *  at 16 bits; the value ranges are the root node's (a sample of the whole cloud). Reads the
 *  root's points once. Errors: CopcFile::open's, the root's read. */
Result<std::unique_ptr<LodSource>> openCopc(std::shared_ptr<const ByteSource> bytes,
                                            const SourceOptions& options = {});

/** A store (by its magic) or a COPC file (any other file), opened in place; path may be an
 *  http:// or https:// URL (openUrl with options.http). */
Result<std::unique_ptr<LodSource>> openSource(const std::filesystem::path& path,
                                              const SourceOptions& options = {});

/** The same over bytes already open (a URL opened once for several sources). */
Result<std::unique_ptr<LodSource>> openSource(std::shared_ptr<const ByteSource> bytes,
                                              const SourceOptions& options = {});

/** The bytes of a local path or a URL. */
Result<std::shared_ptr<const ByteSource>> openBytes(const std::filesystem::path& path,
                                                    const HttpSettings& http = {});

}  // namespace pcvr::cloud
