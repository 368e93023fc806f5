#include "cloud/io/detail/LasHeader.h"

#include "core/Log.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace pcvr::cloud::detail::las {

Result<Header> readHeader(std::istream& in, const std::string& name, std::uint64_t fileSize,
                          const char* fileType) {
    Header r;
    std::array<unsigned char, kMaxHeaderSize>& h = r.bytes;
    r.headBytes = static_cast<std::size_t>(std::min<std::uint64_t>(fileSize, h.size()));
    in.clear();
    in.seekg(0);
    in.read(reinterpret_cast<char*>(h.data()), static_cast<std::streamsize>(r.headBytes));
    if (static_cast<std::size_t>(in.gcount()) != r.headBytes)
        return Error{ErrorKind::Other, name, "", "read error in the LAS header"};
    if (fileSize < kHeaderSize12)
        return badInputAt(name, fileSize,
                          "file ends inside the LAS header (" + std::to_string(kHeaderSize12) +
                              " bytes needed, " + std::to_string(fileSize) + " present)");
    if (std::memcmp(h.data() + kSignature, "LASF", 4) != 0)
        return badInputAt(name, kSignature,
                          std::string("not a ") + fileType + " file (no LASF signature)");

    const int major = h[kVersionMajor];
    r.minor = h[kVersionMinor];
    if (major != 1 || r.minor > 4)
        return badInputAt(name, kVersionMajor,
                          "LAS version " + std::to_string(major) + "." + std::to_string(r.minor) +
                              " is not supported (1.0-1.4 are)");
    r.version = "1." + std::to_string(r.minor);

    r.headerSize = load<std::uint16_t>(h.data() + kHeaderSize);
    if (r.headerSize < minHeaderSize(r.minor))
        return badInputAt(name, kHeaderSize,
                          "header size " + std::to_string(r.headerSize) + " is smaller than the " +
                              std::to_string(minHeaderSize(r.minor)) + " bytes of LAS " +
                              r.version);
    if (r.headerSize > fileSize)
        return badInputAt(name, fileSize,
                          "file ends inside the LAS header (" + std::to_string(r.headerSize) +
                              " bytes declared at byte " + std::to_string(kHeaderSize) + ", " +
                              std::to_string(fileSize) + " present)");

    r.pointOffset = load<std::uint32_t>(h.data() + kOffsetToPoints);
    if (r.pointOffset < r.headerSize)
        return badInputAt(name, kOffsetToPoints,
                          "offset to point data " + std::to_string(r.pointOffset) +
                              " lies inside the " + std::to_string(r.headerSize) + "-byte header");
    if (r.pointOffset > fileSize)
        return badInputAt(name, kOffsetToPoints,
                          "offset to point data " + std::to_string(r.pointOffset) +
                              " lies beyond the end of the file (" + std::to_string(fileSize) +
                              " bytes)");

    r.formatByte = h[kPointFormat];
    // Bits 7 and 6 flag LASzip compression.
    r.compressed = (r.formatByte & 0xC0) != 0;
    r.format = r.formatByte & 0x3F;
    if (r.format > kMaxPointFormat)
        return badInputAt(
            name, kPointFormat,
            "unknown point data format " + std::to_string(r.format) + " (0-10 are defined)");
    const PointLayout& fields = kLayouts[r.format];
    r.recordLength = load<std::uint16_t>(h.data() + kRecordLength);
    if (r.recordLength < static_cast<std::size_t>(fields.minRecordLength))
        return badInputAt(name, kRecordLength,
                          "point record length " + std::to_string(r.recordLength) +
                              " is shorter than the " + std::to_string(fields.minRecordLength) +
                              " bytes of point format " + std::to_string(r.format));

    static const char* kAxes[] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
        const std::size_t at = kScale + 8 * static_cast<std::size_t>(a);
        const double s = load<double>(h.data() + at);
        if (!validScale(s))
            return badInputAt(name, at,
                              std::string(kAxes[a]) + " scale " + toString(s) +
                                  " is not a usable scale (positive, 1e-12 to 1e6)");
        r.scale[a] = s;
    }
    for (int a = 0; a < 3; ++a) {
        const std::size_t at = kOffset + 8 * static_cast<std::size_t>(a);
        const double o = load<double>(h.data() + at);
        // A valid offset keeps every coordinate finite, so records need no per-point check.
        if (!validOffset(o))
            return badInputAt(name, at,
                              std::string(kAxes[a]) + " offset " + toString(o) +
                                  " is not finite or absurdly large (|offset| > 1e15)");
        r.offset[a] = o;
    }

    // LAS 1.4 keeps the count in 64 bits; its legacy 32-bit field may be zero or stale. Writers of
    // early 1.4 files filled only the legacy field, so a zero 64-bit count falls back to it.
    const std::uint64_t legacyCount = load<std::uint32_t>(h.data() + kLegacyCount);
    r.count = legacyCount;
    if (r.minor >= 4) {
        const auto count64 = load<std::uint64_t>(h.data() + kCount64);
        if (count64 != 0 || legacyCount == 0) {
            r.count = count64;
            r.countAt = kCount64;
        }
        if (count64 != 0 && legacyCount != 0 && legacyCount != count64)
            logWarn(name + ": legacy point count " + std::to_string(legacyCount) +
                    " disagrees with the 64-bit count " + std::to_string(count64) +
                    "; using the 64-bit count");
    }
    r.vlrCount = load<std::uint32_t>(h.data() + kVlrCount);

    double b[6];
    std::memcpy(b, h.data() + kBounds, sizeof b);
    const bool finite = std::all_of(b, b + 6, [](double v) { return std::isfinite(v); });
    if (finite && b[1] <= b[0] && b[3] <= b[2] && b[5] <= b[4])
        r.bounds = Box3d{{b[1], b[3], b[5]}, {b[0], b[2], b[4]}};
    return r;
}

}  // namespace pcvr::cloud::detail::las
