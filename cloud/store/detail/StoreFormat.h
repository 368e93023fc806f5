#pragma once
// Byte layout of the store file (docs/store.md), shared by the builder and the reader.

#include "cloud/store/Store.h"
#include "core/Crc32c.h"

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

namespace pcvr::cloud::detail {

// Payloads are memcpy'd floats and integers: the format is little-endian, like every target.
static_assert(std::endian::native == std::endian::little);

inline constexpr std::size_t kStoreHeaderSize = 256;
inline constexpr std::size_t kStoreNodeRecordSize = 112;
/** Byte offsets of header fields. */
inline constexpr std::size_t kHeaderVersionAt = 8;
inline constexpr std::size_t kHeaderHeaderSizeAt = 12;
inline constexpr std::size_t kHeaderRecordSizeAt = 16;
inline constexpr std::size_t kHeaderNodePointsAt = 20;
inline constexpr std::size_t kHeaderNodeCountAt = 24;
inline constexpr std::size_t kHeaderDepthAt = 28;
inline constexpr std::size_t kHeaderPointsAt = 32;
inline constexpr std::size_t kHeaderAttributesAt = 40;
inline constexpr std::size_t kHeaderColorDepthAt = 44;
inline constexpr std::size_t kHeaderFlagsAt = 48;
/** Layered stores: bytes of the layer table, which follows the node table (u32; 0 otherwise). */
inline constexpr std::size_t kHeaderLayerTableAt = 52;
inline constexpr std::size_t kHeaderBoundsAt = 56;
inline constexpr std::size_t kHeaderTableOffsetAt = 104;
inline constexpr std::size_t kHeaderPayloadOffsetAt = 112;
inline constexpr std::size_t kHeaderFileSizeAt = 120;
inline constexpr std::size_t kHeaderTableChecksumAt = 128;
// Bytes 132..163: the units (issue 15). Bytes 164..223: subset tiles and merged stores.
inline constexpr std::size_t kHeaderSubsetAt = 164;       // u32 I, u32 N
inline constexpr std::size_t kHeaderGridAt = 172;         // u32 columns, u32 rows
inline constexpr std::size_t kHeaderTilingAt = 180;       // f64 min x, min y, max x, max y
inline constexpr std::size_t kHeaderInputPointsAt = 212;  // u64
inline constexpr std::size_t kHeaderMergedTilesAt = 220;  // u32
/** Units, 32 bytes (docs/store.md): f64 metres per x/y unit, f64 per z unit (0: unknown), u32
 *  flags (kUnits*), f64 the factor z was scaled by into the horizontal unit (0: none, as in
 *  stores before it), 4 bytes of zeros. All zero: units unknown, as in stores before them. */
inline constexpr std::size_t kHeaderUnitsAt = 132;
inline constexpr std::size_t kHeaderUnitsFlagsAt = 148;
inline constexpr std::size_t kHeaderZScaledAt = 152;
/** Value ranges (kFlagRanges), 24 bytes: u16 intensity lo, hi, u16 colour white point, u16 zero,
 *  f64 z lo, hi. */
inline constexpr std::size_t kHeaderRangesAt = 224;
inline constexpr std::size_t kHeaderChecksumAt = 252;
/** Byte offsets of fields within a node record. */
inline constexpr std::size_t kNodeOriginAt = 48;
inline constexpr std::size_t kNodePointsAt = 72;
inline constexpr std::size_t kNodeFirstChildAt = 76;
inline constexpr std::size_t kNodeChildCountAt = 80;
inline constexpr std::size_t kNodeParentAt = 84;
inline constexpr std::size_t kNodeDepthAt = 88;
inline constexpr std::size_t kNodeChecksumAt = 92;
inline constexpr std::size_t kNodeOffsetAt = 96;
inline constexpr std::size_t kNodeByteSizeAt = 104;

inline constexpr std::uint32_t kFlagCrs = 1u;
inline constexpr std::uint32_t kFlagTile = 2u;    ///< a subset build's tile
inline constexpr std::uint32_t kFlagMerged = 4u;  ///< joined from tiles by pcvr merge
inline constexpr std::uint32_t kFlagRanges = 8u;  ///< the value ranges are set
/** A LOD source's own tree copied as it is (copyToStore): nodes hold 0..K points. */
inline constexpr std::uint32_t kFlagSourceTree = 16u;
/** Built with layers (`pcvr build --layers`): a layer table follows the node table, and nodes
 *  above the layers' roots hold no point. A pcvr older than it refuses the store ("unknown
 *  flags"). */
inline constexpr std::uint32_t kFlagLayered = 32u;
inline constexpr std::uint32_t kKnownFlags =
    kFlagCrs | kFlagTile | kFlagMerged | kFlagRanges | kFlagSourceTree | kFlagLayered;
/** At most this many layers in a store (a layer file's, and its rest). */
inline constexpr std::size_t kMaxStoreLayers = 255;
inline constexpr std::uint32_t kUnitsKnown = 1u;       ///< the units fields are set
inline constexpr std::uint32_t kUnitsGeographic = 2u;  ///< x/y are degrees
inline constexpr std::uint32_t kUnitsVerticalAssumed = 4u;
/** x/y/z are Earth-centred (ECEF). Stores without it read as before; a pcvr older than the bit
 *  refuses a store with it ("unknown units flags") instead of showing ECEF as if Z were up. */
inline constexpr std::uint32_t kUnitsGeocentric = 8u;
inline constexpr std::uint32_t kUnitsFlags =
    kUnitsKnown | kUnitsGeographic | kUnitsVerticalAssumed | kUnitsGeocentric;
/** K must lie in this range (a node's payload then stays far below 4 GiB). */
inline constexpr std::uint32_t kMinNodePoints = 64;
inline constexpr std::uint32_t kMaxNodePoints = 1u << 24;

using ::pcvr::crc32c;  // core/Crc32c.h: headers, the table and node payloads

/** Little-endian field access on byte buffers (the format is little-endian everywhere). */
template <typename T>
void putLe(unsigned char* at, T value) {
    static_assert(std::is_trivially_copyable_v<T>);
    std::memcpy(at, &value, sizeof(T));
}
template <typename T>
T getLe(const unsigned char* at) {
    T value;
    std::memcpy(&value, at, sizeof(T));
    return value;
}

/** Header fields as stored, including the file layout the reader checks. */
struct HeaderFields {
    StoreHeader header;
    std::uint64_t tableOffset = 0;
    std::uint64_t payloadOffset = 0;
    std::uint32_t tableChecksum = 0;
    std::uint32_t layerTableBytes = 0;  ///< layered stores: the layer table's size
};

/** Encodes the header (with its own checksum in the last 4 bytes). */
std::array<unsigned char, kStoreHeaderSize> encodeHeader(const HeaderFields& fields);
/** Decodes without validating; the caller checks magic, version and checksum first. */
HeaderFields decodeHeader(std::span<const unsigned char, kStoreHeaderSize> bytes);

/** The units of a store of these inputs' units (in input order): theirs when all agree, else
 *  nullopt (logged when two inputs with units disagree). */
std::optional<LinearUnits> commonUnits(std::span<const std::optional<LinearUnits>> inputs);

/** The layer table of a layered store (docs/store.md): u32 count; per layer u32 root, u32 nodes,
 *  u64 points, u32 1 when the class set follows as meant (else 0), 32 bytes of class bits, u32
 *  name bytes, u32 rule bytes, the name, the rule; then the CRC-32C of everything before. */
std::vector<unsigned char> encodeLayers(const std::vector<StoreLayer>& layers);
/** Decodes and checks a layer table read from offset `at` of file `name` (its sizes, checksum,
 *  UTF-8-free byte strings); BadInput `name: byte N: what`. */
Result<std::vector<StoreLayer>> decodeLayers(std::span<const unsigned char> bytes,
                                             const std::string& name, std::uint64_t at);

void encodeNode(const StoreNode& node, unsigned char* record);
StoreNode decodeNode(const unsigned char* record);

}  // namespace pcvr::cloud::detail
