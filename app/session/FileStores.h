#pragma once
// Stores of point cloud files too large to draw whole: built once, on first use, into the user's
// cache (or a folder the command line names), and reused while the file stays as it was.

#include "app/session/CloudUnits.h"
#include "core/Result.h"

#include <filesystem>
#include <optional>

namespace pcvr::session {

/** Where the store of file lives: DIR/STEM-PATH-VERSION.pcvr, DIR storeDir or else
 *  cacheDir()/stores. PATH (16 hex digits) is a hash of the file's absolute path; VERSION (16)
 *  of its size and modification time, the local frame (if any), the z scale (if not 1) and the
 *  store format version, so an edited or replaced file gets a new store. Error (Other) when the
 *  file cannot be stat'ed. */
Result<std::filesystem::path> fileStorePath(const std::filesystem::path& file,
                                            const std::filesystem::path& storeDir,
                                            const std::optional<geo::LocalFrame>& frame,
                                            double zScale = 1.0);

/** Makes store from file (its points moved into frame when given, else z times zScale) if store
 *  is not there yet, with progress on stderr. The store appears only when complete (the builder
 *  writes STORE.partial and renames it), so an interrupted build leaves nothing that a later run
 *  would take for a store. Once built, the other stores of the same file in its folder (earlier
 *  versions: same STEM-PATH) are removed. Errors are the reader's and the builder's; Other when
 *  DIR cannot be made. */
Status ensureFileStore(const std::filesystem::path& file, const std::filesystem::path& store,
                       const std::optional<geo::LocalFrame>& frame, double zScale = 1.0);

}  // namespace pcvr::session
