#pragma once
// The format readers behind openReader(); each opens its file, parses and validates the header.

#include "cloud/io/Reader.h"
#include "core/ByteSource.h"

#include <memory>

namespace pcvr::cloud::detail {

/** LAS; reads of many points are read and decoded in parts on up to `threads` threads (0: one per
 *  core, up to 4; 1: on the calling thread); the points do not depend on the count. */
Result<std::unique_ptr<PointReader>> openLas(const std::filesystem::path& file,
                                             unsigned threads = 0);
/** The same over any bytes (a URL); a LASzip-compressed file goes to openLaz. */
Result<std::unique_ptr<PointReader>> openLas(std::shared_ptr<const ByteSource> bytes,
                                             unsigned threads = 0);
/** LAZ and COPC; chunks are decoded ahead on up to `threads` threads (0: one per core, up to 8;
 *  1: on the calling thread). */
Result<std::unique_ptr<PointReader>> openLaz(const std::filesystem::path& file,
                                             unsigned threads = 0);
/** The same over any bytes (a buffer, a URL). */
Result<std::unique_ptr<PointReader>> openLaz(std::shared_ptr<const ByteSource> bytes,
                                             unsigned threads = 0);
/** E57; each scan's records are decoded in runs on up to `threads` threads (0: one per core, up
 *  to 8; 1: on the calling thread); the points and their order do not depend on the count. */
Result<std::unique_ptr<PointReader>> openE57(const std::filesystem::path& file,
                                             unsigned threads = 0);
Result<std::unique_ptr<PointReader>> openPly(const std::filesystem::path& file);
Result<std::unique_ptr<PointReader>> openPts(const std::filesystem::path& file);
Result<std::unique_ptr<PointReader>> openPtx(const std::filesystem::path& file);
Result<std::unique_ptr<PointReader>> openXyz(const std::filesystem::path& file);

}  // namespace pcvr::cloud::detail
