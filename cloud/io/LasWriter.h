#pragma once
// Writes LAS 1.2 or 1.4 files, uncompressed or (formats 6-8) LAZ, from PointChunks or raw
// records, crash safe: the points go to a temporary file that close() renames into place.

#include "cloud/io/Points.h"
#include "core/AtomicFile.h"
#include "core/Result.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace pcvr::cloud {

/** How a LAS file is written. */
struct LasWriteOptions {
    std::string version = "1.4";  ///< "1.2" (point formats 0-3) or "1.4" (point formats 0-10)
    int pointFormat = 7;          ///< LAS point data record format
    glm::dvec3 scale{0.001};      ///< metres (file units) per integer step, per axis; 1e-12 to 1e6
    glm::dvec3 offset{0.0};       ///< added after scaling; choose it near the data (scene origin)
    bool wktCrs = false;          ///< write crsWkt as an OGC WKT VLR (LASF_Projection 2112)
    std::string crsWkt;           ///< the coordinate reference system as WKT, when wktCrs
    /** LAZ: the points compressed with LASzip's layered compressor (LAS 1.4, formats 6-8 only)
     *  in chunks of chunkPoints, readable by LASzip, laz-perf, PDAL and pcvr. */
    bool compressed = false;
    std::uint32_t chunkPoints = 50000;  ///< compressed: points per chunk (LASzip's default), >= 1
};

/** Streams points into a LAS file. Coordinates are stored as round((p - offset) / scale) in int32,
 *  so a read-back is within scale/2 of what was written. Attributes the point format lacks are
 *  dropped; attributes the format has but a chunk lacks are written as 0. Not thread-safe. */
class LasWriter {
  public:
    /** Opens "<file>.partial" for writing (core/AtomicFile.h). BadInput for options the writer
     * cannot honour (unknown version, format not in that version, unusable scale or offset, empty
     * or oversized WKT); Other when the partial file cannot be created or another writer is writing
     * file. */
    static Result<std::unique_ptr<LasWriter>> create(const std::filesystem::path& file,
                                                     const LasWriteOptions& options);

    /** Appends the points of a chunk. BadInput naming the point (its index in this writer's
     *  output, "point N") when a coordinate does not fit int32 with the scale and offset or a
     *  value does not fit the format's field (return numbers above 7 or classes above 31 in
     *  formats 0-5, return numbers above 15 in 6-10); nothing of that chunk is written then and
     *  the writer stays usable. Other on an I/O error, after which the writer is unusable. */
    Status write(const PointChunk& points);

    /** Appends n records of the writer's point format as a LAS file stores them (every byte
     *  kept: scanner channel, flags, scan angle, user data, point source), for copies between
     *  files; counts and bounds are taken from them. BadInput for a return number the format
     *  cannot hold; Other on an I/O error. */
    Status writeRecords(const unsigned char* records, std::size_t n);

    /** Writes the final header (point counts, points per return, bounds of the stored points),
     *  syncs and renames the partial file to the target, replacing it. Call once. */
    Status close();

    /** Without a successful close(), removes the partial file: nothing of the write is left. */
    ~LasWriter();

    LasWriter(const LasWriter&) = delete;
    LasWriter& operator=(const LasWriter&) = delete;

    /** Points written so far. */
    std::uint64_t pointCount() const { return mCount; }

  private:
    LasWriter(AtomicFile out, const LasWriteOptions& options);
    std::vector<unsigned char> headerBytes() const;
    Status ioError(const std::string& what);
    // Counts, bounds and returns of records, then written (or kept for the next LAZ chunk).
    Status append(const unsigned char* records, std::size_t n);
    // Encodes the first `points` pending records as one LAZ chunk and writes it.
    Status writeChunk(std::size_t points);

    AtomicFile mOut;
    LasWriteOptions mOptions;
    int mMinor;
    std::size_t mRecordLength;
    std::uint32_t mHeaderSize;
    std::uint32_t mPointOffset = 0;
    std::uint64_t mCount = 0;
    std::array<std::uint64_t, 15> mByReturn{};
    glm::ivec3 mRawMin{0};
    glm::ivec3 mRawMax{0};
    std::vector<unsigned char> mBuffer;
    struct Laz;  ///< compressed: the codec, records not yet in a chunk, the chunks written
    std::unique_ptr<Laz> mLaz;
    bool mFailed = false;
    bool mClosed = false;
};

}  // namespace pcvr::cloud
