#include "render/ChunkPool.h"
#include "render/StereoRenderer.h"
#include "render/detail/PointPacking.h"
#include "tests/render/GlTest.h"

#include <gtest/gtest.h>

#include <array>
#include <cstring>

namespace pcvr::render::test {
namespace {

using Pool = GlTest;

/** n points on a line along x from origin, 8-bit colour c. */
cloud::NodePoints nodeOf(std::size_t n, const glm::dvec3& origin, glm::u8vec4 c) {
    cloud::NodePoints p;
    p.origin = origin;
    for (std::size_t i = 0; i < n; ++i) {
        p.offsets.push_back({0.01f * static_cast<float>(i), 0.5f, -0.25f});
        p.rgba8.push_back(c);
    }
    return p;
}

NodeColoring rgb8() {
    NodeColoring c;
    c.colorDepth = 8;
    c.mapping.source = detail::ColorSource::Rgb;
    return c;
}

std::vector<detail::PackedPoint> readChunk(const ChunkPool& pool, std::uint32_t chunk,
                                           std::uint32_t points) {
    std::vector<detail::PackedPoint> out(points);
    glGetNamedBufferSubData(pool.buffer().id(),
                            static_cast<GLintptr>(std::uint64_t{chunk} * pool.chunkPoints() *
                                                  sizeof(detail::PackedPoint)),
                            static_cast<GLsizeiptr>(points * sizeof(detail::PackedPoint)),
                            out.data());
    return out;
}

/** Node k of store 1 (store 0 would hide a key that ignores the store). */
cloud::NodeKey key(std::uint32_t k) {
    return {1, k};
}

TEST_F(Pool, RejectsSizesOutOfRange) {
    EXPECT_FALSE(ChunkPool::create(0, 4).ok());
    EXPECT_FALSE(ChunkPool::create(16, 0).ok());
    const auto huge = ChunkPool::create(1u << 16, 1u << 16);  // 2^32 vertices
    ASSERT_FALSE(huge.ok());
    EXPECT_EQ(huge.error().kind, ErrorKind::BadInput);
}

TEST_F(Pool, UploadPacksOffsetsAndColours) {
    auto created = ChunkPool::create(8, 4);
    ASSERT_TRUE(created.ok()) << created.error().message();
    ChunkPool& pool = **created;
    pool.beginFrame();
    const cloud::NodePoints a = nodeOf(5, {1e7, 2e7, 30.0}, {10, 20, 30, 255});
    const auto chunk = pool.upload(key(42), a, rgb8());
    ASSERT_TRUE(chunk);
    EXPECT_EQ(pool.use(key(42)), chunk);
    EXPECT_FALSE(pool.use(key(43)));
    const DrawNode draw = pool.drawNode(*chunk);
    EXPECT_EQ(draw.points, 5u);
    EXPECT_EQ(draw.origin, a.origin);
    const auto packed = readChunk(pool, *chunk, 5);
    for (std::size_t i = 0; i < 5; ++i) {
        EXPECT_EQ(packed[i].offset[0], a.offsets[i].x);
        EXPECT_EQ(packed[i].offset[1], 0.5f);
        EXPECT_EQ(packed[i].offset[2], -0.25f);
        EXPECT_EQ(packed[i].rgba, (std::array<std::uint8_t, 4>{10, 20, 30, 255}));
    }

    // 16-bit colour is reduced to 8 bits with rounding.
    cloud::NodePoints wide;
    wide.offsets = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
    wide.rgba16 = {{65535, 0, 32768, 65535}, {257, 128, 65279, 65535}, {300, 400, 500, 0}};
    NodeColoring c16;
    c16.colorDepth = 16;
    c16.mapping.source = detail::ColorSource::Rgb;
    c16.mapping.rgbMax = 65535;
    const auto w = pool.upload(key(7), wide, c16);
    ASSERT_TRUE(w);
    const auto wp = readChunk(pool, *w, 3);
    EXPECT_EQ(wp[0].rgba, (std::array<std::uint8_t, 4>{255, 0, 128, 255}));
    EXPECT_EQ(wp[1].rgba, (std::array<std::uint8_t, 4>{1, 0, 254, 255}));
    EXPECT_EQ(wp[2].rgba, (std::array<std::uint8_t, 4>{1, 2, 2, 255}));

    // Without colour: intensity as grey through the store's range, else the height ramp.
    cloud::NodePoints grey;
    grey.offsets = {{0, 0, 0}, {0, 0, 0}};
    grey.intensity = {255, 128};
    NodeColoring ci;
    ci.mapping.source = detail::ColorSource::Intensity;
    ci.mapping.intensity = detail::IntensityRamp(0.0, 255.0);
    const auto g = pool.upload(key(8), grey, ci);
    ASSERT_TRUE(g);
    EXPECT_EQ(readChunk(pool, *g, 2)[1].rgba, (std::array<std::uint8_t, 4>{128, 128, 128, 255}));
    cloud::NodePoints bare;
    bare.origin = {0, 0, 100.0};
    bare.offsets = {{0, 0, -10.0f}, {0, 0, 10.0f}};
    NodeColoring ramp;
    ramp.mapping.zLo = 90.0;
    ramp.mapping.zHi = 110.0;
    const auto h = pool.upload(key(9), bare, ramp);
    ASSERT_TRUE(h);
    const auto hp = readChunk(pool, *h, 2);
    EXPECT_EQ(hp[0].rgba, detail::heightRamp(0.0));
    EXPECT_EQ(hp[1].rgba, detail::heightRamp(1.0));
}

TEST_F(Pool, ColoringOfAStore) {
    // The header's ranges (of every point) decide; 16-bit colour's white point is full bright.
    cloud::StoreHeader header;
    header.colorDepth = 16;
    header.attributes = cloud::kRgb | cloud::kIntensity;
    header.bounds.extend(glm::dvec3(0, 0, -5));
    header.bounds.extend(glm::dvec3(1, 1, 20));
    cloud::ValueRanges ranges;
    ranges.intensity = cloud::ValueRange<std::uint16_t>{17, 2686};
    ranges.rgbWhite = 4095;
    ranges.z = cloud::ValueRange<double>{-1.0, 12.0};
    header.ranges = ranges;
    cloud::NodePoints root;
    root.intensity = {3, 200, 255};
    NodeColoring c = coloringFor(header, root);
    EXPECT_EQ(c.colorDepth, 16);
    EXPECT_EQ(c.mapping.source, detail::ColorSource::Rgb);
    EXPECT_EQ(c.mapping.rgbMax, 4095u);
    EXPECT_EQ(c.mapping.intensity.lo(), 17.0);
    EXPECT_EQ(c.mapping.intensity.hi(), 2686.0);
    EXPECT_EQ(c.mapping.zLo, -1.0);
    EXPECT_EQ(c.mapping.zHi, 12.0);
    ColorSettings byIntensity;
    byIntensity.mode = ColorMode::Intensity;
    const NodeColoring i = coloringFor(header, root, byIntensity);
    EXPECT_EQ(i.mapping.source, detail::ColorSource::Intensity);
    EXPECT_EQ(i.mapping.intensity(17), 0);
    EXPECT_EQ(i.mapping.intensity(2686), 255);
    EXPECT_EQ(i.mapping.intensity(60000), 255);
    // A range fixed by hand wins over the data's.
    byIntensity.intensityRange = std::array<double, 2>{0.0, 4095.0};
    EXPECT_EQ(coloringFor(header, root, byIntensity).mapping.intensity(4095), 255);
    EXPECT_EQ(coloringFor(header, root, byIntensity).mapping.intensity(2048), 128);

    // A store written before ranges were kept: the root's (a sample of the whole cloud).
    header.ranges.reset();
    header.attributes = cloud::kIntensity;
    header.colorDepth = 0;
    root.offsets.assign(3, glm::vec3(0.0f));
    const NodeColoring old = coloringFor(header, root);
    EXPECT_EQ(old.mapping.source, detail::ColorSource::Intensity);
    EXPECT_EQ(old.mapping.intensity.lo(), 3.0);
    EXPECT_EQ(old.mapping.intensity.hi(), 255.0);
    // Constant intensity: auto colours by height instead.
    root.intensity = {700, 700, 700};
    EXPECT_EQ(coloringFor(header, root).mapping.source, detail::ColorSource::Elevation);
}

TEST_F(Pool, EvictsLeastRecentlyUsedAndNeverThisFramesChunks) {
    auto created = ChunkPool::create(4, 3);
    ASSERT_TRUE(created.ok());
    ChunkPool& pool = **created;
    const cloud::NodePoints p = nodeOf(4, {0, 0, 0}, {1, 2, 3, 255});
    pool.beginFrame();
    for (std::uint32_t k : {1u, 2u, 3u}) ASSERT_TRUE(pool.upload(key(k), p, rgb8()));
    // Every chunk is pinned by this frame: a fourth node finds no room.
    EXPECT_FALSE(pool.upload(key(4), p, rgb8()));
    EXPECT_EQ(pool.residentCount(), 3u);
    EXPECT_EQ(pool.evictions(), 0u);

    pool.beginFrame();
    ASSERT_TRUE(pool.use(key(1)));  // 2 is now the least recently used
    const auto four = pool.upload(key(4), p, rgb8());
    ASSERT_TRUE(four);
    EXPECT_TRUE(pool.contains(key(1)));
    EXPECT_FALSE(pool.contains(key(2)));
    EXPECT_TRUE(pool.contains(key(3)));
    EXPECT_TRUE(pool.contains(key(4)));
    EXPECT_EQ(pool.evictions(), 1u);
    const auto five = pool.upload(key(5), p, rgb8());  // evicts 3, the only unpinned one
    ASSERT_TRUE(five);
    EXPECT_FALSE(pool.contains(key(3)));
    EXPECT_FALSE(pool.upload(key(6), p, rgb8()));

    // Uploading a resident key again reuses its chunk; too many points are refused.
    pool.beginFrame();
    EXPECT_EQ(pool.upload(key(4), p, rgb8()), four);
    EXPECT_FALSE(pool.upload(key(7), nodeOf(5, {0, 0, 0}, {1, 2, 3, 255}), rgb8()));
    EXPECT_EQ(pool.residentCount(), 3u);
}

// A pool made small grows to what frames take (StoreClouds for COPC and EPT): resident nodes
// keep their chunks and points, the new chunks are free, and it never passes its bound.
TEST_F(Pool, GrowsKeepingResidentNodes) {
    auto created = ChunkPool::create(4, 2);
    ASSERT_TRUE(created.ok());
    ChunkPool& pool = **created;
    const cloud::NodePoints a = nodeOf(4, {1, 2, 3}, {10, 20, 30, 255});
    const cloud::NodePoints b = nodeOf(3, {4, 5, 6}, {40, 50, 60, 255});
    pool.beginFrame();
    const auto ca = pool.upload(key(1), a, rgb8());
    const auto cb = pool.upload(key(2), b, rgb8());
    ASSERT_TRUE(ca && cb);
    EXPECT_FALSE(pool.upload(key(3), a, rgb8()));  // both chunks pinned
    ASSERT_TRUE(pool.reserve(5, 3).ok());          // bounded by 3
    EXPECT_EQ(pool.chunkCount(), 3u);
    ASSERT_TRUE(pool.reserve(2, 8).ok());  // never shrinks
    EXPECT_EQ(pool.chunkCount(), 3u);
    EXPECT_EQ(pool.use(key(1)), ca);
    EXPECT_EQ(pool.use(key(2)), cb);
    const auto cc = pool.upload(key(3), a, rgb8());
    ASSERT_TRUE(cc);
    EXPECT_EQ(*cc, 2u);
    EXPECT_EQ(pool.evictions(), 0u);
    const auto pa = readChunk(pool, *ca, 4);
    const auto pb = readChunk(pool, *cb, 3);
    for (std::size_t i = 0; i < 4; ++i) {
        EXPECT_EQ(pa[i].offset[0], a.offsets[i].x);
        EXPECT_EQ(pa[i].rgba, (std::array<std::uint8_t, 4>{10, 20, 30, 255}));
    }
    for (std::size_t i = 0; i < 3; ++i)
        EXPECT_EQ(pb[i].rgba, (std::array<std::uint8_t, 4>{40, 50, 60, 255}));
    EXPECT_EQ(pool.drawNode(*cb).origin, b.origin);
    EXPECT_EQ(pool.drawNode(*cb).points, 3u);
}

TEST_F(Pool, RendererDrawsResidentNodesCameraRelative) {
    RenderSettings settings;
    settings.pointSize.px = 1.0f;
    settings.syncGpuTimes = true;
    auto renderer = StereoRenderer::create(settings);
    ASSERT_TRUE(renderer.ok()) << renderer.error().message();
    auto created = ChunkPool::create(16, 4);
    ASSERT_TRUE(created.ok());
    ChunkPool& pool = **created;

    // Two nodes 1e7 m from the world origin, one point each, 3 m ahead of an eye there.
    const glm::dvec3 eye{1e7 + 0.3, -2e7 + 0.7, 1e7 + 0.1};
    const View view = makeView(64, 64, Pose{eye, {}});
    const glm::dvec3 left = unprojectPixel(view, {16.5, 32.5}, 3.0);
    const glm::dvec3 right = unprojectPixel(view, {48.5, 20.5}, 3.0);
    pool.beginFrame();
    std::vector<DrawNode> nodes;
    for (const auto& [id, world, colour] : {std::tuple{1u, left, glm::u8vec4(255, 0, 0, 255)},
                                            std::tuple{2u, right, glm::u8vec4(0, 255, 0, 255)}}) {
        cloud::NodePoints p;
        p.origin = world + glm::dvec3(-100.25, 50.5, 7.75);  // offsets are not tiny
        p.offsets = {glm::vec3(world - p.origin)};
        p.rgba8 = {colour};
        const auto chunk = pool.upload(cloud::NodeKey{0, id}, p, rgb8());
        ASSERT_TRUE(chunk);
        nodes.push_back(pool.drawNode(*chunk));
    }
    nodes.push_back(DrawNode{99, 1, {}});  // out of range: skipped
    const FrameTimes times = (*renderer)->render(std::span(&view, 1), pool, nodes);
    EXPECT_EQ(times.pointsDrawn, 2u);
    const Image image = (*renderer)->readColor(0);
    ASSERT_EQ(image.width, 64);
    EXPECT_EQ(image.at(16, 32, 0), 255);
    EXPECT_EQ(image.at(16, 32, 1), 0);
    EXPECT_EQ(image.at(48, 20, 1), 255);
    EXPECT_EQ(image.at(48, 20, 0), 0);
    int lit = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) lit += image.at(x, y, 0) || image.at(x, y, 1);
    EXPECT_EQ(lit, 2);
    const std::vector<float> depth = (*renderer)->readDepth(0);
    EXPECT_NEAR(depth[32 * 64 + 16], 0.05f / 3.0f, 1e-6f);

    // Plain clouds and nodes draw in one frame.
    (*renderer)->addCloud(solidCloud({unprojectPixel(view, {8.5, 8.5}, 2.0)}, {0, 0, 255}), 8);
    EXPECT_EQ((*renderer)->render(std::span(&view, 1), pool, nodes).pointsDrawn, 3u);
    EXPECT_EQ((*renderer)->render(std::span(&view, 1)).pointsDrawn, 1u);
}

}  // namespace
}  // namespace pcvr::render::test
