#include "cloud/store/detail/StoreFormat.h"

#include "core/Log.h"
#include "geo/Crs.h"

#include <cmath>
#include <string>

namespace pcvr::cloud::detail {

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
    putLe<std::uint32_t>(&b[kHeaderFlagsAt],
                         (h.crs ? kFlagCrs : 0u) | (h.subset.count ? kFlagTile : 0u) |
                             (h.merged ? kFlagMerged : 0u) | (h.ranges ? kFlagRanges : 0u) |
                             (h.sourceTree ? kFlagSourceTree : 0u) |
                             (h.layers.empty() ? 0u : kFlagLayered));
    putLe<std::uint32_t>(&b[kHeaderLayerTableAt], f.layerTableBytes);
    for (int a = 0; a < 3; ++a) {
        putLe<double>(&b[kHeaderBoundsAt + 8 * a], h.bounds.min[a]);
        putLe<double>(&b[kHeaderBoundsAt + 24 + 8 * a], h.bounds.max[a]);
    }
    putLe<std::uint64_t>(&b[kHeaderTableOffsetAt], f.tableOffset);
    putLe<std::uint64_t>(&b[kHeaderPayloadOffsetAt], f.payloadOffset);
    putLe<std::uint64_t>(&b[kHeaderFileSizeAt], h.fileSize);
    putLe<std::uint32_t>(&b[kHeaderTableChecksumAt], f.tableChecksum);
    if (h.subset.count || h.merged) {
        putLe<std::uint32_t>(&b[kHeaderSubsetAt], h.subset.index);
        putLe<std::uint32_t>(&b[kHeaderSubsetAt + 4], h.subset.count);
        putLe<std::uint32_t>(&b[kHeaderGridAt], h.tiling.gridX);
        putLe<std::uint32_t>(&b[kHeaderGridAt + 4], h.tiling.gridY);
        putLe<double>(&b[kHeaderTilingAt], h.tiling.minX);
        putLe<double>(&b[kHeaderTilingAt + 8], h.tiling.minY);
        putLe<double>(&b[kHeaderTilingAt + 16], h.tiling.maxX);
        putLe<double>(&b[kHeaderTilingAt + 24], h.tiling.maxY);
        putLe<std::uint64_t>(&b[kHeaderInputPointsAt], h.inputPoints);
        putLe<std::uint32_t>(&b[kHeaderMergedTilesAt], h.mergedTiles);
    }
    if (h.units) {
        putLe<double>(&b[kHeaderUnitsAt], h.units->horizontalM.value_or(0.0));
        putLe<double>(&b[kHeaderUnitsAt + 8], h.units->verticalM.value_or(0.0));
        putLe<std::uint32_t>(&b[kHeaderUnitsFlagsAt],
                             kUnitsKnown | (h.units->geographic ? kUnitsGeographic : 0u) |
                                 (h.units->verticalAssumed ? kUnitsVerticalAssumed : 0u) |
                                 (h.units->geocentric ? kUnitsGeocentric : 0u));
        if (h.units->zScaled != 1.0) putLe<double>(&b[kHeaderZScaledAt], h.units->zScaled);
    }
    if (h.ranges) {
        const ValueRanges& r = *h.ranges;
        putLe<std::uint16_t>(&b[kHeaderRangesAt], r.intensity ? r.intensity->lo : 0);
        putLe<std::uint16_t>(&b[kHeaderRangesAt + 2], r.intensity ? r.intensity->hi : 0);
        putLe<std::uint16_t>(&b[kHeaderRangesAt + 4], r.rgbWhite.value_or(0));
        putLe<double>(&b[kHeaderRangesAt + 8], r.z ? r.z->lo : 0.0);
        putLe<double>(&b[kHeaderRangesAt + 16], r.z ? r.z->hi : 0.0);
    }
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
    const std::uint32_t flags = getLe<std::uint32_t>(&b[kHeaderFlagsAt]);
    h.crs = (flags & kFlagCrs) != 0;
    h.merged = (flags & kFlagMerged) != 0;
    h.sourceTree = (flags & kFlagSourceTree) != 0;
    if (flags & (kFlagTile | kFlagMerged)) {
        h.subset.index = getLe<std::uint32_t>(&b[kHeaderSubsetAt]);
        h.subset.count = getLe<std::uint32_t>(&b[kHeaderSubsetAt + 4]);
        h.tiling.gridX = getLe<std::uint32_t>(&b[kHeaderGridAt]);
        h.tiling.gridY = getLe<std::uint32_t>(&b[kHeaderGridAt + 4]);
        h.tiling.minX = getLe<double>(&b[kHeaderTilingAt]);
        h.tiling.minY = getLe<double>(&b[kHeaderTilingAt + 8]);
        h.tiling.maxX = getLe<double>(&b[kHeaderTilingAt + 16]);
        h.tiling.maxY = getLe<double>(&b[kHeaderTilingAt + 24]);
        h.inputPoints = getLe<std::uint64_t>(&b[kHeaderInputPointsAt]);
        h.mergedTiles = getLe<std::uint32_t>(&b[kHeaderMergedTilesAt]);
    }
    if (!(flags & kFlagTile)) h.subset = Subset{0, 0};
    for (int a = 0; a < 3; ++a) {
        h.bounds.min[a] = getLe<double>(&b[kHeaderBoundsAt + 8 * a]);
        h.bounds.max[a] = getLe<double>(&b[kHeaderBoundsAt + 24 + 8 * a]);
    }
    if (flags & kFlagRanges) {
        ValueRanges r;
        if (h.attributes & kIntensity)
            r.intensity = ValueRange<std::uint16_t>{getLe<std::uint16_t>(&b[kHeaderRangesAt]),
                                                    getLe<std::uint16_t>(&b[kHeaderRangesAt + 2])};
        if (h.attributes & kRgb) r.rgbWhite = getLe<std::uint16_t>(&b[kHeaderRangesAt + 4]);
        r.z = ValueRange<double>{getLe<double>(&b[kHeaderRangesAt + 8]),
                                 getLe<double>(&b[kHeaderRangesAt + 16])};
        h.ranges = r;
    }
    f.layerTableBytes = getLe<std::uint32_t>(&b[kHeaderLayerTableAt]);
    f.tableOffset = getLe<std::uint64_t>(&b[kHeaderTableOffsetAt]);
    f.payloadOffset = getLe<std::uint64_t>(&b[kHeaderPayloadOffsetAt]);
    h.fileSize = getLe<std::uint64_t>(&b[kHeaderFileSizeAt]);
    f.tableChecksum = getLe<std::uint32_t>(&b[kHeaderTableChecksumAt]);
    const auto unitsFlags = getLe<std::uint32_t>(&b[kHeaderUnitsFlagsAt]);
    if (unitsFlags & kUnitsKnown) {
        LinearUnits u;
        const auto horizontal = getLe<double>(&b[kHeaderUnitsAt]);
        const auto vertical = getLe<double>(&b[kHeaderUnitsAt + 8]);
        if (horizontal > 0.0) u.horizontalM = horizontal;
        if (vertical > 0.0) u.verticalM = vertical;
        u.geographic = (unitsFlags & kUnitsGeographic) != 0;
        u.verticalAssumed = (unitsFlags & kUnitsVerticalAssumed) != 0;
        u.geocentric = (unitsFlags & kUnitsGeocentric) != 0;
        if (const auto z = getLe<double>(&b[kHeaderZScaledAt]); z > 0.0) u.zScaled = z;
        u.horizontalName = u.geographic    ? "degree"
                           : u.horizontalM ? geo::linearUnitName(*u.horizontalM)
                                           : "";
        u.verticalName = u.verticalM ? geo::linearUnitName(*u.verticalM) : "";
        h.units = u;
    }
    return f;
}

