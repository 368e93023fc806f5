#include "cloud/io/LasWriter.h"

#include "cloud/io/detail/LasFormat.h"
#include "cloud/io/detail/LasWrite.h"
#include "cloud/io/detail/LazCodec.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string_view>

namespace pcvr::cloud {
namespace {

namespace las = detail::las;
using las::store;
using las::toString;

// Records are encoded and written in blocks of this many bytes, so a chunk of any size costs a
// bounded buffer.
constexpr std::size_t kBlockBytes = std::size_t{1} << 20;

}  // namespace

struct LasWriter::Laz {
    detail::laz::Laszip laszip;
    std::vector<unsigned char> pending;  ///< records not yet in a chunk
    std::vector<unsigned char> chunk;    ///< the chunk being written
    std::vector<detail::laz::ChunkEntry> chunks;
    std::uint64_t written = 0;  ///< bytes of the file so far
};

LasWriter::~LasWriter() = default;

Result<std::unique_ptr<LasWriter>> LasWriter::create(const std::filesystem::path& file,
                                                     const LasWriteOptions& options) {
    const std::string name = file.string();
    int maxFormat = 0;
    if (options.version == "1.2")
        maxFormat = 3;
    else if (options.version == "1.4")
        maxFormat = las::kMaxPointFormat;
    else
        return badInput(name, "",
                        "LAS version '" + options.version + "' cannot be written (1.2 or 1.4)");
    if (options.pointFormat < 0 || options.pointFormat > maxFormat)
        return badInput(name, "",
                        "point format " + std::to_string(options.pointFormat) +
                            " cannot be written in LAS " + options.version + " (0-" +
                            std::to_string(maxFormat) + ")");
    for (int a = 0; a < 3; ++a) {
        if (!las::validScale(options.scale[a]))
            return badInput(name, "",
                            "scale " + toString(options.scale[a]) +
                                " is not a usable scale (positive, 1e-12 to 1e6)");
        if (!las::validOffset(options.offset[a]))
            return badInput(name, "",
                            "offset " + toString(options.offset[a]) +
                                " is not finite or absurdly large (|offset| > 1e15)");
    }
    if (options.compressed &&
        (options.version != "1.4" || options.pointFormat < 6 || options.pointFormat > 8))
        return badInput(name, "",
                        "LAZ is written for LAS 1.4 point formats 6, 7 and 8, not " +
                            options.version + " format " + std::to_string(options.pointFormat));
    if (options.compressed && (options.chunkPoints == 0 || options.chunkPoints > (1u << 24)))
        return badInput(name, "",
                        "LAZ chunks of " + std::to_string(options.chunkPoints) +
                            " points cannot be written (1 to 16777216)");
    if (options.wktCrs && (options.crsWkt.empty() ||
                           options.crsWkt.size() + 1 > std::numeric_limits<std::uint16_t>::max()))
        return badInput(name, "", "the WKT of the CRS must hold 1 to 65534 characters");

    auto out = AtomicFile::create(file);
    if (!out) return out.error();

    std::unique_ptr<LasWriter> writer(new LasWriter(std::move(out).value(), options));
    // The header is written now as a placeholder so that points can follow; close() rewrites it.
    std::ostream& stream = writer->mOut.stream();
    const std::vector<unsigned char> header = writer->headerBytes();
    stream.write(reinterpret_cast<const char*>(header.data()),
                 static_cast<std::streamsize>(header.size()));
    auto put = [&stream](const std::vector<unsigned char>& bytes) {
        stream.write(reinterpret_cast<const char*>(bytes.data()),
                     static_cast<std::streamsize>(bytes.size()));
    };
    if (options.wktCrs)
        put(las::vlrBytes(las::kProjectionUserId, las::kWktId, "OGC WKT coordinate system",
                          las::wktPayload(options.crsWkt)));
    if (options.compressed) {
        put(las::vlrBytes(detail::laz::kLaszipUserId, detail::laz::kLaszipRecordId,
                          "by laszip of pcvr", detail::laz::laszipBytes(writer->mLaz->laszip)));
        // The chunk table's offset, known at close().
        const unsigned char unknown[8] = {};
        stream.write(reinterpret_cast<const char*>(unknown), sizeof unknown);
    }
    if (!stream) return writer->ioError("cannot write the LAS header").error();
    return writer;
}

LasWriter::LasWriter(AtomicFile out, const LasWriteOptions& options)
    : mOut(std::move(out)),
      mOptions(options),
      mMinor(options.version == "1.4" ? 4 : 2),
      mRecordLength(static_cast<std::size_t>(las::kLayouts[options.pointFormat].minRecordLength)),
      mHeaderSize(static_cast<std::uint32_t>(las::minHeaderSize(mMinor))) {
    mPointOffset = mHeaderSize;
    if (options.wktCrs)
        mPointOffset += static_cast<std::uint32_t>(las::kVlrHeaderSize + options.crsWkt.size() + 1);
    if (options.compressed) {
        mLaz = std::make_unique<Laz>();
        mLaz->laszip =
            detail::laz::layeredFor(options.pointFormat, mRecordLength, options.chunkPoints);
        mPointOffset += static_cast<std::uint32_t>(las::kVlrHeaderSize +
                                                   detail::laz::laszipBytes(mLaz->laszip).size());
        mLaz->written = mPointOffset + 8;
    }
}

Status LasWriter::ioError(const std::string& what) {
    mFailed = true;
    return Error{ErrorKind::Other, mOut.partialPath().string(), "", what};
}

Status LasWriter::write(const PointChunk& points) {
    if (mClosed || mFailed)
        return Error{ErrorKind::Other, mOut.path().string(), "",
                     "LAS writer used after close or failure"};
    const las::PointLayout& f = las::kLayouts[mOptions.pointFormat];
    const std::size_t n = points.size();
    const std::string name = mOut.path().string();
    if (mMinor < 4 && mCount + n > std::numeric_limits<std::uint32_t>::max())
        return badInput(name, "point " + std::to_string(std::numeric_limits<std::uint32_t>::max()),
                        "LAS 1.2 holds at most 4294967295 points; write LAS 1.4");

    // Everything is checked before anything is written, so a rejected chunk leaves the file as
    // it was.
    static const char* kAxes[] = {"x", "y", "z"};
    const int maxReturn = f.extended ? 15 : 7;
    const bool hasRet = points.has(kReturnNumber);
    const bool hasNum = points.has(kNumberOfReturns);
    const bool hasCls = points.has(kClassification);
    for (std::size_t i = 0; i < n; ++i) {
        for (int a = 0; a < 3; ++a) {
            std::int32_t raw;
            if (!las::quantize(points.position[i][a], mOptions.offset[a], mOptions.scale[a], raw)) {
                const double reach = mOptions.scale[a] * 2147483647.0;
                return badInput(name, "point " + std::to_string(mCount + i),
                                std::string(kAxes[a]) + " = " + toString(points.position[i][a]) +
                                    " does not fit a 32-bit integer with scale " +
                                    toString(mOptions.scale[a]) + " and offset " +
                                    toString(mOptions.offset[a]) + " (range " +
                                    toString(mOptions.offset[a] - reach) + " to " +
                                    toString(mOptions.offset[a] + reach) + ")");
            }
        }
        if ((hasRet && points.returnNumber[i] > maxReturn) ||
            (hasNum && points.numberOfReturns[i] > maxReturn))
            return badInput(name, "point " + std::to_string(mCount + i),
                            "return number or count above " + std::to_string(maxReturn) +
                                " does not fit point format " +
                                std::to_string(mOptions.pointFormat));
        if (hasCls && !f.extended && points.classification[i] > 31)
            return badInput(name, "point " + std::to_string(mCount + i),
                            "class " + std::to_string(points.classification[i]) +
                                " does not fit point format " +
                                std::to_string(mOptions.pointFormat) + " (0-31; use 6-10)");
    }

    const std::size_t stride = mRecordLength;
    const std::size_t block = std::max<std::size_t>(1, kBlockBytes / stride);
    for (std::size_t start = 0; start < n; start += block) {
        const std::size_t records = std::min(block, n - start);
        mBuffer.resize(records * stride);
        las::fillRecords(points, start, records, mOptions.pointFormat, stride, mOptions.scale,
                         mOptions.offset, mBuffer.data());
        PCVR_TRY(append(mBuffer.data(), records));
    }
    return Ok{};
}

Status LasWriter::writeRecords(const unsigned char* records, std::size_t n) {
    if (mClosed || mFailed)
        return Error{ErrorKind::Other, mOut.path().string(), "",
                     "LAS writer used after close or failure"};
    const las::PointLayout& f = las::kLayouts[mOptions.pointFormat];
    const int maxReturn = f.extended ? 15 : 7;
    for (std::size_t i = 0; i < n; ++i) {
        const unsigned char b = records[i * mRecordLength + las::kReturnByte];
        const int ret = f.extended ? b & 15 : b & 7;
        if (ret > maxReturn)
            return badInput(mOut.path().string(), "point " + std::to_string(mCount + i),
                            "return number above " + std::to_string(maxReturn));
    }
    const std::size_t block = std::max<std::size_t>(1, kBlockBytes / mRecordLength);
    for (std::size_t start = 0; start < n; start += block)
        PCVR_TRY(append(records + start * mRecordLength, std::min(block, n - start)));
    return Ok{};
}

Status LasWriter::append(const unsigned char* records, std::size_t n) {
    const bool extended = las::kLayouts[mOptions.pointFormat].extended;
    for (std::size_t i = 0; i < n; ++i) {
        const unsigned char* r = records + i * mRecordLength;
        std::int32_t xyz[3];
        std::memcpy(xyz, r, sizeof xyz);
        const glm::ivec3 raw(xyz[0], xyz[1], xyz[2]);
        if (mCount + i == 0) {
            mRawMin = raw;
            mRawMax = raw;
        } else {
            mRawMin = glm::min(mRawMin, raw);
            mRawMax = glm::max(mRawMax, raw);
        }
        const unsigned ret = r[las::kReturnByte] & (extended ? 15 : 7);
        if (ret >= 1) ++mByReturn[ret - 1];
    }
    mCount += n;
    if (!mOptions.compressed) {
        const Status written =
            mOut.write(std::string_view(reinterpret_cast<const char*>(records), n * mRecordLength));
        if (!written) mFailed = true;
        return written;
    }
    mLaz->pending.insert(mLaz->pending.end(), records, records + n * mRecordLength);
    while (mLaz->pending.size() >= mOptions.chunkPoints * mRecordLength)
        PCVR_TRY(writeChunk(mOptions.chunkPoints));
    return Ok{};
}

Status LasWriter::writeChunk(std::size_t points) {
    Laz& z = *mLaz;
    z.chunk.clear();
    detail::laz::encodeChunk(z.laszip, mRecordLength, z.pending.data(), points, z.chunk);
    z.pending.erase(z.pending.begin(),
                    z.pending.begin() + static_cast<std::ptrdiff_t>(points * mRecordLength));
    z.chunks.push_back(
        {static_cast<std::uint32_t>(points), static_cast<std::uint32_t>(z.chunk.size())});
    z.written += z.chunk.size();
    const Status written =
        mOut.write(std::string_view(reinterpret_cast<const char*>(z.chunk.data()), z.chunk.size()));
    if (!written) mFailed = true;
    return written;
}

std::vector<unsigned char> LasWriter::headerBytes() const {
    las::WriteHeader h;
    h.minor = mMinor;
    h.pointFormat = mOptions.pointFormat;
    h.compressed = mOptions.compressed;
    h.recordLength = mRecordLength;
    h.pointOffset = mPointOffset;
    h.vlrCount = (mOptions.wktCrs ? 1u : 0u) + (mOptions.compressed ? 1u : 0u);
    h.wktCrs = mOptions.wktCrs;
    h.count = mCount;
    h.byReturn = mByReturn;
    h.scale = mOptions.scale;
    h.offset = mOptions.offset;
    h.rawMin = mRawMin;
    h.rawMax = mRawMax;
    return las::headerBytes(h);
}

Status LasWriter::close() {
    if (mClosed || mFailed)
        return Error{ErrorKind::Other, mOut.path().string(), "",
                     "LAS writer used after close or failure"};
    Status status = Ok{};
    if (mOptions.compressed) {
        // The last, shorter chunk, then the chunk table and its offset at the point data.
        if (!mLaz->pending.empty()) status = writeChunk(mLaz->pending.size() / mRecordLength);
        const std::uint64_t tableAt = mLaz->written;
        const std::vector<unsigned char> table = detail::laz::chunkTable(mLaz->chunks, false);
        if (status)
            status = mOut.write(
                std::string_view(reinterpret_cast<const char*>(table.data()), table.size()));
        unsigned char at[8];
        store<std::uint64_t>(at, tableAt);
        if (status) status = mOut.writeAt(at, sizeof at, mPointOffset);
    }
    const std::vector<unsigned char> header = headerBytes();
    if (status) status = mOut.writeAt(header.data(), header.size(), 0);
    if (status) status = mOut.commit();
    if (!status) {
        mFailed = true;
        return status;
    }
    mClosed = true;
    return Ok{};
}

}  // namespace pcvr::cloud
