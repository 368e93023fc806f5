#include "cloud/store/Store.h"

#include "cloud/store/detail/StoreFormat.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

namespace pcvr::cloud {
namespace {

using namespace detail;

std::string hex32(std::uint32_t v) {
    std::ostringstream s;
    s << "0x" << std::hex << v;
    return s.str();
}

// Up to bytes at offset, fewer at the end of the source: the count read, or the source's error
// (a failed read, a remote source's after its retries).
Result<std::size_t> readUpTo(const ByteSource& source, std::uint64_t offset, void* dst,
                             std::size_t bytes) {
    const std::uint64_t left = offset < source.size() ? source.size() - offset : 0;
    const auto n = static_cast<std::size_t>(std::min<std::uint64_t>(bytes, left));
    PCVR_TRY(source.read(offset, dst, n));
    return n;
}

bool finiteBox(const Box3d& b) {
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(b.min[a]) || !std::isfinite(b.max[a]) || b.min[a] > b.max[a])
            return false;
    return true;
}

// Inside b, each axis widened by slack times the box's size on that axis and by double rounding:
// the builder's origins are box centres, its float offsets are within 2^-24 of their magnitude.
bool withinBox(const glm::dvec3& p, const Box3d& b, double slack) {
    for (int a = 0; a < 3; ++a) {
        const double pad = slack * (b.max[a] - b.min[a]) + 1e-9 +
                           1e-15 * std::max(std::abs(b.min[a]), std::abs(b.max[a]));
        if (!(p[a] >= b.min[a] - pad && p[a] <= b.max[a] + pad)) return false;
    }
    return true;
}

std::string vec3Text(const glm::dvec3& v) {
    std::ostringstream s;
    s << "(" << v.x << ", " << v.y << ", " << v.z << ")";
    return s.str();
}

// Each layer's subtree keeps the builder's rule (every node K points but at most one, ceil(points
// / K) nodes), the subtrees are disjoint, and every other node holds no point.
Status checkLayers(const std::string& name, std::uint64_t at, const StoreHeader& h,
                   std::span<const StoreNode> nodes) {
    const std::vector<std::uint8_t> of = storeNodeLayers(h, nodes);
    std::vector<std::uint64_t> points(h.layers.size(), 0);
    std::vector<std::uint32_t> count(h.layers.size(), 0), partial(h.layers.size(), 0);
    std::uint64_t total = 0;
    for (std::size_t l = 0; l < h.layers.size(); ++l) {
        const StoreLayer& layer = h.layers[l];
        const std::string what = "layer " + std::to_string(l) + " (" + layer.name + "): ";
        if (layer.points == 0 ? layer.nodes != 0
                              : layer.root >= nodes.size() || of[layer.root] != l)
            return badInputAt(name, at, what + "invalid or shared root");
        total += layer.points;
    }
    for (std::size_t i = 0; i < nodes.size(); ++i) {
        if (of[i] == kNoStoreLayer) {
            if (nodes[i].points != 0)
                return badInputAt(name, at,
                                  "node " + std::to_string(i) + " is in no layer but holds points");
            continue;
        }
        points[of[i]] += nodes[i].points;
        ++count[of[i]];
        if (nodes[i].points != h.nodePoints) ++partial[of[i]];
    }
    for (std::size_t l = 0; l < h.layers.size(); ++l) {
        const StoreLayer& layer = h.layers[l];
        const std::uint64_t expected = (layer.points + h.nodePoints - 1) / h.nodePoints;
        if (points[l] != layer.points || count[l] != layer.nodes || layer.nodes != expected ||
            partial[l] > 1)
            return badInputAt(name, at,
                              "layer " + std::to_string(l) + " (" + layer.name +
                                  "): its subtree is not balanced (" + std::to_string(count[l]) +
                                  " nodes, " + std::to_string(points[l]) + " points, " +
                                  std::to_string(partial[l]) + " partial nodes)");
    }
    if (total != h.points) return badInputAt(name, at, "the layers' points are not the store's");
    return Ok{};
}

}  // namespace