std::optional<LinearUnits> commonUnits(std::span<const std::optional<LinearUnits>> inputs) {
    if (inputs.empty() || !inputs.front()) return std::nullopt;
    const LinearUnits& first = *inputs.front();
    for (std::size_t i = 1; i < inputs.size(); ++i) {
        if (!inputs[i]) return std::nullopt;
        const LinearUnits& u = *inputs[i];
        if (u.horizontalM != first.horizontalM || u.verticalM != first.verticalM ||
            u.geographic != first.geographic || u.geocentric != first.geocentric ||
            u.zScaled != first.zScaled) {
            logWarn("input " + std::to_string(i + 1) +
                    " of the store has other linear units than the first; the store keeps none");
            return std::nullopt;
        }
    }
    return first;
}

std::vector<unsigned char> encodeLayers(const std::vector<StoreLayer>& layers) {
    std::vector<unsigned char> out(4);
    putLe<std::uint32_t>(out.data(), static_cast<std::uint32_t>(layers.size()));
    for (const StoreLayer& l : layers) {
        unsigned char fixed[60] = {};
        putLe<std::uint32_t>(fixed, l.root);
        putLe<std::uint32_t>(fixed + 4, l.nodes);
        putLe<std::uint64_t>(fixed + 8, l.points);
        putLe<std::uint32_t>(fixed + 16, l.classes ? 1u : 0u);
        if (l.classes)
            for (int w = 0; w < 4; ++w) putLe<std::uint64_t>(fixed + 20 + 8 * w, (*l.classes)[w]);
        putLe<std::uint32_t>(fixed + 52, static_cast<std::uint32_t>(l.name.size()));
        putLe<std::uint32_t>(fixed + 56, static_cast<std::uint32_t>(l.rule.size()));
        out.insert(out.end(), fixed, fixed + sizeof(fixed));
        out.insert(out.end(), l.name.begin(), l.name.end());
        out.insert(out.end(), l.rule.begin(), l.rule.end());
    }
    const std::uint32_t crc = crc32c(out.data(), out.size());
    out.resize(out.size() + 4);
    putLe<std::uint32_t>(out.data() + out.size() - 4, crc);
    return out;
}

