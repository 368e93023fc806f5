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
    /** Instead of zScale: z is moved into the horizontal unit where the source's own CRS gives
     *  its heights in another length unit (zScaleFor of cloud/io/Transformed.h; geographic and
     *  geocentric sources and pcvr stores stay as they are), found while the source is opened,
     *  so that it is opened once. */
    bool zIntoHorizontalUnit = false;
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

/** Opens an EPT dataset (Entwine Point Tile) in place: path names its ept.json (a local file or
 *  a URL; the hierarchy pages and tiles are beside it, in ept-hierarchy/ and ept-data/). Reads
 *  ept.json (bounds, a cube; boundsConforming, which clips the cubes; span; dataType laszip or
 *  binary; schema; srs), every hierarchy page (counts -1 name sub-pages) and the root's tile.
 *  The octree becomes the node table as openCopc's does, each node's spacing the cube's width
 *  over span halved per level. Each node's tile is read whole and checked: a LAZ tile's header
 *  count and decoded points are the hierarchy's count, a binary tile is count times the
 *  schema's record size, every point finite and inside its cube. Colours at 16 bits (Red,
 *  Green, Blue as they are), Intensity and Classification where the schema has them. Errors:
 *  BadInput `FILE: where: what` (`ept.json: bounds: not a cube`, `TILE: node D-X-Y-Z: what`);
 *  a URL's failed read its own. */
Result<std::unique_ptr<LodSource>> openEpt(const std::string& path,
                                           const SourceOptions& options = {});

/** Whether path names an EPT dataset (it ends in ept.json). */
bool isEptPath(const std::string& path);

/** A store (by its magic), an EPT dataset (a path ending in ept.json: openEpt) or a COPC file
 *  (any other file), opened in place; path may be an http:// or https:// URL (openUrl with
 *  options.http). */
Result<std::unique_ptr<LodSource>> openSource(const std::filesystem::path& path,
                                              const SourceOptions& options = {});

/** A store or a COPC file over bytes already open (an EPT dataset is several files: openEpt). */
Result<std::unique_ptr<LodSource>> openSource(std::shared_ptr<const ByteSource> bytes,
                                              const SourceOptions& options = {});

/** The bytes of a local path or a URL. */
Result<std::shared_ptr<const ByteSource>> openBytes(const std::filesystem::path& path,
                                                    const HttpSettings& http = {});

}  // namespace pcvr::cloud
