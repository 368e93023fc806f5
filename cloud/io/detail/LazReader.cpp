// LAZ (LASzip-compressed LAS 1.0-1.4) and COPC reader. The LAS header is validated by the LAS
// reader's own parser (LasHeader.h); the LASzip VLR names the codec and the chunk size; the chunk
// table (found through the 8 bytes at the start of the point data) gives each chunk's bytes and,
// for variable chunks, its points. Chunks are read in file order and decoded ahead on worker
// threads, then turned into PointChunks with the same attribute rules as uncompressed LAS.

#include "cloud/io/detail/DecodePool.h"
#include "cloud/io/detail/LasCrs.h"
#include "cloud/io/detail/LasFormat.h"
#include "cloud/io/detail/LasHeader.h"
#include "cloud/io/detail/LazCoder.h"
#include "cloud/io/detail/LazFile.h"
#include "cloud/io/detail/Readers.h"
#include "core/Log.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <deque>
#include <future>
#include <memory>
#include <new>
#include <optional>
#include <span>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

namespace pcvr::cloud::detail {
namespace {

using las::load;
using las::toString;

// A chunk's decoded records are held whole; a chunk table claiming more points per chunk than
// this is taken as damaged rather than allocated (writers use 50,000; COPC nodes a few 100,000).
constexpr std::uint64_t kMaxChunkPoints = std::uint64_t{1} << 24;
// Chunks decoded ahead hold at most this many bytes of records together (beyond the one chunk
// that is always allowed), so that files of huge chunks do not multiply their memory by threads.
constexpr std::uint64_t kMaxAheadBytes = std::uint64_t{256} << 20;
constexpr char kCopcUserId[] = "copc";
constexpr std::uint16_t kCopcInfoId = 1;
constexpr std::size_t kCopcInfoSize = 160;
constexpr std::size_t kCopcEntrySize = 32;

bool readAt(std::istream& in, std::uint64_t offset, unsigned char* dst, std::size_t size) {
    in.clear();
    in.seekg(static_cast<std::streamoff>(offset));
    in.read(reinterpret_cast<char*>(dst), static_cast<std::streamsize>(size));
    return static_cast<std::size_t>(in.gcount()) == size;
}

bool userIdIs(const unsigned char* userId, const char* id) {
    char buf[17] = {};
    std::memcpy(buf, userId, 16);
    return std::strcmp(buf, id) == 0;
}

/** Decoded records of one chunk, or why it could not be decoded; bytes is the compressed
 *  buffer, handed back for reuse. */
struct Decoded {
    std::vector<unsigned char> records;
    std::vector<unsigned char> bytes;
    std::string error;
};

Decoded decode(const laz::Laszip& laszip, std::size_t recordLength,
               std::vector<unsigned char> bytes, std::vector<unsigned char> records,
               std::uint64_t points) {
    Decoded d;
    d.records = std::move(records);
    try {
        d.records.resize(static_cast<std::size_t>(points) * recordLength);
    } catch (const std::bad_alloc&) {
        d.error =
            "no memory to hold its " + std::to_string(points) + " points (a damaged chunk table?)";
        return d;
    }
    d.error = laz::decodeChunk(laszip, recordLength, bytes.data(), bytes.size(),
                               static_cast<std::size_t>(points), d.records.data());
    d.bytes = std::move(bytes);
    return d;
}

class LazReader final : public PointReader {
  public:
    LazReader(LazFile file, unsigned threads)
        : mName(file.bytes->name()),
          mBytes(std::move(file.bytes)),
          mHeader(std::move(file.header)),
          mLayout(file.layout),
          mLaszip(std::move(file.laszip)),
          mChunks(std::move(file.chunks)),
          mThreads(threads) {}

    const CloudHeader& header() const override { return mHeader; }

    Result<std::size_t> read(PointChunk& out, std::size_t maxPoints) override {
        if (mError) return *mError;
        out.reset(mHeader.attributes);
        std::size_t done = 0;
        while (done < maxPoints) {
            if (mAt == mRecordsPoints) {
                if (mNextChunk == mChunks.size()) break;
                if (auto e = nextChunk()) {
                    mError = *e;
                    return *mError;
                }
                continue;
            }
            const std::size_t n = std::min<std::size_t>(maxPoints - done, mRecordsPoints - mAt);
            append(out, mAt, n);
            mAt += n;
            done += n;
        }
        return done;
    }