Result<std::vector<StoreLayer>> decodeLayers(std::span<const unsigned char> b,
                                             const std::string& name, std::uint64_t at) {
    if (b.size() < 8) return badInputAt(name, at, "layer table too short");
    const std::size_t body = b.size() - 4;
    if (crc32c(b.data(), body) != getLe<std::uint32_t>(b.data() + body))
        return badInputAt(name, at + body, "layer table checksum mismatch");
    const auto count = getLe<std::uint32_t>(b.data());
    if (count == 0 || count > kMaxStoreLayers)
        return badInputAt(name, at, "layer count " + std::to_string(count) + " out of range");
    std::vector<StoreLayer> layers(count);
    std::size_t p = 4;
    for (StoreLayer& l : layers) {
        if (body - p < 60) return badInputAt(name, at + p, "layer table truncated");
        const unsigned char* f = b.data() + p;
        l.root = getLe<std::uint32_t>(f);
        l.nodes = getLe<std::uint32_t>(f + 4);
        l.points = getLe<std::uint64_t>(f + 8);
        const auto hasClasses = getLe<std::uint32_t>(f + 16);
        if (hasClasses > 1) return badInputAt(name, at + p + 16, "invalid class set flag");
        if (hasClasses) {
            std::array<std::uint64_t, 4> bits{};
            for (int w = 0; w < 4; ++w) bits[w] = getLe<std::uint64_t>(f + 20 + 8 * w);
            l.classes = bits;
        }
        const std::uint64_t nameBytes = getLe<std::uint32_t>(f + 52);
        const std::uint64_t ruleBytes = getLe<std::uint32_t>(f + 56);
        p += 60;
        if (nameBytes == 0 || nameBytes + ruleBytes > body - p)
            return badInputAt(name, at + p - 8, "layer name or rule out of range");
        l.name.assign(reinterpret_cast<const char*>(b.data() + p), nameBytes);
        l.rule.assign(reinterpret_cast<const char*>(b.data() + p + nameBytes), ruleBytes);
        p += nameBytes + ruleBytes;
    }
    if (p != body) return badInputAt(name, at + p, "trailing bytes in the layer table");
    return layers;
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
