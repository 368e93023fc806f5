#pragma once
// A LAZ file as the LAZ reader and the COPC reader both see it before any point is decoded: its
// header, its LASzip VLR, its chunks and (COPC) its hierarchy, read through a ByteSource.

#include "cloud/io/Copc.h"
#include "cloud/io/Reader.h"
#include "cloud/io/detail/LasFormat.h"
#include "cloud/io/detail/LazCodec.h"
#include "core/ByteSource.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcvr::cloud::detail {

struct Chunk {
    std::uint64_t offset = 0;  ///< first byte in the file
    std::uint64_t bytes = 0;
    std::uint64_t points = 0;
};

struct LazLayout {
    las::PointLayout fields{};
    std::size_t recordLength = 0;
    std::uint64_t count = 0;
    glm::dvec3 scale{1.0};
    glm::dvec3 offset{0.0};
};

struct LazFile {
    std::shared_ptr<const ByteSource> bytes;
    CloudHeader header;  ///< with laz, and copc for COPC files
    LazLayout layout;
    laz::Laszip laszip;
    std::vector<Chunk> chunks;
    std::vector<CopcEntry> copcEntries;  ///< COPC: every hierarchy entry with points
};

/** Parses header, VLRs, CRS, chunk table and the COPC hierarchy (every page). Errors as
 *  openLaz's. */
Result<LazFile> parseLaz(std::shared_ptr<const ByteSource> bytes);

/** n decoded LAS records (layout's record length apart) appended to out with the LAS reader's
 *  attribute rules (legacy class byte without its flags, 4-bit returns in formats 6-10); out's
 *  attributes must be the file header's. */
void appendRecords(const LazLayout& layout, const unsigned char* records, std::size_t n,
                   PointChunk& out);

}  // namespace pcvr::cloud::detail
