#pragma once
// What the LAS and COPC writers share: points quantized into LAS records, the public header
// block of a file being written, and (E)VLR bytes.

#include "cloud/io/Points.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace pcvr::cloud::detail::las {

/** The stored integer for a coordinate, round((value - offset) / scale) with halves away from
 *  zero; false when it does not fit int32 (or is NaN). */
bool quantize(double value, double offset, double scale, std::int32_t& raw);

/** Records of points [from, from + n) of a chunk in LAS point format `format` (recordLength
 *  bytes each, zero-filled first) at out. Coordinates must quantize (checked before); return
 *  numbers and classes must fit the format. Attributes the chunk lacks are written as 0. */
void fillRecords(const PointChunk& points, std::size_t from, std::size_t n, int format,
                 std::size_t recordLength, const glm::dvec3& scale, const glm::dvec3& offset,
                 unsigned char* out);

/** The public header block of a file being written. */
struct WriteHeader {
    int minor = 4;
    int pointFormat = 6;
    bool compressed = false;  ///< bit 7 of the format byte (LAZ)
    std::size_t recordLength = 0;
    std::uint32_t pointOffset = 0;
    std::uint32_t vlrCount = 0;
    bool wktCrs = false;  ///< the global encoding's WKT bit (LAS 1.4)
    std::uint64_t count = 0;
    std::array<std::uint64_t, 15> byReturn{};
    glm::dvec3 scale{0.001}, offset{0.0};
    glm::ivec3 rawMin{0}, rawMax{0};  ///< box of the stored integers (when count > 0)
    std::uint64_t evlrStart = 0;
    std::uint32_t evlrCount = 0;
};

/** The header's bytes (375 for LAS 1.4, 227 for 1.2): software "pcvr", creation date 0 (the
 *  same points give the same file), legacy counts only where the version and format allow. */
std::vector<unsigned char> headerBytes(const WriteHeader& h);

/** A VLR (54-byte header) or, evlr, an EVLR (60-byte header) with its payload. */
std::vector<unsigned char> vlrBytes(const char* userId, std::uint16_t recordId,
                                    const char* description,
                                    const std::vector<unsigned char>& payload, bool evlr = false);

/** The payload of a WKT CRS VLR: the text and its terminating NUL. */
std::vector<unsigned char> wktPayload(const std::string& wkt);

}  // namespace pcvr::cloud::detail::las
