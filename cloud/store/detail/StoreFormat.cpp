#include "cloud/store/detail/StoreFormat.h"

#if defined(__x86_64__)
#include <nmmintrin.h>
#endif

namespace pcvr::cloud::detail {
namespace {

constexpr std::uint32_t kCrc32cPoly = 0x82F63B78u;  // reflected Castagnoli polynomial

struct CrcTable {
    std::uint32_t t[256];
    constexpr CrcTable() : t{} {
        for (std::uint32_t i = 0; i < 256; ++i) {
            std::uint32_t c = i;
            for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ kCrc32cPoly : c >> 1;
            t[i] = c;
        }
    }
};
constexpr CrcTable kTable;

std::uint32_t crcSoftware(const unsigned char* p, std::size_t n, std::uint32_t crc) {
    for (std::size_t i = 0; i < n; ++i) crc = kTable.t[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
    return crc;
}

#if defined(__x86_64__)
// One chain of 8-byte crc32 instructions runs at several GB/s, far above what the disk delivers,
// so no stream interleaving is needed.
__attribute__((target("sse4.2"))) std::uint32_t crcHardware(const unsigned char* p, std::size_t n,
                                                            std::uint32_t crc) {
    std::uint64_t c = crc;
    while (n >= 8) {
        std::uint64_t v;
        std::memcpy(&v, p, 8);
        c = _mm_crc32_u64(c, v);
        p += 8;
        n -= 8;
    }
    std::uint32_t c32 = static_cast<std::uint32_t>(c);
    while (n--) c32 = _mm_crc32_u8(c32, *p++);
    return c32;
}

bool cpuHasSse42() {
    static const bool has = __builtin_cpu_supports("sse4.2");
    return has;
}
#endif

}  // namespace

std::uint32_t crc32c(const void* data, std::size_t bytes, std::uint32_t crc) {
    const auto* p = static_cast<const unsigned char*>(data);
    crc = ~crc;
#if defined(__x86_64__)
    if (cpuHasSse42()) return ~crcHardware(p, bytes, crc);
#endif
    return ~crcSoftware(p, bytes, crc);
}

std::array<unsigned char, kStoreHeaderSize> encodeHeader(const HeaderFields& f) {
    std::array<unsigned char, kStoreHeaderSize> b{};
    const StoreHeader& h = f.header;
    std::memcpy(b.data(), kStoreMagic, sizeof(kStoreMagic));
    putLe<std::uint32_t>(&b[kHeaderVersionAt], h.version);
    putLe<std::uint32_t>(&b[kHeaderHeaderSizeAt], kStoreHeaderSize);
    putLe<std::uint32_t>(&b[kHeaderRecordSizeAt], kStoreNodeRecordSize);
    putLe<std::uint32_t>(&b[kHeaderNodePointsAt], h.nodePoints);
    putLe<std::uint32_t>(&b[kHeaderNodeCountAt], h.nodeCount);
    putLe<std::uint32_t>(&b[kHeaderDepthAt], h.depth);
    putLe<std::uint64_t>(&b[kHeaderPointsAt], h.points);
    putLe<std::uint32_t>(&b[kHeaderAttributesAt], h.attributes);
    putLe<std::uint32_t>(&b[kHeaderColorDepthAt], static_cast<std::uint32_t>(h.colorDepth));
    putLe<std::uint32_t>(&b[kHeaderFlagsAt], h.crs ? kFlagCrs : 0u);
    for (int a = 0; a < 3; ++a) {
        putLe<double>(&b[kHeaderBoundsAt + 8 * a], h.bounds.min[a]);
        putLe<double>(&b[kHeaderBoundsAt + 24 + 8 * a], h.bounds.max[a]);
    }
    putLe<std::uint64_t>(&b[kHeaderTableOffsetAt], f.tableOffset);
    putLe<std::uint64_t>(&b[kHeaderPayloadOffsetAt], f.payloadOffset);
    putLe<std::uint64_t>(&b[kHeaderFileSizeAt], h.fileSize);
    putLe<std::uint32_t>(&b[kHeaderTableChecksumAt], f.tableChecksum);
    putLe<std::uint32_t>(&b[kHeaderChecksumAt], crc32c(b.data(), kHeaderChecksumAt));
    return b;
}

HeaderFields decodeHeader(std::span<const unsigned char, kStoreHeaderSize> b) {
    HeaderFields f;
    StoreHeader& h = f.header;
    h.version = getLe<std::uint32_t>(&b[kHeaderVersionAt]);
    h.nodePoints = getLe<std::uint32_t>(&b[kHeaderNodePointsAt]);
    h.nodeCount = getLe<std::uint32_t>(&b[kHeaderNodeCountAt]);
    h.depth = getLe<std::uint32_t>(&b[kHeaderDepthAt]);
    h.points = getLe<std::uint64_t>(&b[kHeaderPointsAt]);
    h.attributes = getLe<std::uint32_t>(&b[kHeaderAttributesAt]);
    h.colorDepth = static_cast<int>(getLe<std::uint32_t>(&b[kHeaderColorDepthAt]));
    h.crs = (getLe<std::uint32_t>(&b[kHeaderFlagsAt]) & kFlagCrs) != 0;
    for (int a = 0; a < 3; ++a) {
        h.bounds.min[a] = getLe<double>(&b[kHeaderBoundsAt + 8 * a]);
        h.bounds.max[a] = getLe<double>(&b[kHeaderBoundsAt + 24 + 8 * a]);
    }
    f.tableOffset = getLe<std::uint64_t>(&b[kHeaderTableOffsetAt]);
    f.payloadOffset = getLe<std::uint64_t>(&b[kHeaderPayloadOffsetAt]);
    h.fileSize = getLe<std::uint64_t>(&b[kHeaderFileSizeAt]);
    f.tableChecksum = getLe<std::uint32_t>(&b[kHeaderTableChecksumAt]);
    return f;
}

void encodeNode(const StoreNode& n, unsigned char* r) {
    std::memset(r, 0, kStoreNodeRecordSize);
    for (int a = 0; a < 3; ++a) {
        putLe<double>(r + 8 * a, n.bounds.min[a]);
        putLe<double>(r + 24 + 8 * a, n.bounds.max[a]);
        putLe<double>(r + 48 + 8 * a, n.origin[a]);
    }
    putLe<std::uint32_t>(r + kNodePointsAt, n.points);
    putLe<std::int32_t>(r + kNodeFirstChildAt, n.firstChild);
    putLe<std::uint32_t>(r + kNodeChildCountAt, n.childCount);
    putLe<std::int32_t>(r + kNodeParentAt, n.parent);
    putLe<std::uint32_t>(r + kNodeDepthAt, n.depth);
    putLe<std::uint32_t>(r + kNodeChecksumAt, n.checksum);
    putLe<std::uint64_t>(r + kNodeOffsetAt, n.offset);
    putLe<std::uint64_t>(r + kNodeByteSizeAt, n.byteSize);
}

StoreNode decodeNode(const unsigned char* r) {
    StoreNode n;
    for (int a = 0; a < 3; ++a) {
        n.bounds.min[a] = getLe<double>(r + 8 * a);
        n.bounds.max[a] = getLe<double>(r + 24 + 8 * a);
        n.origin[a] = getLe<double>(r + 48 + 8 * a);
    }
    n.points = getLe<std::uint32_t>(r + kNodePointsAt);
    n.firstChild = getLe<std::int32_t>(r + kNodeFirstChildAt);
    n.childCount = getLe<std::uint32_t>(r + kNodeChildCountAt);
    n.parent = getLe<std::int32_t>(r + kNodeParentAt);
    n.depth = getLe<std::uint32_t>(r + kNodeDepthAt);
    n.checksum = getLe<std::uint32_t>(r + kNodeChecksumAt);
    n.offset = getLe<std::uint64_t>(r + kNodeOffsetAt);
    n.byteSize = getLe<std::uint64_t>(r + kNodeByteSizeAt);
    return n;
}

}  // namespace pcvr::cloud::detail
