#pragma once
// The LAS public header block as the LAS and LAZ readers both check it: one parser, so the two
// formats refuse the same damaged headers with the same words.

#include "cloud/io/detail/LasFormat.h"
#include "core/Math.h"
#include "core/Result.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <istream>
#include <optional>
#include <string>

namespace pcvr::cloud::detail::las {

/** A LAS header's fields, checked against the file. */
struct Header {
    std::array<unsigned char, kMaxHeaderSize> bytes{};  ///< the first headBytes of the file
    std::size_t headBytes = 0;
    int minor = 0;                  ///< version 1.minor, 0..4
    std::string version;            ///< "1.2"
    std::size_t headerSize = 0;     ///< at least minHeaderSize(minor), within the file
    std::uint64_t pointOffset = 0;  ///< after the header, within the file
    std::uint8_t formatByte = 0;    ///< as stored
    bool compressed = false;        ///< bits 7 and 6 of formatByte: LASzip
    int format = 0;                 ///< formatByte without those bits, 0..kMaxPointFormat
    std::size_t recordLength = 0;   ///< at least the format's minimum
    glm::dvec3 scale{1.0};          ///< each validScale
    glm::dvec3 offset{0.0};         ///< each validOffset
    /** The point count: LAS 1.4's 64-bit count, else (or when it is zero) the legacy one. */
    std::uint64_t count = 0;
    std::size_t countAt = kLegacyCount;  ///< where count was read
    std::uint32_t vlrCount = 0;
    std::optional<Box3d> bounds;  ///< the header's box when finite and ordered
};

/** Reads and checks the header of the open file in (fileSize bytes); fileType ("LAS", "LAZ")
 *  names the format in errors. BadInput `name: byte N: what` for a damaged header, Other for a
 *  read error. Does not check the point format against compression (the callers decide). */
Result<Header> readHeader(std::istream& in, const std::string& name, std::uint64_t fileSize,
                          const char* fileType);

}  // namespace pcvr::cloud::detail::las
