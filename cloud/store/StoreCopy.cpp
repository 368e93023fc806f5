#include "cloud/store/StoreCopy.h"

#include "cloud/store/detail/StoreFormat.h"
#include "core/AtomicFile.h"

#include <algorithm>
#include <cstring>
#include <vector>

namespace pcvr::cloud {

using namespace detail;

Result<StoreCopyStats> copyToStore(const LodSource& source, const std::filesystem::path& store) {
    const StoreHeader& in = source.header();
    const std::span<const StoreNode> nodes = source.nodes();
    auto created = AtomicFile::create(store);
    if (!created) return created.error();
    AtomicFile out = std::move(created).value();

    HeaderFields fields;
    StoreHeader& h = fields.header;
    h.attributes = in.attributes & kStoreAttributes;
    h.colorDepth = (h.attributes & kRgb) ? (in.colorDepth == 8 ? 8 : 16) : 0;
    h.crs = in.crs;
    h.bounds = in.bounds;
    h.units = in.units;
    h.ranges = in.ranges;
    h.sourceTree = true;
    h.nodeCount = static_cast<std::uint32_t>(nodes.size());
    fields.tableOffset = kStoreHeaderSize;
    fields.payloadOffset = kStoreHeaderSize + nodes.size() * kStoreNodeRecordSize;
    const std::size_t bytesPerPoint = storeBytesPerPoint(h.attributes, h.colorDepth);

    std::vector<StoreNode> table(nodes.begin(), nodes.end());
    std::uint64_t at = fields.payloadOffset;
    std::vector<unsigned char> payload;
    for (std::uint32_t i = 0; i < table.size(); ++i) {
        auto points = source.readNode(i);
        if (!points) return points.error();
        const NodePoints& p = *points;
        const std::size_t n = p.size();
        StoreNode& node = table[i];
        node.points = static_cast<std::uint32_t>(n);
        node.origin = p.origin;
        // A box that a source knows only to its header's rounding is widened to its points,
        // which the store's reader checks every payload against.
        for (std::size_t k = 0; k < n; ++k) node.bounds.extend(p.position(k));
        payload.resize(n * bytesPerPoint);
        unsigned char* w = payload.data();
        const auto put = [&](const void* data, std::size_t bytes) {
            if (bytes) std::memcpy(w, data, bytes);
            w += bytes;
        };
        put(p.offsets.data(), n * sizeof(glm::vec3));
        if (h.attributes & kRgb) {
            if (h.colorDepth == 16) {
                std::vector<glm::u16vec4> c = p.rgba16;
                if (c.empty())
                    for (const glm::u8vec4& v : p.rgba8) c.emplace_back(v.r, v.g, v.b, 65535);
                put(c.data(), n * sizeof(glm::u16vec4));
            } else {
                put(p.rgba8.data(), n * sizeof(glm::u8vec4));
            }
        }
        if (h.attributes & kIntensity) put(p.intensity.data(), n * sizeof(std::uint16_t));
        if (h.attributes & kClassification) put(p.classification.data(), n);
        node.checksum = crc32c(payload.data(), payload.size());
        node.offset = at;
        node.byteSize = payload.size();
        PCVR_TRY(out.writeAt(payload.data(), payload.size(), at));
        at += payload.size();
        h.points += n;
        h.nodePoints = std::max<std::uint32_t>(h.nodePoints, node.points);
        h.depth = std::max(h.depth, node.depth);
    }
    // Boxes hold their subtrees: children come after their parents, so one backward pass grows
    // every parent by its children.
    for (std::size_t i = table.size(); i-- > 1;) {
        const StoreNode& c = table[i];
        table[static_cast<std::size_t>(c.parent)].bounds.extend(c.bounds);
    }
    for (const StoreNode& n : table) h.bounds.extend(n.bounds);
    h.nodePoints = std::max(h.nodePoints, kMinNodePoints);
    h.fileSize = at;
    std::vector<unsigned char> records(table.size() * kStoreNodeRecordSize);
    for (std::size_t i = 0; i < table.size(); ++i)
        encodeNode(table[i], &records[i * kStoreNodeRecordSize]);
    fields.tableChecksum = crc32c(records.data(), records.size());
    const auto header = encodeHeader(fields);
    PCVR_TRY(out.writeAt(records.data(), records.size(), kStoreHeaderSize));
    PCVR_TRY(out.writeAt(header.data(), header.size(), 0));
    PCVR_TRY(out.commit());
    return StoreCopyStats{h.points, h.nodeCount, h.fileSize};
}

}  // namespace pcvr::cloud