std::vector<std::uint8_t> storeNodeLayers(const StoreHeader& header,
                                          std::span<const StoreNode> nodes) {
    std::vector<std::uint8_t> of(nodes.size(), kNoStoreLayer);
    // Breadth-first order: a node's parent comes before it, so one pass hands layers down.
    for (std::size_t l = 0; l < header.layers.size(); ++l) {
        const StoreLayer& layer = header.layers[l];
        if (layer.points > 0 && layer.root < nodes.size() && of[layer.root] == kNoStoreLayer)
            of[layer.root] = static_cast<std::uint8_t>(l);
    }
    for (std::size_t i = 1; i < nodes.size(); ++i) {
        const std::int32_t parent = nodes[i].parent;
        if (of[i] == kNoStoreLayer && parent >= 0 && static_cast<std::size_t>(parent) < i)
            of[i] = of[static_cast<std::size_t>(parent)];
    }
    return of;
}

std::size_t storeBytesPerPoint(std::uint32_t attributes, int colorDepth) {
    std::size_t bytes = 3 * sizeof(float);
    if (attributes & kRgb) bytes += colorDepth == 16 ? 8 : 4;
    if (attributes & kIntensity) bytes += 2;
    if (attributes & kClassification) bytes += 1;
    return bytes;
}

bool isStoreFile(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    char magic[sizeof(kStoreMagic)] = {};
    in.read(magic, sizeof(magic));
    return in.gcount() == sizeof(magic) && std::memcmp(magic, kStoreMagic, sizeof(magic)) == 0;
}

Store::~Store() = default;

Result<std::unique_ptr<Store>> Store::open(const std::filesystem::path& file) {
    auto bytes = openFileBytes(file);
    if (!bytes) return bytes.error();
    return open(std::move(bytes).value());
}