  private:
    // Starts decoding chunks ahead until `mThreads` are in flight, then takes the oldest.
    std::optional<Error> nextChunk() {
        while (mPending.size() < std::max(1u, mThreads) && mIssued < mChunks.size()) {
            const Chunk& c = mChunks[mIssued];
            const std::uint64_t recordBytes = c.points * mLayout.recordLength;
            if (!mPending.empty() && mAheadBytes + recordBytes > kMaxAheadBytes) break;
            mAheadBytes += recordBytes;
            // Buffers of earlier chunks are reused: no page faults and zero fills per chunk.
            std::vector<unsigned char> bytes = spare(mSpareBytes);
            bytes.resize(static_cast<std::size_t>(c.bytes));
            if (Status read = mBytes->read(c.offset, bytes.data(), bytes.size()); !read) {
                if (read.error().kind != ErrorKind::BadInput) return read.error();
                return badInputAt(mName, c.offset,
                                  "chunk " + std::to_string(mIssued) + " of " +
                                      std::to_string(mChunks.size()) +
                                      ": the file ends inside the chunk (truncated?)");
            }
            std::packaged_task<Decoded()> job([this, bytes = std::move(bytes),
                                               records = spare(mSpareRecords),
                                               points = c.points]() mutable {
                return decode(mLaszip, mLayout.recordLength, std::move(bytes), std::move(records),
                              points);
            });
            if (mThreads <= 1 || mChunks.size() == 1) {
                mPending.push_back(job.get_future());
                job();
            } else {
                if (!mPool) mPool = std::make_unique<DecodePool<Decoded>>(mThreads);
                mPending.push_back(mPool->submit(std::move(job)));
            }
            ++mIssued;
        }
        Decoded d = mPending.front().get();
        mPending.pop_front();
        mAheadBytes -= mChunks[mNextChunk].points * mLayout.recordLength;
        const std::size_t index = mNextChunk++;
        if (!d.error.empty())
            return badInputAt(mName, mChunks[index].offset,
                              "chunk " + std::to_string(index) + " of " +
                                  std::to_string(mChunks.size()) + " is damaged: " + d.error);
        mSpareBytes.push_back(std::move(d.bytes));
        mSpareRecords.push_back(std::move(mRecords));
        mRecords = std::move(d.records);
        mRecordsPoints = static_cast<std::size_t>(mChunks[index].points);
        mAt = 0;
        return std::nullopt;
    }

    static std::vector<unsigned char> spare(std::vector<std::vector<unsigned char>>& pool) {
        if (pool.empty()) return {};
        std::vector<unsigned char> v = std::move(pool.back());
        pool.pop_back();
        return v;
    }

    void append(PointChunk& out, std::size_t from, std::size_t n) const {
        appendRecords(mLayout, mRecords.data() + from * mLayout.recordLength, n, out);
    }

