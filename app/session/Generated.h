#pragma once
// Scene clouds generated on first use (`{"generate": {...}}` in a scene's clouds): a synthetic
// scan written and built into a LOD store in the user's cache, so bundled reference scenes need
// no data in the source tree and later runs reuse what the first one made.

#include "cloud/scan/SyntheticScan.h"
#include "core/Result.h"

#include <filesystem>

namespace pcvr::session {

/** pcvr's cache folder: $XDG_CACHE_HOME/pcvr, else $HOME/.cache/pcvr, else the system's
 *  temporary folder's pcvr-cache. */
std::filesystem::path cacheDir();

/** Where the store of a generated scan lives: cacheDir()/generated/KIND_POINTS_sSEED_X_Y_Z.pcvr
 *  (the same options give the same name, and the same points). */
std::filesystem::path generatedStorePath(const cloud::ScanOptions& scan);

/** Makes generatedStorePath(scan) if it is not there: writes the scan beside it (.las) and
 *  builds the store. Both appear atomically, so concurrent runs and interrupted ones never see
 *  a partial file. Errors are the generator's and builder's. */
Status ensureGenerated(const cloud::ScanOptions& scan);

}  // namespace pcvr::session
