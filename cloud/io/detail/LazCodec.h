#pragma once
// LASzip chunk codecs: what the LASzip VLR says about the compression, the decoding of one chunk
// of compressed points back into uncompressed LAS point records, and (point formats 6-8) the
// encoding of records into a chunk, with the VLR and the chunk table a LAZ file needs.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pcvr::cloud::detail::laz {

/** Item types of the LASzip VLR: which part of a point record an item codes. */
enum ItemType : std::uint16_t {
    kItemByte = 0,  ///< extra bytes, point formats 0-5
    kItemPoint10 = 6,
    kItemGpsTime11 = 7,
    kItemRgb12 = 8,
    kItemWavePacket13 = 9,
    kItemPoint14 = 10,
    kItemRgb14 = 11,
    kItemRgbNir14 = 12,
    kItemWavePacket14 = 13,
    kItemByte14 = 14,  ///< extra bytes, point formats 6-10
};

/** Compressors: point-wise (one stream, formats 0-5), point-wise in chunks, layered in chunks
 *  (formats 6-10: each field its own stream). */
inline constexpr std::uint16_t kCompressorNone = 0;
inline constexpr std::uint16_t kCompressorPointwise = 1;
inline constexpr std::uint16_t kCompressorPointwiseChunked = 2;
inline constexpr std::uint16_t kCompressorLayeredChunked = 3;
/** A chunk size of 2^32-1 means chunks of variable size, each counted in the chunk table. */
inline constexpr std::uint32_t kVariableChunkSize = 0xFFFFFFFFu;

struct Item {
    std::uint16_t type = 0;
    std::uint16_t size = 0;  ///< bytes of the record this item covers
    std::uint16_t version = 0;
};

/** The LASzip VLR (user id "laszip encoded", record 22204). */
struct Laszip {
    std::uint16_t compressor = 0;
    std::uint16_t coder = 0;  ///< 0: arithmetic, the only coder defined
    std::uint8_t versionMajor = 0, versionMinor = 0;
    std::uint16_t versionRevision = 0;
    std::uint32_t options = 0;
    std::uint32_t chunkSize = 0;
    std::vector<Item> items;
};

inline constexpr char kLaszipUserId[] = "laszip encoded";
inline constexpr std::uint16_t kLaszipRecordId = 22204;

/** Parses the VLR's payload; an empty string on success, else what is wrong with it. */
std::string parseLaszip(const unsigned char* data, std::size_t size, Laszip& out);

/** A name for an item type ("POINT10", "RGB14", ...). */
std::string itemName(std::uint16_t type);

/** An empty string when this decoder reads every item of laszip (types, versions, sizes that sum
 *  to recordLength) and the items are those of LAS point format pointFormat (in order, extra
 *  bytes last), else why not. */
std::string checkSupported(const Laszip& laszip, int pointFormat, std::size_t recordLength);

/** Decodes one chunk of `points` (>= 1) points from [data, data + size) into points *
 *  recordLength bytes of LAS records at out. Returns an empty string on success, else what is
 *  wrong with the chunk's bytes. laszip must have passed checkSupported; thread-safe (no shared
 *  state). */
std::string decodeChunk(const Laszip& laszip, std::size_t recordLength, const unsigned char* data,
                        std::size_t size, std::size_t points, unsigned char* out);

/** The LASzip VLR that writes point format 6, 7 or 8 records of recordLength bytes (extra bytes
 *  past the format's own as one BYTE14 item) with the layered compressor; chunkSize points per
 *  chunk, or kVariableChunkSize. */
Laszip layeredFor(int pointFormat, std::size_t recordLength, std::uint32_t chunkSize);

/** The VLR's payload as a file holds it (parseLaszip's inverse). */
std::vector<unsigned char> laszipBytes(const Laszip& laszip);

/** Encodes `points` (>= 1) LAS records (recordLength apart) from records as one chunk, appended
 *  to out: the first record raw, the count, the layer sizes, the layers. laszip is a
 *  layeredFor(); every field comes back bit-exact from decodeChunk and from LASzip's decoder.
 *  Thread-safe (no shared state). */
void encodeChunk(const Laszip& laszip, std::size_t recordLength, const unsigned char* records,
                 std::size_t points, std::vector<unsigned char>& out);

/** One chunk as the chunk table lists it. */
struct ChunkEntry {
    std::uint32_t points = 0;
    std::uint32_t bytes = 0;
};

/** The chunk table that follows a LAZ file's chunks: version 0, the count, then the entries
 *  coded (point counts only when variable). */
std::vector<unsigned char> chunkTable(const std::vector<ChunkEntry>& chunks, bool variable);

}  // namespace pcvr::cloud::detail::laz
