// LAS 1.0-1.4 reader, point formats 0-10, uncompressed. The header is validated against the file
// size before anything is allocated; points are then streamed in blocks of bounded size and decoded
// from a byte buffer, one tight loop per attribute. A read of many points is cut into parts read
// (pread) and decoded on several threads: the kernel's copy out of the page cache, not the
// decoding, is most of a LAS read's time, and it runs on the thread that asks for it. The bytes
// come through a ByteSource: a local file (pread) or a URL (a range request per block, so the
// parts of one read are that many requests in flight).

#include "cloud/io/detail/DecodePool.h"
#include "cloud/io/detail/LasCrs.h"
#include "cloud/io/detail/LasFormat.h"
#include "cloud/io/detail/LasHeader.h"
#include "cloud/io/detail/Readers.h"
#include "core/ByteSource.h"
#include "core/Log.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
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

// Bytes of point records read per block: large enough that the system call cost vanishes, small
// enough to stay in cache while the attribute loops run over it.
constexpr std::size_t kBlockBytes = std::size_t{1} << 20;

/** Everything the header says that the point loop needs. */
struct LasLayout {
    las::PointLayout fields{};
    std::size_t recordLength = 0;
    std::uint64_t pointOffset = 0;
    std::uint64_t count = 0;
    glm::dvec3 scale{1.0};
    glm::dvec3 offset{0.0};
};

// Reads of fewer points than this stay on the calling thread: a thread hand-off costs more.
constexpr std::size_t kMinPartPoints = std::size_t{1} << 14;

class LasReader final : public PointReader {
  public:
    LasReader(std::shared_ptr<const ByteSource> bytes, CloudHeader header, LasLayout layout,
              unsigned threads)
        : mName(bytes->name()),
          mBytes(std::move(bytes)),
          mHeader(std::move(header)),
          mLayout(layout),
          mBlockRecords(std::max<std::size_t>(1, kBlockBytes / layout.recordLength)),
          mThreads(std::max(1u, threads)),
          mBuffers(mThreads) {}
    ~LasReader() override {
        mPool.reset();  // its threads end before the bytes go
    }
    LasReader(const LasReader&) = delete;
    LasReader& operator=(const LasReader&) = delete;

    const CloudHeader& header() const override { return mHeader; }

