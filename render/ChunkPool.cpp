#include "render/ChunkPool.h"

#include "render/Layers.h"
#include "render/detail/PointPacking.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <string>

namespace pcvr::render {
namespace {

/** The ranges of a node's points (a store without ranges in its header: its root). */
cloud::ValueRanges rangesOfNode(const cloud::NodePoints& node) {
    cloud::PointChunk chunk;
    const std::size_t n = node.size();
    chunk.reset((node.intensity.size() == n ? cloud::kIntensity : 0u) |
                (node.rgba8.size() == n || node.rgba16.size() == n ? cloud::kRgb : 0u));
    for (std::size_t i = 0; i < n; ++i) {
        chunk.position.push_back(node.position(i));
        if (chunk.has(cloud::kIntensity)) chunk.intensity.push_back(node.intensity[i]);
        if (chunk.has(cloud::kRgb))
            chunk.rgb.push_back(node.rgba8.size() == n ? glm::u16vec3(node.rgba8[i])
                                                       : glm::u16vec3(node.rgba16[i]));
    }
    return cloud::rangesOf(chunk);
}

}  // namespace

void packNode(const cloud::NodePoints& points, const NodeColoring& coloring,
              detail::PackedPoint* out) {
    const std::size_t n = points.size();
    for (std::size_t i = 0; i < n; ++i) std::memcpy(out[i].offset, &points.offsets[i], 12);
    const detail::ColorMapping& m = coloring.mapping;
    const bool rgb8 = coloring.colorDepth == 8 && points.rgba8.size() == n;
    const bool rgb16 = coloring.colorDepth == 16 && points.rgba16.size() == n;
    const bool has =
        n > 0 &&
        (m.source == detail::ColorSource::Rgb              ? rgb8 || rgb16
         : m.source == detail::ColorSource::Intensity      ? points.intensity.size() == n
         : m.source == detail::ColorSource::Classification ? points.classification.size() == n
                                                           : true);
    switch (has ? m.source : detail::ColorSource::Elevation) {
        case detail::ColorSource::Rgb:
            if (rgb8)
                detail::packRgb(
                    n, [&](std::size_t i) { return points.rgba8[i]; }, m.rgbMax, out);
            else
                detail::packRgb(
                    n, [&](std::size_t i) { return points.rgba16[i]; }, m.rgbMax, out);
            break;
        case detail::ColorSource::Intensity:
            detail::packIntensity(points.intensity, m.intensity, out);
            break;
        case detail::ColorSource::Classification:
            detail::packPalette(points.classification, detail::classColor, out);
            break;
        case detail::ColorSource::Constant:
            for (std::size_t i = 0; i < n; ++i) out[i].rgba = detail::constantColor(m.constant);
            break;
        case detail::ColorSource::Return:
        case detail::ColorSource::Elevation:
            detail::packHeight(
                n,
                [&](std::size_t i) {
                    return points.origin.z + static_cast<double>(points.offsets[i].z);
                },
                m.zLo, m.zHi, out);
            break;
    }
    if (coloring.layers) {
        const NodeLayers& l = *coloring.layers;
        detail::applyLayers(l.layers, layersOf(l.layers, l.sceneCloud, points), out,
                            [&](std::size_t layer) {
                                std::vector<detail::PackedPoint> colored(n);
                                packNode(points, l.coloring[layer], colored.data());
                                return colored;
                            });
    }
}

std::shared_ptr<const NodeLayers> nodeLayersFor(const cloud::StoreHeader& header,
                                                const cloud::NodePoints& root,
                                                const NodeColoring& base,
                                                const std::vector<LayerSettings>& layers,
                                                int sceneCloud) {
    if (layers.empty()) return nullptr;
    auto out = std::make_shared<NodeLayers>();
    out->layers = layers;
    out->sceneCloud = sceneCloud;
    for (const LayerSettings& layer : layers) {
        NodeColoring c = layer.color ? coloringFor(header, root, *layer.color) : base;
        c.layers = nullptr;
        out->coloring.push_back(std::move(c));
    }
    return out;
}

NodeColoring coloringFor(const cloud::StoreHeader& header, const cloud::NodePoints& root,
                         const ColorSettings& color) {
    NodeColoring c;
    c.colorDepth = header.colorDepth;
    detail::ColorAttributes has;
    has.rgb = (header.attributes & cloud::kRgb) && (c.colorDepth == 8 || c.colorDepth == 16);
    has.intensity = (header.attributes & cloud::kIntensity) != 0;
    has.classification = (header.attributes & cloud::kClassification) != 0;
    c.mapping = detail::colorMapping(color, header.ranges ? *header.ranges : rangesOfNode(root),
                                     has, c.colorDepth);
    return c;
}

Result<std::unique_ptr<ChunkPool>> ChunkPool::create(std::uint32_t chunkPoints,
                                                     std::uint32_t chunkCount) {
    const std::uint64_t vertices = std::uint64_t{chunkPoints} * chunkCount;
    if (chunkPoints == 0 || chunkCount == 0 ||
        vertices > static_cast<std::uint64_t>(std::numeric_limits<GLint>::max()))
        return badInput("chunk pool", "",
                        std::to_string(chunkCount) + " chunks of " + std::to_string(chunkPoints) +
                            " points: need 1 to 2^31 - 1 vertices in all");
    std::unique_ptr<ChunkPool> pool(new ChunkPool());
    pool->mChunkPoints = chunkPoints;
    pool->mVertexArray = gl::VertexArray::create();
    pool->mVertexArray.attribute(0, 0, 3, GL_FLOAT, false, offsetof(detail::PackedPoint, offset));
    pool->mVertexArray.attribute(1, 0, 4, GL_UNSIGNED_BYTE, true,
                                 offsetof(detail::PackedPoint, rgba));
    PCVR_TRY(pool->reserve(chunkCount, chunkCount));
    return pool;
}

Status ChunkPool::reserve(std::uint32_t chunks, std::uint32_t maxChunks) {
    const auto old = static_cast<std::uint32_t>(mChunks.size());
    chunks =
        std::min({chunks, std::max(maxChunks, old),
                  static_cast<std::uint32_t>(std::numeric_limits<GLint>::max() / mChunkPoints)});
    if (chunks <= old) return Ok{};
    const std::uint64_t bytes = std::uint64_t{chunks} * mChunkPoints * sizeof(detail::PackedPoint);
    gl::Buffer buffer = gl::Buffer::create(bytes, nullptr, GL_DYNAMIC_STORAGE_BIT);
    // Only running out of memory is expected here; other errors would be bugs for the debug
    // context to report.
    if (glGetError() == GL_OUT_OF_MEMORY)
        return Error{ErrorKind::Other, "chunk pool", "",
                     "cannot allocate " + std::to_string(bytes) + " bytes of GPU memory"};
    if (mBuffer)
        glCopyNamedBufferSubData(mBuffer.id(), buffer.id(), 0, 0,
                                 static_cast<GLsizeiptr>(mBuffer.size()));
    mBuffer = std::move(buffer);
    mVertexArray.bindBuffer(0, mBuffer, 0, sizeof(detail::PackedPoint));
    mChunks.resize(chunks);
    // The new chunks go under the free ones, lowest index last, as create() lays them out.
    std::vector<std::uint32_t> added;
    for (std::uint32_t i = chunks; i-- > old;) added.push_back(i);
    mFree.insert(mFree.begin(), added.begin(), added.end());
    return Ok{};
}

void ChunkPool::beginFrame() {
    ++mFrame;
}

void ChunkPool::touch(std::uint32_t chunk) {
    mChunks[chunk].lastUse = ++mClock;
    mChunks[chunk].frame = mFrame;
}

std::optional<std::uint32_t> ChunkPool::use(Key key) {
    auto it = mChunkOf.find(key);
    if (it == mChunkOf.end()) return std::nullopt;
    touch(it->second);
    return it->second;
}

std::optional<std::uint32_t> ChunkPool::upload(Key key, const cloud::NodePoints& points,
                                               const NodeColoring& coloring) {
    if (points.size() > mChunkPoints) return std::nullopt;
    std::uint32_t chunk = 0;
    if (auto it = mChunkOf.find(key); it != mChunkOf.end()) {
        chunk = it->second;
    } else if (!mFree.empty()) {
        chunk = mFree.back();
        mFree.pop_back();
    } else {
        // The least recently used chunk that this frame has not pinned; ties cannot happen
        // since every use takes a new clock value.
        std::optional<std::uint32_t> victim;
        for (std::uint32_t i = 0; i < mChunks.size(); ++i) {
            const Chunk& c = mChunks[i];
            if (c.frame == mFrame) continue;
            if (!victim || c.lastUse < mChunks[*victim].lastUse) victim = i;
        }
        if (!victim) return std::nullopt;
        chunk = *victim;
        mChunkOf.erase(mChunks[chunk].key);
        ++mEvictions;
    }
    Chunk& c = mChunks[chunk];
    c.used = true;
    c.key = key;
    c.points = static_cast<std::uint32_t>(points.size());
    c.origin = points.origin;
    mChunkOf[key] = chunk;
    touch(chunk);
    if (!points.size()) return chunk;
    std::vector<detail::PackedPoint> packed(points.size());
    packNode(points, coloring, packed.data());
    mBuffer.update(std::uint64_t{chunk} * mChunkPoints * sizeof(detail::PackedPoint),
                   packed.size() * sizeof(detail::PackedPoint), packed.data());
    ++mUploads;
    return chunk;
}

std::uint32_t ChunkPool::release(const std::function<bool(Key)>& which) {
    std::uint32_t freed = 0;
    for (std::uint32_t chunk = 0; chunk < mChunks.size(); ++chunk) {
        Chunk& c = mChunks[chunk];
        if (!c.used || c.frame == mFrame || !which(c.key)) continue;
        mChunkOf.erase(c.key);
        c = Chunk{};
        // mFree keeps the lowest index last: uploads fill the pool from its start.
        mFree.insert(std::upper_bound(mFree.begin(), mFree.end(), chunk, std::greater<>()), chunk);
        ++freed;
    }
    return freed;
}

DrawNode ChunkPool::drawNode(std::uint32_t chunk) const {
    if (chunk >= mChunks.size() || !mChunks[chunk].used) return DrawNode{chunk, 0, {}};
    return DrawNode{chunk, mChunks[chunk].points, mChunks[chunk].origin};
}

}  // namespace pcvr::render
