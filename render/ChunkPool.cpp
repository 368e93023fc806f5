#include "render/ChunkPool.h"

#include "render/detail/PointPacking.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <string>

namespace pcvr::render {
namespace {

void pack(const cloud::NodePoints& points, const NodeColoring& coloring, detail::PackedPoint* out) {
    const std::size_t n = points.size();
    for (std::size_t i = 0; i < n; ++i) std::memcpy(out[i].offset, &points.offsets[i], 12);
    const bool rgb8 = coloring.colorDepth == 8 && points.rgba8.size() == n;
    const bool rgb16 = coloring.colorDepth == 16 && points.rgba16.size() == n;
    const bool intensity = points.intensity.size() == n && n > 0;
    const bool cls = points.classification.size() == n && n > 0;
    switch (detail::colorSource(coloring.color.mode, rgb8 || rgb16, intensity, cls, false)) {
        case detail::ColorSource::Rgb:
            if (rgb8)
                detail::packRgb(
                    n, [&](std::size_t i) { return points.rgba8[i]; }, 255, out);
            else
                detail::packRgb(
                    n, [&](std::size_t i) { return points.rgba16[i]; }, 65535, out);
            break;
        case detail::ColorSource::Intensity:
            detail::packIntensity(points.intensity,
                                  std::max<std::uint32_t>(1, coloring.intensityMax), out);
            break;
        case detail::ColorSource::Classification:
            detail::packPalette(points.classification, detail::classColor, out);
            break;
        case detail::ColorSource::Constant:
            for (std::size_t i = 0; i < n; ++i)
                out[i].rgba = detail::constantColor(coloring.color.constant);
            break;
        case detail::ColorSource::Return:
        case detail::ColorSource::Elevation:
            detail::packHeight(
                n,
                [&](std::size_t i) {
                    return points.origin.z + static_cast<double>(points.offsets[i].z);
                },
                coloring.zMinM, coloring.zMaxM, out);
            break;
    }
}

}  // namespace

NodeColoring coloringFor(const cloud::StoreHeader& header, const cloud::NodePoints& root,
                         const ColorSettings& color) {
    NodeColoring c;
    c.color = color;
    c.colorDepth = header.colorDepth;
    const bool wide = std::any_of(root.intensity.begin(), root.intensity.end(),
                                  [](std::uint16_t v) { return v > 255; });
    c.intensityMax = wide || root.intensity.empty() ? 65535 : 255;
    if (!header.bounds.empty()) {
        c.zMinM = header.bounds.min.z;
        c.zMaxM = header.bounds.max.z;
    }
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
    pool->mChunks.resize(chunkCount);
    pool->mFree.resize(chunkCount);
    for (std::uint32_t i = 0; i < chunkCount; ++i) pool->mFree[i] = chunkCount - 1 - i;
    pool->mBuffer =
        gl::Buffer::create(vertices * sizeof(detail::PackedPoint), nullptr, GL_DYNAMIC_STORAGE_BIT);
    // Only running out of memory is expected here; other errors would be bugs for the debug
    // context to report.
    if (glGetError() == GL_OUT_OF_MEMORY)
        return Error{ErrorKind::Other, "chunk pool", "",
                     "cannot allocate " + std::to_string(vertices * sizeof(detail::PackedPoint)) +
                         " bytes of GPU memory"};
    pool->mVertexArray = gl::VertexArray::create();
    pool->mVertexArray.bindBuffer(0, pool->mBuffer, 0, sizeof(detail::PackedPoint));
    pool->mVertexArray.attribute(0, 0, 3, GL_FLOAT, false, offsetof(detail::PackedPoint, offset));
    pool->mVertexArray.attribute(1, 0, 4, GL_UNSIGNED_BYTE, true,
                                 offsetof(detail::PackedPoint, rgba));
    return pool;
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
    pack(points, coloring, packed.data());
    mBuffer.update(std::uint64_t{chunk} * mChunkPoints * sizeof(detail::PackedPoint),
                   packed.size() * sizeof(detail::PackedPoint), packed.data());
    ++mUploads;
    return chunk;
}

DrawNode ChunkPool::drawNode(std::uint32_t chunk) const {
    if (chunk >= mChunks.size() || !mChunks[chunk].used) return DrawNode{chunk, 0, {}};
    return DrawNode{chunk, mChunks[chunk].points, mChunks[chunk].origin};
}

}  // namespace pcvr::render