Result<std::unique_ptr<Store>> Store::open(std::shared_ptr<const ByteSource> bytes) {
    const std::string name = bytes->name();
    std::unique_ptr<Store> store(new Store());
    store->mPath = name;
    store->mName = name;
    store->mBytes = std::move(bytes);
    const std::uint64_t actualSize = store->mBytes->size();

    std::array<unsigned char, kStoreHeaderSize> hb{};
    auto read = readUpTo(*store->mBytes, 0, hb.data(), hb.size());
    if (!read) return read.error();
    const auto got = static_cast<long long>(*read);
    if (got < static_cast<long long>(sizeof(kStoreMagic)) ||
        std::memcmp(hb.data(), kStoreMagic, sizeof(kStoreMagic)) != 0)
        return badInputAt(name, 0, "not a pcvr store (bad magic)");
    if (got < static_cast<long long>(kStoreHeaderSize))
        return badInputAt(name, static_cast<unsigned long long>(got),
                          "truncated header: " + std::to_string(got) + " of " +
                              std::to_string(kStoreHeaderSize) + " bytes");
    const std::uint32_t version = getLe<std::uint32_t>(&hb[kHeaderVersionAt]);
    if (version != kStoreVersion)
        return badInputAt(name, kHeaderVersionAt,
                          "unsupported store version " + std::to_string(version) +
                              " (this build reads version " + std::to_string(kStoreVersion) + ")");
    const std::uint32_t headerCrc = getLe<std::uint32_t>(&hb[kHeaderChecksumAt]);
    const std::uint32_t headerActual = crc32c(hb.data(), kHeaderChecksumAt);
    if (headerCrc != headerActual)
        return badInputAt(name, kHeaderChecksumAt,
                          "header checksum mismatch (stored " + hex32(headerCrc) + ", computed " +
                              hex32(headerActual) + ")");
    if (getLe<std::uint32_t>(&hb[kHeaderHeaderSizeAt]) != kStoreHeaderSize)
        return badInputAt(name, kHeaderHeaderSizeAt, "unexpected header size");
    if (getLe<std::uint32_t>(&hb[kHeaderRecordSizeAt]) != kStoreNodeRecordSize)
        return badInputAt(name, kHeaderRecordSizeAt, "unexpected node record size");

    const HeaderFields f = decodeHeader(hb);
    const StoreHeader& h = f.header;
    if (h.fileSize != actualSize)
        return badInputAt(name, kHeaderFileSizeAt,
                          "file has " + std::to_string(actualSize) + " bytes, header says " +
                              std::to_string(h.fileSize) +
                              (actualSize < h.fileSize ? " (truncated)" : " (trailing data)"));
    if (h.nodePoints < kMinNodePoints || h.nodePoints > kMaxNodePoints)
        return badInputAt(name, kHeaderNodePointsAt,
                          "node size " + std::to_string(h.nodePoints) + " out of range");
    const std::uint32_t flags = getLe<std::uint32_t>(&hb[kHeaderFlagsAt]);
    if (flags & ~kKnownFlags)
        return badInputAt(name, kHeaderFlagsAt, "unknown flags " + hex32(flags));
    const bool tile = (flags & kFlagTile) != 0;
    if (tile && h.merged)
        return badInputAt(name, kHeaderFlagsAt, "a store cannot be both a tile and merged");
    if (h.sourceTree && (tile || h.merged))
        return badInputAt(name, kHeaderFlagsAt,
                          "a copied source tree cannot be a tile or merged from tiles");
    const bool layered = (flags & kFlagLayered) != 0;
    if (layered && (tile || h.merged || h.sourceTree))
        return badInputAt(name, kHeaderFlagsAt,
                          "a layered store cannot be a tile, merged or a copied source tree");
    if (!layered && f.layerTableBytes != 0)
        return badInputAt(name, kHeaderLayerTableAt, "a layer table without layers");
    // Merged stores and copied source trees: nodes of 0..K points, any number of them. Layered
    // stores: the same, and each layer's subtree keeps the builder's rule (checked below).
    const bool freeNodes = h.merged || h.sourceTree || layered;
    if (tile || h.merged) {
        const Tiling& t = h.tiling;
        const std::uint64_t cells = std::uint64_t{t.gridX} * t.gridY;
        if (t.gridX == 0 || t.gridY == 0 || cells > kMaxTiles ||
            (tile && (h.subset.count != cells || h.subset.index >= h.subset.count)) ||
            (h.merged && (h.mergedTiles == 0 || h.mergedTiles > cells)))
            return badInputAt(name, kHeaderSubsetAt, "invalid subset or tiling");
        if (!std::isfinite(t.minX) || !std::isfinite(t.minY) || !std::isfinite(t.maxX) ||
            !std::isfinite(t.maxY) || t.minX > t.maxX || t.minY > t.maxY)
            return badInputAt(name, kHeaderTilingAt, "invalid tiling bounds");
        if (h.inputPoints < h.points)
            return badInputAt(name, kHeaderInputPointsAt,
                              "the inputs' " + std::to_string(h.inputPoints) +
                                  " points are fewer than the store's");
    }
    const std::uint64_t expectedNodes = (h.points + h.nodePoints - 1) / h.nodePoints;
    if (h.points == 0 && !tile) return badInputAt(name, kHeaderPointsAt, "store holds no point");
    if (freeNodes ? h.nodeCount < expectedNodes || h.nodeCount == 0 : h.nodeCount != expectedNodes)
        return badInputAt(name, kHeaderNodeCountAt,
                          std::to_string(h.nodeCount) + " nodes inconsistent with " +
                              std::to_string(h.points) + " points of " +
                              std::to_string(h.nodePoints) + " per node");
    if ((h.attributes & ~kStoreAttributes) != 0)
        return badInputAt(name, kHeaderAttributesAt, "unknown attribute bits");
    const bool rgb = (h.attributes & kRgb) != 0;
    if ((rgb && h.colorDepth != 8 && h.colorDepth != 16) || (!rgb && h.colorDepth != 0))
        return badInputAt(
            name, kHeaderColorDepthAt,
            "colour depth " + std::to_string(h.colorDepth) + " inconsistent with the attributes");
    if (h.points == 0 ? h.bounds.min != glm::dvec3(0.0) || h.bounds.max != glm::dvec3(0.0)
                      : !finiteBox(h.bounds))
        return badInputAt(name, kHeaderBoundsAt, "invalid bounds");
    if ((getLe<std::uint32_t>(&hb[kHeaderUnitsFlagsAt]) & ~kUnitsFlags) != 0)
        return badInputAt(name, kHeaderUnitsFlagsAt, "unknown units flags");
    for (std::size_t at : {kHeaderUnitsAt, kHeaderUnitsAt + 8}) {
        const auto metres = getLe<double>(&hb[at]);
        if (!std::isfinite(metres) || metres < 0.0)
            return badInputAt(name, at, "invalid units (" + std::to_string(metres) + " m)");
    }
    if (const auto z = getLe<double>(&hb[kHeaderZScaledAt]); !std::isfinite(z) || z < 0.0)
        return badInputAt(name, kHeaderZScaledAt, "invalid z scale (" + std::to_string(z) + ")");
    if (h.ranges) {
        const ValueRanges& r = *h.ranges;
        if (r.intensity && r.intensity->lo > r.intensity->hi)
            return badInputAt(name, kHeaderRangesAt, "intensity range runs backwards");
        if (r.z && !(std::isfinite(r.z->lo) && std::isfinite(r.z->hi) && r.z->lo <= r.z->hi))
            return badInputAt(name, kHeaderRangesAt + 8, "invalid height range");
    }
    const std::uint64_t tableBytes = std::uint64_t{h.nodeCount} * kStoreNodeRecordSize;
    if (f.tableOffset != kStoreHeaderSize ||
        f.payloadOffset != f.tableOffset + tableBytes + f.layerTableBytes)
        return badInputAt(name, kHeaderTableOffsetAt, "inconsistent table or payload offset");
    if (f.payloadOffset > actualSize)
        return badInputAt(name, kHeaderNodeCountAt, "node table runs past the end of the file");

    std::vector<unsigned char> table(tableBytes);
    auto tread = readUpTo(*store->mBytes, f.tableOffset, table.data(), table.size());
    if (!tread) return tread.error();
    const std::uint64_t tgot = *tread;
    if (tgot != tableBytes) return badInputAt(name, f.tableOffset + tgot, "truncated node table");
    const std::uint32_t tableActual = crc32c(table.data(), table.size());
    if (tableActual != f.tableChecksum)
        return badInputAt(name, kHeaderTableChecksumAt,
                          "node table checksum mismatch (stored " + hex32(f.tableChecksum) +
                              ", computed " + hex32(tableActual) + ")");

    StoreHeader& header = store->mHeader;
    header = h;
    if (layered) {
        const std::uint64_t layersAt = f.tableOffset + tableBytes;
        std::vector<unsigned char> lt(f.layerTableBytes);
        auto lread = readUpTo(*store->mBytes, layersAt, lt.data(), lt.size());
        if (!lread) return lread.error();
        if (*lread != lt.size())
            return badInputAt(name, layersAt + *lread, "truncated layer table");
        auto layers = decodeLayers(lt, name, layersAt);
        if (!layers) return layers.error();
        header.layers = std::move(*layers);
    }

    store->mBytesPerPoint = storeBytesPerPoint(h.attributes, h.colorDepth);
    std::vector<StoreNode>& nodes = store->mNodes;
    nodes.resize(h.nodeCount);
    std::uint64_t sum = 0;
    std::uint32_t partial = 0;
    std::uint32_t maxDepth = 0;
    for (std::uint32_t i = 0; i < h.nodeCount; ++i) {
        const std::uint64_t at = f.tableOffset + std::uint64_t{i} * kStoreNodeRecordSize;
        StoreNode& n = nodes[i];
        n = decodeNode(&table[at - f.tableOffset]);
        const std::string node = "node " + std::to_string(i) + ": ";
        // Merged stores: the nodes above the tiles and the tiles' roots gave points upwards,
        // and an inner node above tiles of one point each may hold none.
        if ((n.points == 0 && !(freeNodes && n.childCount > 0)) || n.points > h.nodePoints)
            return badInputAt(name, at + kNodePointsAt,
                              node + "point count " + std::to_string(n.points) + " out of range");
        if (!freeNodes && n.points != h.nodePoints && ++partial > 1)
            return badInputAt(name, at + kNodePointsAt, node + "a second partial node");
        sum += n.points;
        if (n.childCount > 2 || (n.childCount == 0) != (n.firstChild < 0) ||
            (n.childCount > 0 &&
             (static_cast<std::uint32_t>(n.firstChild) <= i ||
              std::uint64_t{static_cast<std::uint32_t>(n.firstChild)} + n.childCount >
                  h.nodeCount)))
            return badInputAt(name, at + kNodeFirstChildAt, node + "invalid children");
        if (i == 0) {
            if (n.parent != -1 || n.depth != 0)
                return badInputAt(name, at + kNodeParentAt, node + "the root has a parent");
        } else {
            if (n.parent < 0 || static_cast<std::uint32_t>(n.parent) >= i)
                return badInputAt(name, at + kNodeParentAt, node + "invalid parent");
            const StoreNode& p = nodes[static_cast<std::uint32_t>(n.parent)];
            if (p.firstChild < 0 || i < static_cast<std::uint32_t>(p.firstChild) ||
                i >= static_cast<std::uint32_t>(p.firstChild) + p.childCount)
                return badInputAt(name, at + kNodeParentAt, node + "parent does not list it");
            if (n.depth != p.depth + 1)
                return badInputAt(name, at + kNodeDepthAt, node + "depth inconsistent with parent");
        }
        maxDepth = std::max(maxDepth, n.depth);
        if (!finiteBox(n.bounds)) return badInputAt(name, at, node + "invalid bounds");
        if (!withinBox(n.origin, n.bounds, 0.0))
            return badInputAt(name, at + kNodeOriginAt,
                              node + "origin " + vec3Text(n.origin) +
                                  " is not a finite position inside the node's bounds");
        if (n.byteSize != std::uint64_t{n.points} * store->mBytesPerPoint)
            return badInputAt(name, at + kNodeByteSizeAt, node + "payload size inconsistent");
        if (n.offset < f.payloadOffset || n.offset > actualSize ||
            n.byteSize > actualSize - n.offset)
            return badInputAt(name, at + kNodeOffsetAt, node + "payload past the end of the file");
    }
    // Every non-root node names a parent that lists it, and every listed child index is in
    // range; counting children then shows the links form one tree (no node listed twice).
    std::uint64_t listed = 0;
    for (const StoreNode& n : nodes) listed += n.childCount;
    if (h.nodeCount > 0 && listed != h.nodeCount - 1u)
        return badInputAt(name, f.tableOffset, "node links do not form a tree");
    if (sum != h.points)
        return badInputAt(name, kHeaderPointsAt,
                          "nodes hold " + std::to_string(sum) + " points, header says " +
                              std::to_string(h.points));
    if (maxDepth != h.depth)
        return badInputAt(name, kHeaderDepthAt, "depth inconsistent with the node table");
    if (layered) PCVR_TRY(checkLayers(name, f.tableOffset + tableBytes, header, nodes));
    return store;
}

