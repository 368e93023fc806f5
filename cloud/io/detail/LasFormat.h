#pragma once
// The LAS 1.0-1.4 layout shared by the reader and the writer: header field offsets, point record
// layouts of formats 0-10 and little-endian load/store helpers. All offsets are in bytes.

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

namespace pcvr::cloud::detail::las {

// Records are decoded and encoded with memcpy in host byte order, which LAS's little-endian
// matches.
static_assert(std::endian::native == std::endian::little, "LAS I/O assumes a little-endian host");

// Public header block fields (offsets from the start of the file).
inline constexpr std::size_t kSignature = 0;         // "LASF"
inline constexpr std::size_t kGlobalEncoding = 6;    // u16
inline constexpr std::size_t kVersionMajor = 24;     // u8
inline constexpr std::size_t kVersionMinor = 25;     // u8
inline constexpr std::size_t kSystemId = 26;         // char[32]
inline constexpr std::size_t kSoftware = 58;         // char[32]
inline constexpr std::size_t kHeaderSize = 94;       // u16
inline constexpr std::size_t kOffsetToPoints = 96;   // u32
inline constexpr std::size_t kVlrCount = 100;        // u32
inline constexpr std::size_t kPointFormat = 104;     // u8; bits 7 and 6 flag LAZ compression
inline constexpr std::size_t kRecordLength = 105;    // u16
inline constexpr std::size_t kLegacyCount = 107;     // u32
inline constexpr std::size_t kLegacyByReturn = 111;  // u32[5]
inline constexpr std::size_t kScale = 131;           // f64[3], x y z
inline constexpr std::size_t kOffset = 155;          // f64[3], x y z
inline constexpr std::size_t kBounds = 179;  // f64[6]: max x, min x, max y, min y, max z, min z
inline constexpr std::size_t kWaveformStart = 227;  // u64, LAS 1.3+
inline constexpr std::size_t kEvlrStart = 235;      // u64, LAS 1.4
inline constexpr std::size_t kEvlrCount = 243;      // u32, LAS 1.4
inline constexpr std::size_t kCount64 = 247;        // u64, LAS 1.4
inline constexpr std::size_t kByReturn64 = 255;     // u64[15], LAS 1.4

inline constexpr std::size_t kHeaderSize12 = 227;  // LAS 1.0-1.2
inline constexpr std::size_t kHeaderSize13 = 235;
inline constexpr std::size_t kHeaderSize14 = 375;
inline constexpr std::size_t kMaxHeaderSize = kHeaderSize14;

/** The smallest public header block of LAS 1.minor (minor 0-4). */
constexpr std::size_t minHeaderSize(int minor) {
    return minor >= 4 ? kHeaderSize14 : minor == 3 ? kHeaderSize13 : kHeaderSize12;
}

/** Global encoding bit 4: the CRS is given as WKT (LAS 1.4). */
inline constexpr std::uint16_t kGlobalEncodingWkt = 1u << 4;

// Variable length records: a 54-byte header (reserved u16, user id char[16], record id u16,
// length after header u16, description char[32]); extended ones (LAS 1.4) have a 60-byte header
// with a u64 length.
inline constexpr std::size_t kVlrHeaderSize = 54;
inline constexpr std::size_t kEvlrHeaderSize = 60;
inline constexpr std::size_t kVlrUserId = 2;
inline constexpr std::size_t kVlrRecordId = 18;
inline constexpr std::size_t kVlrLength = 20;
inline constexpr std::size_t kVlrDescription = 22;
inline constexpr char kProjectionUserId[] = "LASF_Projection";
inline constexpr std::uint16_t kGeoKeyDirectoryId = 34735;
inline constexpr std::uint16_t kWktId = 2112;

/** Where the fields of one point data record format sit; -1 where the format lacks the field.
 *  X, Y, Z (i32) are at 0, 4, 8 and intensity (u16) at 12 in every format. */
struct PointLayout {
    int minRecordLength;
    bool extended;   ///< formats 6-10: 4-bit return fields at 14, class flags at 15, class at 16
    int gpsTime;     ///< f64
    int rgb;         ///< u16[3]
    int nir;         ///< u16
    int wavePacket;  ///< 29 bytes, written as zeros (no waveform)
};

inline constexpr int kMaxPointFormat = 10;
inline constexpr PointLayout kLayouts[kMaxPointFormat + 1] = {
    {20, false, -1, -1, -1, -1},  // 0
    {28, false, 20, -1, -1, -1},  // 1
    {26, false, -1, 20, -1, -1},  // 2
    {34, false, 20, 28, -1, -1},  // 3
    {57, false, 20, -1, -1, 28},  // 4
    {63, false, 20, 28, -1, 34},  // 5
    {30, true, 22, -1, -1, -1},   // 6
    {36, true, 22, 30, -1, -1},   // 7
    {38, true, 22, 30, 36, -1},   // 8
    {59, true, 22, -1, -1, 30},   // 9
    {67, true, 22, 30, 36, 38},   // 10
};

inline constexpr int kIntensity = 12;
inline constexpr int kReturnByte = 14;  // legacy: return 0-2, count 3-5; extended: 0-3, 4-7
inline constexpr int kLegacyClassification = 15;  // bits 0-4 class, 5-7 flags
inline constexpr int kExtendedClassification = 16;

/** Return numbers the histogram of the header counts: 1-5 (legacy) or 1-15 (LAS 1.4). */
inline constexpr int kLegacyReturns = 5;
inline constexpr int kReturns64 = 15;

/** Scales accepted per axis: positive, finite and between 1e-12 and 1e6. A zero or negative scale
 *  breaks the integer grid; one outside the range is a corrupt header, not a real survey unit. */
inline constexpr double kMinScale = 1e-12;
inline constexpr double kMaxScale = 1e6;
inline bool validScale(double s) {
    return std::isfinite(s) && s >= kMinScale && s <= kMaxScale;
}

/** Offsets accepted per axis: finite and at most 1e15 in magnitude. Beyond that a double no longer
 *  resolves a decimetre, so such an offset is corruption; within it and with a valid scale every
 *  coordinate a record can hold is finite. */
inline constexpr double kMaxOffset = 1e15;
inline bool validOffset(double o) {
    return std::isfinite(o) && std::abs(o) <= kMaxOffset;
}

template <typename T>
inline T load(const unsigned char* p) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

template <typename T>
inline void store(unsigned char* p, T v) {
    std::memcpy(p, &v, sizeof v);
}

/** v with full double precision (%.17g), for error messages about header values. */
inline std::string toString(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

}  // namespace pcvr::cloud::detail::las
