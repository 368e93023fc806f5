// LAS 1.0-1.4 reader, point formats 0-10, uncompressed. The header is validated against the file
// size before anything is allocated; points are then streamed in blocks of bounded size and decoded
// from a byte buffer, one tight loop per attribute.

#include "cloud/io/detail/FileCheck.h"
#include "cloud/io/detail/LasCrs.h"
#include "cloud/io/detail/LasFormat.h"
#include "cloud/io/detail/LasHeader.h"
#include "cloud/io/detail/Readers.h"
#include "core/Log.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <system_error>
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

class LasReader final : public PointReader {
  public:
    LasReader(std::string name, std::ifstream in, CloudHeader header, LasLayout layout)
        : mName(std::move(name)),
          mIn(std::move(in)),
          mHeader(std::move(header)),
          mLayout(layout),
          mBlockRecords(std::max<std::size_t>(1, kBlockBytes / layout.recordLength)) {}

    const CloudHeader& header() const override { return mHeader; }

    Result<std::size_t> read(PointChunk& out, std::size_t maxPoints) override {
        if (mError) return *mError;
        out.reset(mHeader.attributes);
        const std::uint64_t left = mLayout.count - mRead;
        const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(maxPoints, left));
        if (n == 0) return std::size_t{0};
        resize(out, n);
        if (mRead == 0) mIn.seekg(static_cast<std::streamoff>(mLayout.pointOffset));
        for (std::size_t done = 0; done < n;) {
            const std::size_t records = std::min(mBlockRecords, n - done);
            const std::size_t bytes = records * mLayout.recordLength;
            mBuffer.resize(bytes);
            mIn.read(reinterpret_cast<char*>(mBuffer.data()), static_cast<std::streamsize>(bytes));
            const auto got = static_cast<std::size_t>(mIn.gcount());
            if (got != bytes) {
                const std::uint64_t record = mRead + done + got / mLayout.recordLength;
                mError = badInputAt(mName, mLayout.pointOffset + record * mLayout.recordLength,
                                    "point data ends inside record " + std::to_string(record) +
                                        " of " + std::to_string(mLayout.count) +
                                        " (file truncated while reading?)");
                return *mError;
            }
            decode(out, done, records);
            done += records;
        }
        mRead += n;
        return n;
    }

  private:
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
    void decode(PointChunk& out, std::size_t at, std::size_t records) const {
        const unsigned char* base = mBuffer.data();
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
    std::ifstream mIn;
    CloudHeader mHeader;
    LasLayout mLayout;
    std::size_t mBlockRecords;
    std::uint64_t mRead = 0;
    std::vector<unsigned char> mBuffer;
    std::optional<Error> mError;
};

}  // namespace

Result<std::unique_ptr<PointReader>> openLas(const std::filesystem::path& file) {
    const std::string name = file.string();
    std::error_code ec;
    const std::uint64_t fileSize = std::filesystem::file_size(file, ec);
    if (ec) return Error{ErrorKind::BadInput, name, "", "cannot read file: " + ec.message()};
    std::ifstream in(file, std::ios::binary);
    if (!in) return openError(name);

    auto parsed = las::readHeader(in, name, fileSize, "LAS");
    if (!parsed) return parsed.error();
    const las::Header& h = *parsed;
    // A LASzip-compressed file is read as LAZ, whatever its name says.
    if (h.compressed) return openLaz(file);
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
    in.clear();

    return std::unique_ptr<PointReader>(
        std::make_unique<LasReader>(name, std::move(in), std::move(header), layout));
}

}  // namespace pcvr::cloud::detail
