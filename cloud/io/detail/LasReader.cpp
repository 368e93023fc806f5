// LAS 1.0-1.4 reader, point formats 0-10, uncompressed. The header is validated against the file
// size before anything is allocated; points are then streamed in blocks of bounded size and decoded
// from a byte buffer, one tight loop per attribute.

#include "cloud/io/detail/FileCheck.h"
#include "cloud/io/detail/LasCrs.h"
#include "cloud/io/detail/LasFormat.h"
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

/** Reads size bytes at offset; false on a short read. */
bool readAt(std::ifstream& in, std::uint64_t offset, unsigned char* dst, std::size_t size) {
    in.clear();
    in.seekg(static_cast<std::streamoff>(offset));
    in.read(reinterpret_cast<char*>(dst), static_cast<std::streamsize>(size));
    return static_cast<std::size_t>(in.gcount()) == size;
}

}  // namespace

Result<std::unique_ptr<PointReader>> openLas(const std::filesystem::path& file) {
    const std::string name = file.string();
    std::error_code ec;
    const std::uint64_t fileSize = std::filesystem::file_size(file, ec);
    if (ec) return Error{ErrorKind::BadInput, name, "", "cannot read file: " + ec.message()};
    std::ifstream in(file, std::ios::binary);
    if (!in) return openError(name);

    std::array<unsigned char, las::kMaxHeaderSize> h{};
    const std::size_t headBytes =
        static_cast<std::size_t>(std::min<std::uint64_t>(fileSize, h.size()));
    if (!readAt(in, 0, h.data(), headBytes))
        return Error{ErrorKind::Other, name, "", "read error in the LAS header"};
    if (fileSize < las::kHeaderSize12)
        return badInputAt(name, fileSize,
                          "file ends inside the LAS header (" + std::to_string(las::kHeaderSize12) +
                              " bytes needed, " + std::to_string(fileSize) + " present)");
    if (std::memcmp(h.data() + las::kSignature, "LASF", 4) != 0)
        return badInputAt(name, las::kSignature, "not a LAS file (no LASF signature)");

    const int major = h[las::kVersionMajor];
    const int minor = h[las::kVersionMinor];
    if (major != 1 || minor > 4)
        return badInputAt(name, las::kVersionMajor,
                          "LAS version " + std::to_string(major) + "." + std::to_string(minor) +
                              " is not supported (1.0-1.4 are)");
    const std::string version = "1." + std::to_string(minor);

    const std::size_t headerSize = load<std::uint16_t>(h.data() + las::kHeaderSize);
    if (headerSize < las::minHeaderSize(minor))
        return badInputAt(name, las::kHeaderSize,
                          "header size " + std::to_string(headerSize) + " is smaller than the " +
                              std::to_string(las::minHeaderSize(minor)) + " bytes of LAS " +
                              version);
    if (headerSize > fileSize)
        return badInputAt(name, fileSize,
                          "file ends inside the LAS header (" + std::to_string(headerSize) +
                              " bytes declared at byte " + std::to_string(las::kHeaderSize) + ", " +
                              std::to_string(fileSize) + " present)");

    const std::uint64_t pointOffset = load<std::uint32_t>(h.data() + las::kOffsetToPoints);
    if (pointOffset < headerSize)
        return badInputAt(name, las::kOffsetToPoints,
                          "offset to point data " + std::to_string(pointOffset) +
                              " lies inside the " + std::to_string(headerSize) + "-byte header");
    if (pointOffset > fileSize)
        return badInputAt(name, las::kOffsetToPoints,
                          "offset to point data " + std::to_string(pointOffset) +
                              " lies beyond the end of the file (" + std::to_string(fileSize) +
                              " bytes)");

    const std::uint8_t formatByte = h[las::kPointFormat];
    // Bits 7 and 6 flag LASzip compression: a LAZ file, whatever its name says.
    if (formatByte & 0xC0) return openLaz(file);
    if (formatByte > las::kMaxPointFormat)
        return badInputAt(
            name, las::kPointFormat,
            "unknown point data format " + std::to_string(formatByte) + " (0-10 are defined)");
    const las::PointLayout& fields = las::kLayouts[formatByte];

    const std::size_t recordLength = load<std::uint16_t>(h.data() + las::kRecordLength);
    if (recordLength < static_cast<std::size_t>(fields.minRecordLength))
        return badInputAt(name, las::kRecordLength,
                          "point record length " + std::to_string(recordLength) +
                              " is shorter than the " + std::to_string(fields.minRecordLength) +
                              " bytes of point format " + std::to_string(formatByte));

    static const char* kAxes[] = {"x", "y", "z"};
    LasLayout layout;
    for (int a = 0; a < 3; ++a) {
        const std::size_t at = las::kScale + 8 * static_cast<std::size_t>(a);
        const double s = load<double>(h.data() + at);
        if (!las::validScale(s))
            return badInputAt(name, at,
                              std::string(kAxes[a]) + " scale " + toString(s) +
                                  " is not a usable scale (positive, 1e-12 to 1e6)");
        layout.scale[a] = s;
    }
    for (int a = 0; a < 3; ++a) {
        const std::size_t at = las::kOffset + 8 * static_cast<std::size_t>(a);
        const double o = load<double>(h.data() + at);
        // A valid offset keeps every coordinate finite, so records need no per-point check.
        if (!las::validOffset(o))
            return badInputAt(name, at,
                              std::string(kAxes[a]) + " offset " + toString(o) +
                                  " is not finite or absurdly large (|offset| > 1e15)");
        layout.offset[a] = o;
    }

    // LAS 1.4 keeps the count in 64 bits; its legacy 32-bit field may be zero or stale. Writers of
    // early 1.4 files filled only the legacy field, so a zero 64-bit count falls back to it.
    const std::uint64_t legacyCount = load<std::uint32_t>(h.data() + las::kLegacyCount);
    std::uint64_t count = legacyCount;
    std::size_t countAt = las::kLegacyCount;
    if (minor >= 4) {
        const auto count64 = load<std::uint64_t>(h.data() + las::kCount64);
        if (count64 != 0 || legacyCount == 0) {
            count = count64;
            countAt = las::kCount64;
        }
        if (count64 != 0 && legacyCount != 0 && legacyCount != count64)
            logWarn(name + ": legacy point count " + std::to_string(legacyCount) +
                    " disagrees with the 64-bit count " + std::to_string(count64) +
                    "; using the 64-bit count");
    }
    const std::uint64_t capacity = (fileSize - pointOffset) / recordLength;
    if (count > capacity)
        return badInputAt(name, countAt,
                          "header declares " + std::to_string(count) + " points of " +
                              std::to_string(recordLength) + " bytes, but the file holds at most " +
                              std::to_string(capacity) + " after byte " +
                              std::to_string(pointOffset));
    layout.fields = fields;
    layout.recordLength = recordLength;
    layout.pointOffset = pointOffset;
    layout.count = count;

    CloudHeader header;
    header.format = "LAS";
    header.version = version;
    header.pointFormat = formatByte;
    header.declaredPoints = count;
    header.attributes = kIntensity | kReturnNumber | kNumberOfReturns | kClassification;
    if (fields.gpsTime >= 0) header.attributes |= kGpsTime;
    if (fields.rgb >= 0) header.attributes |= kRgb;
    if (fields.nir >= 0) header.attributes |= kNir;
    header.declaredColorDepth = 0;

    double b[6];
    std::memcpy(b, h.data() + las::kBounds, sizeof b);
    const bool boundsFinite = std::all_of(b, b + 6, [](double v) { return std::isfinite(v); });
    if (boundsFinite && b[1] <= b[0] && b[3] <= b[2] && b[5] <= b[4])
        header.headerBounds = Box3d{{b[1], b[3], b[5]}, {b[0], b[2], b[4]}};

    readLasCrs(in, name, std::span<const unsigned char>(h.data(), headBytes), headerSize,
               pointOffset, fileSize, header);
    in.clear();

    return std::unique_ptr<PointReader>(
        std::make_unique<LasReader>(name, std::move(in), std::move(header), layout));
}

}  // namespace pcvr::cloud::detail