    Result<std::size_t> read(PointChunk& out, std::size_t maxPoints) override {
        if (mError) return *mError;
        out.reset(mHeader.attributes);
        const std::uint64_t left = mLayout.count - mRead;
        const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(maxPoints, left));
        if (n == 0) return std::size_t{0};
        resize(out, n);
        // Parts of whole blocks, the first on this thread and the others on the pool; each
        // writes its own range of out. The first part that fails names the error, as a read
        // in one piece would.
        const std::size_t parts =
            std::min<std::size_t>(mThreads, std::max<std::size_t>(1, n / kMinPartPoints));
        const std::size_t blocks = (n + mBlockRecords - 1) / mBlockRecords;
        const std::size_t perPart = (blocks + parts - 1) / parts * mBlockRecords;
        std::vector<std::future<std::optional<Error>>> others;
        if (parts > 1 && !mPool)
            mPool = std::make_unique<DecodePool<std::optional<Error>>>(mThreads - 1);
        for (std::size_t part = 1; part < parts; ++part) {
            const std::size_t from = std::min(n, part * perPart);
            const std::size_t to = std::min(n, from + perPart);
            others.push_back(mPool->submit(std::packaged_task<std::optional<Error>()>(
                [this, &out, from, to, part] { return readPart(out, from, to, mBuffers[part]); })));
        }
        std::optional<Error> error = readPart(out, 0, std::min(n, perPart), mBuffers[0]);
        for (auto& f : others) {
            std::optional<Error> e = f.get();
            if (!error) error = std::move(e);
        }
        if (error) {
            mError = std::move(error);
            return *mError;
        }
        mRead += n;
        return n;
    }

  private:
    /** Points [from, to) of this read (counted from mRead) into out, through buffer. */
    std::optional<Error> readPart(PointChunk& out, std::size_t from, std::size_t to,
                                  std::vector<unsigned char>& buffer) const {
        for (std::size_t done = from; done < to;) {
            const std::size_t records = std::min(mBlockRecords, to - done);
            const std::size_t bytes = records * mLayout.recordLength;
            buffer.resize(bytes);
            const std::uint64_t first = mRead + done;
            const std::uint64_t at = mLayout.pointOffset + first * mLayout.recordLength;
            if (Status read = mBytes->read(at, buffer.data(), bytes); !read) {
                // A URL's range that did not come is its own error (URL and range); bytes that
                // end early (badInputAt: "byte N", where they end) mean the file was cut while
                // it was read.
                if (read.error().kind != ErrorKind::BadInput) return read.error();
                unsigned long long end = at;
                std::sscanf(read.error().where.c_str(), "byte %llu", &end);
                const std::uint64_t record = std::clamp<std::uint64_t>(
                    (end - mLayout.pointOffset) / mLayout.recordLength, first, first + records - 1);
                return badInputAt(mName, mLayout.pointOffset + record * mLayout.recordLength,
                                  "point data ends inside record " + std::to_string(record) +
                                      " of " + std::to_string(mLayout.count) +
                                      " (file truncated while reading?)");
            }
            decode(out, buffer.data(), done, records);
            done += records;
        }
        return std::nullopt;
    }

    void resize(PointChunk& out, std::size_t n) const {
        out.position.resize(n);
        out.intensity.resize(n);
        out.returnNumber.resize(n);
        out.numberOfReturns.resize(n);
        out.classification.resize(n);
        if (out.has(kGpsTime)) out.gpsTime.resize(n);
        if (out.has(kRgb)) out.rgb.resize(n);
        if (out.has(kNir)) out.nir.resize(n);
    }

    // One loop per attribute over the block: each loop has a fixed stride and no branches, so the
    // compiler keeps it tight; the block is still in cache for the later loops.
    void decode(PointChunk& out, const unsigned char* base, std::size_t at,
                std::size_t records) const {
        const std::size_t stride = mLayout.recordLength;
        const las::PointLayout& f = mLayout.fields;
        const glm::dvec3 s = mLayout.scale;
        const glm::dvec3 o = mLayout.offset;

        glm::dvec3* pos = out.position.data() + at;
        for (std::size_t i = 0; i < records; ++i) {
            const unsigned char* r = base + i * stride;
            std::int32_t xyz[3];
            std::memcpy(xyz, r, sizeof xyz);
            pos[i] = glm::dvec3(xyz[0] * s.x + o.x, xyz[1] * s.y + o.y, xyz[2] * s.z + o.z);
        }
        std::uint16_t* intensity = out.intensity.data() + at;
        for (std::size_t i = 0; i < records; ++i)
            intensity[i] = load<std::uint16_t>(base + i * stride + las::kIntensity);

        std::uint8_t* ret = out.returnNumber.data() + at;
        std::uint8_t* num = out.numberOfReturns.data() + at;
        std::uint8_t* cls = out.classification.data() + at;
        if (f.extended) {
            for (std::size_t i = 0; i < records; ++i) {
                const unsigned char* r = base + i * stride;
                ret[i] = r[las::kReturnByte] & 0x0F;
                num[i] = r[las::kReturnByte] >> 4;
                cls[i] = r[las::kExtendedClassification];
            }
        } else {
            // The top three bits of the legacy class byte are the synthetic, key-point and
            // withheld flags, not part of the class.
            for (std::size_t i = 0; i < records; ++i) {
                const unsigned char* r = base + i * stride;
                ret[i] = r[las::kReturnByte] & 0x07;
                num[i] = (r[las::kReturnByte] >> 3) & 0x07;
                cls[i] = r[las::kLegacyClassification] & 0x1F;
            }
        }
        if (f.gpsTime >= 0) {
            double* gps = out.gpsTime.data() + at;
            for (std::size_t i = 0; i < records; ++i)
                gps[i] = load<double>(base + i * stride + f.gpsTime);
        }
        if (f.rgb >= 0) {
            glm::u16vec3* rgb = out.rgb.data() + at;
            for (std::size_t i = 0; i < records; ++i) {
                std::uint16_t c[3];
                std::memcpy(c, base + i * stride + f.rgb, sizeof c);
                rgb[i] = glm::u16vec3(c[0], c[1], c[2]);
            }
        }
        if (f.nir >= 0) {
            std::uint16_t* nir = out.nir.data() + at;
            for (std::size_t i = 0; i < records; ++i)
                nir[i] = load<std::uint16_t>(base + i * stride + f.nir);
        }
    }

    std::string mName;
    std::shared_ptr<const ByteSource> mBytes;
    CloudHeader mHeader;
    LasLayout mLayout;
    std::size_t mBlockRecords;
    unsigned mThreads;
    std::vector<std::vector<unsigned char>> mBuffers;  // one per part
    std::uint64_t mRead = 0;
    std::optional<Error> mError;
    std::unique_ptr<DecodePool<std::optional<Error>>> mPool;
};

}  // namespace

