#include "cloud/io/detail/LasWrite.h"

#include "cloud/io/detail/LasFormat.h"

#include <algorithm>
#include <cstring>
#include <limits>

namespace pcvr::cloud::detail::las {
namespace {

void padded(unsigned char* dst, std::size_t size, const char* text) {
    std::memcpy(dst, text, std::min(size, std::strlen(text)));
}

}  // namespace

// Inline rather than llround: std::round is a libm call that showed as a tenth of the write time.
bool quantize(double value, double offset, double scale, std::int32_t& raw) {
    const double v = (value - offset) / scale;
    if (!(v > -2147483649.0 && v < 2147483648.0)) return false;
    auto r = static_cast<std::int64_t>(v);  // towards zero
    const double frac = v - static_cast<double>(r);
    if (frac >= 0.5)
        ++r;
    else if (frac <= -0.5)
        --r;
    if (r < std::numeric_limits<std::int32_t>::min() ||
        r > std::numeric_limits<std::int32_t>::max())
        return false;
    raw = static_cast<std::int32_t>(r);
    return true;
}

void fillRecords(const PointChunk& points, std::size_t from, std::size_t n, int format,
                 std::size_t recordLength, const glm::dvec3& scale, const glm::dvec3& offset,
                 unsigned char* out) {
    const PointLayout& f = kLayouts[format];
    const bool hasRet = points.has(cloud::kReturnNumber);
    const bool hasNum = points.has(cloud::kNumberOfReturns);
    const bool hasCls = points.has(cloud::kClassification);
    std::memset(out, 0, n * recordLength);
    for (std::size_t k = 0; k < n; ++k) {
        const std::size_t i = from + k;
        unsigned char* r = out + k * recordLength;
        std::int32_t xyz[3] = {0, 0, 0};
        for (int a = 0; a < 3; ++a) quantize(points.position[i][a], offset[a], scale[a], xyz[a]);
        std::memcpy(r, xyz, sizeof xyz);
        if (points.has(cloud::kIntensity)) store<std::uint16_t>(r + kIntensity, points.intensity[i]);
        const unsigned ret = hasRet ? points.returnNumber[i] : 0;
        const unsigned num = hasNum ? points.numberOfReturns[i] : 0;
        if (f.extended) {
            r[kReturnByte] = static_cast<unsigned char>(ret | num << 4);
            if (hasCls) r[kExtendedClassification] = points.classification[i];
        } else {
            r[kReturnByte] = static_cast<unsigned char>(ret | num << 3);
            if (hasCls) r[kLegacyClassification] = points.classification[i];
        }
        if (f.gpsTime >= 0 && points.has(cloud::kGpsTime)) store<double>(r + f.gpsTime, points.gpsTime[i]);
        if (f.rgb >= 0 && points.has(cloud::kRgb)) {
            const glm::u16vec3 c = points.rgb[i];
            const std::uint16_t rgb[3] = {c.x, c.y, c.z};
            std::memcpy(r + f.rgb, rgb, sizeof rgb);
        }
        if (f.nir >= 0 && points.has(cloud::kNir)) store<std::uint16_t>(r + f.nir, points.nir[i]);
    }
}

std::vector<unsigned char> headerBytes(const WriteHeader& h) {
    std::vector<unsigned char> bytes(minHeaderSize(h.minor), 0);
    unsigned char* p = bytes.data();
    std::memcpy(p + kSignature, "LASF", 4);
    const bool wktBit = h.minor >= 4 && h.wktCrs;
    store<std::uint16_t>(p + kGlobalEncoding, wktBit ? kGlobalEncodingWkt : 0);
    p[kVersionMajor] = 1;
    p[kVersionMinor] = static_cast<unsigned char>(h.minor);
    padded(p + kSystemId, 32, "OTHER");
    padded(p + kSoftware, 32, "pcvr");
    // The creation date stays 0 ("unknown") so that the same points give the same file.
    store<std::uint16_t>(p + kHeaderSize, static_cast<std::uint16_t>(
                                              static_cast<std::uint32_t>(minHeaderSize(h.minor))));
    store<std::uint32_t>(p + kOffsetToPoints, h.pointOffset);
    store<std::uint32_t>(p + kVlrCount, h.vlrCount);
    // Bit 7 of the format byte marks LASzip-compressed points.
    p[kPointFormat] = static_cast<unsigned char>(h.pointFormat | (h.compressed ? 0x80 : 0));
    store<std::uint16_t>(p + kRecordLength, static_cast<std::uint16_t>(h.recordLength));

    // LAS 1.4 wants the legacy counts zero for formats 6-10 and for counts beyond 32 bits.
    const bool legacy =
        (h.minor < 4 || h.pointFormat <= 5) && h.count <= std::numeric_limits<std::uint32_t>::max();
    if (legacy) {
        store<std::uint32_t>(p + kLegacyCount, static_cast<std::uint32_t>(h.count));
        for (int r = 0; r < kLegacyReturns; ++r)
            store<std::uint32_t>(p + kLegacyByReturn + 4 * r,
                                 static_cast<std::uint32_t>(h.byReturn[r]));
    }
    for (int a = 0; a < 3; ++a) {
        store<double>(p + kScale + 8 * a, h.scale[a]);
        store<double>(p + kOffset + 8 * a, h.offset[a]);
        // The box of the stored integers, computed as a reader computes each point, so every
        // point read back lies inside it.
        const double lo = h.count ? h.rawMin[a] * h.scale[a] + h.offset[a] : 0.0;
        const double hi = h.count ? h.rawMax[a] * h.scale[a] + h.offset[a] : 0.0;
        store<double>(p + kBounds + 16 * a, hi);
        store<double>(p + kBounds + 16 * a + 8, lo);
    }
    if (h.minor >= 4) {
        store<std::uint64_t>(p + kCount64, h.count);
        for (int r = 0; r < kReturns64; ++r)
            store<std::uint64_t>(p + kByReturn64 + 8 * r, h.byReturn[r]);
        store<std::uint64_t>(p + kEvlrStart, h.evlrStart);
        store<std::uint32_t>(p + kEvlrCount, h.evlrCount);
    }
    return bytes;
}

std::vector<unsigned char> vlrBytes(const char* userId, std::uint16_t recordId,
                                    const char* description,
                                    const std::vector<unsigned char>& payload, bool evlr) {
    const std::size_t head = evlr ? kEvlrHeaderSize : kVlrHeaderSize;
    std::vector<unsigned char> b(head, 0);
    padded(b.data() + kVlrUserId, 16, userId);
    store<std::uint16_t>(b.data() + kVlrRecordId, recordId);
    if (evlr)
        store<std::uint64_t>(b.data() + kVlrLength, payload.size());
    else
        store<std::uint16_t>(b.data() + kVlrLength, static_cast<std::uint16_t>(payload.size()));
    padded(b.data() + (evlr ? kVlrDescription + 6 : kVlrDescription), 32, description);
    b.insert(b.end(), payload.begin(), payload.end());
    return b;
}

std::vector<unsigned char> wktPayload(const std::string& wkt) {
    std::vector<unsigned char> b(wkt.begin(), wkt.end());
    b.push_back(0);
    return b;
}

}  // namespace pcvr::cloud::detail::las