    std::string mName;
    std::shared_ptr<const ByteSource> mBytes;
    CloudHeader mHeader;
    LazLayout mLayout;
    laz::Laszip mLaszip;
    std::vector<Chunk> mChunks;
    unsigned mThreads;
    std::deque<std::future<Decoded>> mPending;
    std::size_t mIssued = 0;
    std::uint64_t mAheadBytes = 0;  // records of the chunks in mPending     // chunks read from the
                                    // file and handed to a decoder
    std::size_t mNextChunk = 0;     // chunks taken from mPending
    std::vector<unsigned char> mRecords;
    std::vector<std::vector<unsigned char>> mSpareBytes, mSpareRecords;
    std::size_t mRecordsPoints = 0;
    std::size_t mAt = 0;
    std::optional<Error> mError;
    std::unique_ptr<DecodePool<Decoded>>
        mPool;  // last: its threads end before the state they read goes
};

/** What the VLRs (and EVLRs) hold that the reader needs. */
struct Vlrs {
    std::optional<laz::Laszip> laszip;
    std::uint64_t laszipAt = 0;
    std::optional<CopcInfo> copc;
    std::uint64_t copcAt = 0;
};

Result<Vlrs> readVlrs(std::istream& in, const std::string& name, std::uint64_t headerSize,
                      std::uint32_t vlrCount, std::uint64_t pointOffset) {
    Vlrs v;
    std::uint64_t at = headerSize;
    for (std::uint32_t i = 0; i < vlrCount; ++i) {
        std::array<unsigned char, las::kVlrHeaderSize> h{};
        if (at + h.size() > pointOffset || !readAt(in, at, h.data(), h.size())) {
            if (v.laszip) {
                logWarn(name + ": byte " + std::to_string(at) + ": VLR " + std::to_string(i) +
                        " of " + std::to_string(vlrCount) +
                        " runs past the point data; ignoring the rest");
                break;
            }
            return badInputAt(name, at,
                              "VLR " + std::to_string(i) + " of " + std::to_string(vlrCount) +
                                  " runs past the point data, before the LASzip VLR was found");
        }
        const auto id = load<std::uint16_t>(h.data() + las::kVlrRecordId);
        const std::size_t length = load<std::uint16_t>(h.data() + las::kVlrLength);
        const std::uint64_t body = at + h.size();
        const bool laszip =
            userIdIs(h.data() + las::kVlrUserId, laz::kLaszipUserId) && id == laz::kLaszipRecordId;
        const bool copc = userIdIs(h.data() + las::kVlrUserId, kCopcUserId) && id == kCopcInfoId;
        if (laszip || copc) {
            if (body + length > pointOffset)
                return badInputAt(name, at + las::kVlrLength,
                                  std::string(laszip ? "LASzip" : "COPC info") + " VLR of " +
                                      std::to_string(length) + " bytes runs past the point data");
            std::vector<unsigned char> data(length);
            if (!readAt(in, body, data.data(), data.size()))
                return Error{ErrorKind::Other, name, "", "read error in a VLR"};
            if (laszip) {
                laz::Laszip z;
                const std::string e = laz::parseLaszip(data.data(), data.size(), z);
                if (!e.empty()) return badInputAt(name, body, e);
                v.laszip = std::move(z);
                v.laszipAt = body;
            } else {
                if (length < kCopcInfoSize)
                    return badInputAt(name, at + las::kVlrLength,
                                      "COPC info VLR of " + std::to_string(length) +
                                          " bytes is shorter than its 160 bytes");
                CopcInfo c;
                const unsigned char* p = data.data();
                c.center = {load<double>(p), load<double>(p + 8), load<double>(p + 16)};
                c.halfSize = load<double>(p + 24);
                c.spacing = load<double>(p + 32);
                c.rootHierarchyOffset = load<std::uint64_t>(p + 40);
                c.rootHierarchySize = load<std::uint64_t>(p + 48);
                c.gpsTimeMin = load<double>(p + 56);
                c.gpsTimeMax = load<double>(p + 64);
                v.copc = c;
                v.copcAt = body;
            }
        }
        at = body + length;
    }
    return v;
}

// Walks the COPC hierarchy from its root page: entries (level, x, y, z, offset, bytes, points)
// whose point count -1 links a child page. Pages must lie inside the file and are visited once.
Status summariseCopc(std::istream& in, const std::string& name, std::uint64_t fileSize, CopcInfo& c,
                     std::vector<CopcEntry>& entries) {
    std::vector<std::pair<std::uint64_t, std::uint64_t>> pages{
        {c.rootHierarchyOffset, c.rootHierarchySize}};
    std::vector<std::uint64_t> seen;
    while (!pages.empty()) {
        const auto [offset, size] = pages.back();
        pages.pop_back();
        if (std::find(seen.begin(), seen.end(), offset) != seen.end()) continue;
        seen.push_back(offset);
        if (offset > fileSize || size > fileSize - offset || size % kCopcEntrySize != 0)
            return badInputAt(name, offset,
                              "COPC hierarchy page of " + std::to_string(size) +
                                  " bytes does not fit the file or is not a whole number of "
                                  "32-byte entries");
        std::vector<unsigned char> page(static_cast<std::size_t>(size));
        if (!readAt(in, offset, page.data(), page.size()))
            return Error{ErrorKind::Other, name, "", "read error in the COPC hierarchy"};
        ++c.hierarchyPages;
        for (std::size_t e = 0; e < page.size(); e += kCopcEntrySize) {
            const unsigned char* p = page.data() + e;
            const auto level = load<std::int32_t>(p);
            const auto at = load<std::uint64_t>(p + 16);
            const auto bytes = load<std::int32_t>(p + 24);
            const auto points = load<std::int32_t>(p + 28);
            if (points == -1) {
                if (bytes < 0)
                    return badInputAt(
                        name, offset + e,
                        "COPC hierarchy entry links a page of " + std::to_string(bytes) + " bytes");
                pages.emplace_back(at, static_cast<std::uint64_t>(bytes));
            } else if (points > 0) {
                if (bytes <= 0)
                    return badInputAt(name, offset + e,
                                      "COPC hierarchy entry of " + std::to_string(points) +
                                          " points has " + std::to_string(bytes) + " bytes");
                if (at > fileSize || static_cast<std::uint64_t>(bytes) > fileSize - at)
                    return badInputAt(name, offset + e,
                                      "COPC hierarchy entry's chunk of " + std::to_string(bytes) +
                                          " bytes at byte " + std::to_string(at) +
                                          " does not fit the file");
                entries.push_back({level, load<std::int32_t>(p + 4), load<std::int32_t>(p + 8),
                                   load<std::int32_t>(p + 12), at,
                                   static_cast<std::uint32_t>(bytes),
                                   static_cast<std::uint32_t>(points)});
                ++c.nodes;
                c.nodePoints += static_cast<std::uint64_t>(points);
                c.maxLevel = std::max(c.maxLevel, static_cast<int>(level));
            }
        }
    }
    return Ok{};
}

std::string versionString(const laz::Laszip& z) {
    return std::to_string(z.versionMajor) + "." + std::to_string(z.versionMinor) + "r" +
           std::to_string(z.versionRevision);
}

// The chunk table: u32 version (0), u32 chunk count, then per chunk its point count (variable
// chunks only) and its byte count, each coded by one integer decompressor with the previous
// chunk's value as prediction.
Result<std::vector<Chunk>> readChunkTable(std::istream& in, const std::string& name,
                                          std::uint64_t fileSize, std::uint64_t pointOffset,
                                          const laz::Laszip& z, const LazLayout& layout) {
    std::vector<Chunk> chunks;
    if (layout.count == 0) return chunks;
    unsigned char b8[8];
    if (!readAt(in, pointOffset, b8, 8))
        return badInputAt(name, pointOffset,
                          "the file ends inside the chunk table offset at the start of the point "
                          "data");
    auto tableAt = load<std::int64_t>(b8);
    const std::uint64_t chunksStart = pointOffset + 8;
    if (tableAt == -1) {
        // Written to a stream that could not seek back: the offset is the file's last 8 bytes.
        if (fileSize < chunksStart + 8 || !readAt(in, fileSize - 8, b8, 8))
            return badInputAt(name, fileSize, "no chunk table offset at the end of the file");
        tableAt = load<std::int64_t>(b8);
    }
    if (tableAt < static_cast<std::int64_t>(chunksStart) ||
        static_cast<std::uint64_t>(tableAt) + 8 > fileSize)
        return badInputAt(name, pointOffset,
                          "chunk table offset " + std::to_string(tableAt) +
                              " lies outside the file's point data (" +
                              std::to_string(chunksStart) + " to " + std::to_string(fileSize) +
                              "; the file was truncated or its writer was interrupted)");
    const auto table = static_cast<std::uint64_t>(tableAt);
    unsigned char head[8];
    if (!readAt(in, table, head, 8))
        return badInputAt(name, table, "the file ends inside the chunk table");
    const auto version = load<std::uint32_t>(head);
    const auto count = load<std::uint32_t>(head + 4);
    if (version != 0)
        return badInputAt(name, table,
                          "chunk table version " + std::to_string(version) + " is unknown (0 is)");
    const bool variable = z.chunkSize == laz::kVariableChunkSize;
    std::uint64_t expected = 0;
    if (!variable) {
        expected = (layout.count + z.chunkSize - 1) / z.chunkSize;
        if (count != expected)
            return badInputAt(name, table + 4,
                              "chunk table lists " + std::to_string(count) + " chunks, but " +
                                  std::to_string(layout.count) + " points in chunks of " +
                                  std::to_string(z.chunkSize) + " make " +
                                  std::to_string(expected));
    } else if (count == 0 || count > layout.count) {
        return badInputAt(name, table + 4,
                          "chunk table lists " + std::to_string(count) + " chunks for " +
                              std::to_string(layout.count) + " points");
    }
    // Every chunk starts with one raw record, which bounds the count by the bytes before the table.
    if (count > (table - chunksStart) / layout.recordLength)
        return badInputAt(name, table + 4,
                          "chunk table lists " + std::to_string(count) + " chunks, more than the " +
                              std::to_string(table - chunksStart) +
                              " bytes of point data can hold");
    // Each entry takes a few bytes at most; read no more than the table can need.
    const std::uint64_t want = std::min<std::uint64_t>(fileSize - table - 8, 64 + 24ull * count);
    std::vector<unsigned char> bytes(static_cast<std::size_t>(want));
    if (!readAt(in, table + 8, bytes.data(), bytes.size()))
        return Error{ErrorKind::Other, name, "", "read error in the chunk table"};
    laz::ArithmeticDecoder dec(bytes.data(), bytes.size());
    laz::IntegerCoder ic(32, 2);
    chunks.resize(count);
    std::uint32_t lastPoints = 0, lastBytes = 0;
    std::uint64_t at = chunksStart, total = 0;
    for (std::uint32_t i = 0; i < count; ++i) {
        Chunk& c = chunks[i];
        if (variable) {
            lastPoints = static_cast<std::uint32_t>(
                ic.decompress(dec, static_cast<std::int32_t>(lastPoints), 0));
            c.points = lastPoints;
        } else {
            c.points = std::min<std::uint64_t>(z.chunkSize, layout.count - total);
        }
        lastBytes =
            static_cast<std::uint32_t>(ic.decompress(dec, static_cast<std::int32_t>(lastBytes), 1));
        c.bytes = lastBytes;
        c.offset = at;
        at += c.bytes;
        total += c.points;
        const std::string which =
            "chunk table entry " + std::to_string(i) + " of " + std::to_string(count);
        if (dec.overrun()) return badInputAt(name, table, which + ": the table is cut short");
        if (c.points == 0 || c.points > kMaxChunkPoints || total > layout.count)
            return badInputAt(name, table,
                              which + " gives chunk " + std::to_string(i) + " " +
                                  std::to_string(c.points) + " points (1 to " +
                                  std::to_string(kMaxChunkPoints) +
                                  " are readable, and all chunks together hold the header's " +
                                  std::to_string(layout.count) + ")");
        if (c.bytes < layout.recordLength || at > table)
            return badInputAt(name, table,
                              which + " gives chunk " + std::to_string(i) + " " +
                                  std::to_string(c.bytes) + " bytes at byte " +
                                  std::to_string(c.offset) +
                                  ", which does not fit between the point data and the table at "
                                  "byte " +
                                  std::to_string(table));
    }
    if (total != layout.count)
        return badInputAt(name, table,
                          "chunk table counts " + std::to_string(total) + " points, the header " +
                              std::to_string(layout.count));
    return chunks;
}

}  // namespace

void appendRecords(const LazLayout& layout, const unsigned char* records, std::size_t n,
                   PointChunk& out) {
    const std::size_t at = out.size();
    const std::size_t size = at + n;
    out.position.resize(size);
    out.intensity.resize(size);
    out.returnNumber.resize(size);
    out.numberOfReturns.resize(size);
    out.classification.resize(size);
    const las::PointLayout& f = layout.fields;
    if (f.gpsTime >= 0) out.gpsTime.resize(size);
    if (f.rgb >= 0) out.rgb.resize(size);
    if (f.nir >= 0) out.nir.resize(size);
    const std::size_t stride = layout.recordLength;
    const glm::dvec3 s = layout.scale;
    const glm::dvec3 o = layout.offset;
    for (std::size_t i = 0; i < n; ++i) {
        const unsigned char* r = records + i * stride;
        std::int32_t xyz[3];
        std::memcpy(xyz, r, sizeof xyz);
        out.position[at + i] =
            glm::dvec3(xyz[0] * s.x + o.x, xyz[1] * s.y + o.y, xyz[2] * s.z + o.z);
        out.intensity[at + i] = load<std::uint16_t>(r + las::kIntensity);
        if (f.extended) {
            out.returnNumber[at + i] = r[las::kReturnByte] & 0x0F;
            out.numberOfReturns[at + i] = r[las::kReturnByte] >> 4;
            out.classification[at + i] = r[las::kExtendedClassification];
        } else {
            out.returnNumber[at + i] = r[las::kReturnByte] & 0x07;
            out.numberOfReturns[at + i] = (r[las::kReturnByte] >> 3) & 0x07;
            out.classification[at + i] = r[las::kLegacyClassification] & 0x1F;
        }
        if (f.gpsTime >= 0) out.gpsTime[at + i] = load<double>(r + f.gpsTime);
        if (f.rgb >= 0) {
            std::uint16_t c[3];
            std::memcpy(c, r + f.rgb, sizeof c);
            out.rgb[at + i] = glm::u16vec3(c[0], c[1], c[2]);
        }
        if (f.nir >= 0) out.nir[at + i] = load<std::uint16_t>(r + f.nir);
    }
}

Result<LazFile> parseLaz(std::shared_ptr<const ByteSource> bytes) {
    const std::string name = bytes->name();
    const std::uint64_t fileSize = bytes->size();
    // Small blocks: over a URL, the header, the VLRs, the chunk table and the hierarchy are all
    // that opening fetches.
    ByteSourceStream in(bytes, 4096);

    auto parsed = las::readHeader(in, name, fileSize, "LAZ");
    if (!parsed) return parsed.error();
    const las::Header& hd = *parsed;
    const auto& h = hd.bytes;
    const std::size_t headBytes = hd.headBytes;
    const int minor = hd.minor;
    const std::string& version = hd.version;
    const std::size_t headerSize = hd.headerSize;
    const std::uint64_t pointOffset = hd.pointOffset;
    if (!hd.compressed)
        return badInputAt(name, las::kPointFormat,
                          "point format byte " + std::to_string(hd.formatByte) +
                              " lacks the LAZ compression bit (an uncompressed LAS file named "
                              ".laz?)");
    const int format = hd.format;
    const las::PointLayout& fields = las::kLayouts[format];
    const std::size_t recordLength = hd.recordLength;
    const std::uint64_t count = hd.count;
    LazLayout layout;
    layout.scale = hd.scale;
    layout.offset = hd.offset;
    layout.fields = fields;
    layout.recordLength = recordLength;
    layout.count = count;

    const std::uint32_t vlrCount = hd.vlrCount;
    auto vlrs = readVlrs(in, name, headerSize, vlrCount, pointOffset);
    if (!vlrs) return vlrs.error();
    if (!vlrs->laszip)
        return badInputAt(name, headerSize,
                          "no LASzip VLR (user id \"laszip encoded\", record 22204) among the " +
                              std::to_string(vlrCount) + " VLRs: not a LAZ file");
    const laz::Laszip& z = *vlrs->laszip;
    const std::string unsupported = laz::checkSupported(z, format, recordLength);
    if (!unsupported.empty()) return badInputAt(name, vlrs->laszipAt, unsupported);
    const bool chunked = z.compressor != laz::kCompressorPointwise;
    if (chunked && (z.chunkSize == 0 ||
                    (z.chunkSize != laz::kVariableChunkSize && z.chunkSize > kMaxChunkPoints)))
        return badInputAt(name, vlrs->laszipAt + 12,
                          "LASzip chunk size " + std::to_string(z.chunkSize) +
                              " is not readable (1 to " + std::to_string(kMaxChunkPoints) +
                              " points, or variable)");

    Result<std::vector<Chunk>> chunks = std::vector<Chunk>{};
    if (chunked) {
        chunks = readChunkTable(in, name, fileSize, pointOffset, z, layout);
        if (!chunks) return chunks.error();
    } else if (count > 0) {
        // LASzip 1.x: one stream of every point from the start of the point data to its end
        // (the EVLRs of LAS 1.4, else the end of the file), decoded as one chunk.
        std::uint64_t end = fileSize;
        const auto evlrStart = load<std::uint64_t>(h.data() + las::kEvlrStart);
        if (minor >= 4 && evlrStart > pointOffset && evlrStart < fileSize) end = evlrStart;
        if (count > kMaxChunkPoints)
            return badInputAt(name, las::kLegacyCount,
                              std::to_string(count) +
                                  " points in one unchunked LASzip 1.x stream: more than the " +
                                  std::to_string(kMaxChunkPoints) + " this reader holds at once");
        chunks->push_back({pointOffset, end - pointOffset, count});
    }

    CloudHeader header;
    header.format = "LAZ";
    header.version = version;
    header.pointFormat = format;
    header.declaredPoints = count;
    header.attributes = kIntensity | kReturnNumber | kNumberOfReturns | kClassification;
    if (fields.gpsTime >= 0) header.attributes |= kGpsTime;
    if (fields.rgb >= 0) header.attributes |= kRgb;
    if (fields.nir >= 0) header.attributes |= kNir;
    header.headerBounds = hd.bounds;
    // The CRS, its name and linear units, read as the LAS reader reads them.
    readLasCrs(in, name, std::span<const unsigned char>(h.data(), headBytes), headerSize,
               pointOffset, fileSize, header);

    LazInfo lazInfo;
    lazInfo.compressor = z.compressor == laz::kCompressorLayeredChunked ? "layered chunked"
                         : chunked                                      ? "pointwise chunked"
                                                                        : "pointwise";
    lazInfo.laszipVersion = versionString(z);
    lazInfo.chunkSize = !chunked                                 ? static_cast<std::uint32_t>(count)
                        : z.chunkSize == laz::kVariableChunkSize ? 0
                                                                 : z.chunkSize;
    lazInfo.chunks = chunks->size();
    for (const laz::Item& it : z.items)
        lazInfo.items.push_back(laz::itemName(it.type) + " v" + std::to_string(it.version));
    header.laz = std::move(lazInfo);
    LazFile out;
    if (vlrs->copc) {
        CopcInfo c = *vlrs->copc;
        PCVR_TRY(summariseCopc(in, name, fileSize, c, out.copcEntries));
        // Every point lies in one node: more in the hierarchy than the file holds is damage
        // (and would have the nodes' readers allocate for points that are not there).
        if (c.nodePoints > count)
            return badInput(name, "COPC hierarchy",
                            std::to_string(c.nodePoints) + " points in its nodes, " +
                                std::to_string(count) + " in the file");
        header.copc = c;
    }
    // A remote source's failed read is its own error (URL and range), not damage of the file.
    if (in.lastError() && in.lastError()->kind != ErrorKind::BadInput) return *in.lastError();
    out.bytes = std::move(bytes);
    out.header = std::move(header);
    out.layout = layout;
    out.laszip = z;
    out.chunks = std::move(*chunks);
    return out;
}

Result<std::unique_ptr<PointReader>> openLaz(const std::filesystem::path& file, unsigned threads) {
    auto bytes = openFileBytes(file);
    if (!bytes) return bytes.error();
    return openLaz(std::move(bytes).value(), threads);
}

Result<std::unique_ptr<PointReader>> openLaz(std::shared_ptr<const ByteSource> bytes,
                                             unsigned threads) {
    auto file = parseLaz(std::move(bytes));
    if (!file) return file.error();
    if (threads == 0) threads = std::clamp(std::thread::hardware_concurrency(), 1u, 8u);
    return std::unique_ptr<PointReader>(
        std::make_unique<LazReader>(std::move(file).value(), threads));
}

}  // namespace pcvr::cloud::detail