Result<std::unique_ptr<PointReader>> openLas(const std::filesystem::path& file, unsigned threads) {
    auto bytes = openFileBytes(file);
    if (!bytes) return bytes.error();
    return openLas(std::move(bytes).value(), threads);
}

Result<std::unique_ptr<PointReader>> openLas(std::shared_ptr<const ByteSource> bytes,
                                             unsigned threads) {
    const std::string name = bytes->name();
    const std::uint64_t fileSize = bytes->size();
    ByteSourceStream in(bytes, 4096);

    auto parsed = las::readHeader(in, name, fileSize, "LAS");
    // A URL's range that did not come is its own error, not damage of the file.
    if (in.lastError() && in.lastError()->kind != ErrorKind::BadInput) return *in.lastError();
    if (!parsed) return parsed.error();
    const las::Header& h = *parsed;
    // A LASzip-compressed file is read as LAZ, whatever its name says.
    if (h.compressed) return openLaz(std::move(bytes));
    const las::PointLayout& fields = las::kLayouts[h.format];
    const std::uint64_t capacity = (fileSize - h.pointOffset) / h.recordLength;
    if (h.count > capacity)
        return badInputAt(name, h.countAt,
                          "header declares " + std::to_string(h.count) + " points of " +
                              std::to_string(h.recordLength) +
                              " bytes, but the file holds at most " + std::to_string(capacity) +
                              " after byte " + std::to_string(h.pointOffset));
    LasLayout layout;
    layout.scale = h.scale;
    layout.offset = h.offset;
    layout.fields = fields;
    layout.recordLength = h.recordLength;
    layout.pointOffset = h.pointOffset;
    layout.count = h.count;

    CloudHeader header;
    header.format = "LAS";
    header.version = h.version;
    header.pointFormat = h.format;
    header.declaredPoints = h.count;
    header.attributes = kIntensity | kReturnNumber | kNumberOfReturns | kClassification;
    if (fields.gpsTime >= 0) header.attributes |= kGpsTime;
    if (fields.rgb >= 0) header.attributes |= kRgb;
    if (fields.nir >= 0) header.attributes |= kNir;
    header.declaredColorDepth = 0;

    header.headerBounds = h.bounds;

    readLasCrs(in, name, std::span<const unsigned char>(h.bytes.data(), h.headBytes), h.headerSize,
               h.pointOffset, fileSize, header);
    if (in.lastError() && in.lastError()->kind != ErrorKind::BadInput) return *in.lastError();
    // More than a few threads buy nothing: they share the memory bus the copy is bound by.
    if (threads == 0) threads = std::clamp(std::thread::hardware_concurrency(), 1u, 4u);
    return std::unique_ptr<PointReader>(
        std::make_unique<LasReader>(std::move(bytes), std::move(header), layout, threads));
}

}  // namespace pcvr::cloud::detail