Result<NodePoints> Store::readNode(std::uint32_t index) const {
    const std::string name = mPath.string();
    if (index >= mNodes.size())
        return badInput(name, "",
                        "node " + std::to_string(index) + " out of range (" +
                            std::to_string(mNodes.size()) + " nodes)");
    const StoreNode& n = mNodes[index];
    const std::string node = "node " + std::to_string(index) + ": ";
    std::vector<unsigned char> bytes(n.byteSize);
    auto read = readUpTo(*mBytes, n.offset, bytes.data(), bytes.size());
    if (!read) {
        Error e = read.error();
        e.what = node + e.what;
        return e;
    }
    if (*read != n.byteSize) return badInputAt(name, n.offset + *read, node + "truncated payload");
    const std::uint32_t actual = crc32c(bytes.data(), bytes.size());
    if (actual != n.checksum)
        return badInputAt(name, n.offset,
                          node + "checksum mismatch (stored " + hex32(n.checksum) + ", computed " +
                              hex32(actual) + ")");

    NodePoints out;
    out.origin = n.origin;
    const std::size_t count = n.points;
    if (count == 0) return out;  // a merged store's empty inner node: no arrays to copy
    const unsigned char* p = bytes.data();
    out.offsets.resize(count);
    std::memcpy(out.offsets.data(), p, count * sizeof(glm::vec3));
    // A checksum only proves the bytes are those written; a payload written wrong (or forged with
    // a matching checksum) must still never put NaN, infinities or far-off points on the GPU.
    for (std::size_t i = 0; i < count; ++i)
        if (!withinBox(out.position(i), n.bounds, 1e-6))
            return badInputAt(name, n.offset + i * sizeof(glm::vec3),
                              node + "point " + std::to_string(i) + " at " +
                                  vec3Text(out.position(i)) + " lies outside the node's bounds " +
                                  vec3Text(n.bounds.min) + " - " + vec3Text(n.bounds.max));
    p += count * sizeof(glm::vec3);
    if (mHeader.attributes & kRgb) {
        if (mHeader.colorDepth == 16) {
            out.rgba16.resize(count);
            std::memcpy(out.rgba16.data(), p, count * sizeof(glm::u16vec4));
            p += count * sizeof(glm::u16vec4);
        } else {
            out.rgba8.resize(count);
            std::memcpy(out.rgba8.data(), p, count * sizeof(glm::u8vec4));
            p += count * sizeof(glm::u8vec4);
        }
    }
    if (mHeader.attributes & kIntensity) {
        out.intensity.resize(count);
        std::memcpy(out.intensity.data(), p, count * sizeof(std::uint16_t));
        p += count * sizeof(std::uint16_t);
    }
    if (mHeader.attributes & kClassification) {
        out.classification.assign(p, p + count);
    }
    return out;
}

}  // namespace pcvr::cloud
