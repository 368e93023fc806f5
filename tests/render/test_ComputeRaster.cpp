// The compute rasterizer (RenderMethod::Compute) against the hardware point pipeline it stands in
// for: the same views and points give the same image, nearest points win every pixel, both eyes
// of one dispatch equal two single-view dispatches, and everything after "points" (post effects,
// the hidden-area mask, store nodes from the pool) works unchanged.

#include "render/ChunkPool.h"
#include "render/StereoRenderer.h"
#include "tests/render/GlTest.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

namespace pcvr::render::test {
namespace {

using ComputeRaster = GlTest;

struct Frame {
    Image color;
    std::vector<float> depth;
};

RenderSettings settingsFor(RenderMethod method, float px = 1.0f) {
    RenderSettings s;
    s.method = method;
    s.pointSize.px = px;
    s.syncGpuTimes = true;
    return s;
}

std::unique_ptr<StereoRenderer> makeRenderer(const RenderSettings& settings) {
    auto r = StereoRenderer::create(settings);
    EXPECT_TRUE(r.ok()) << r.error().message();
    return r.ok() ? std::move(r).value() : nullptr;
}

/** Every view of a frame drawn with settings from clouds (one addCloud each, in order). */
std::vector<Frame> draw(const RenderSettings& settings,
                        const std::vector<cloud::PointChunk>& clouds, std::span<const View> views) {
    auto r = makeRenderer(settings);
    if (!r) return {};
    for (const cloud::PointChunk& c : clouds) r->addCloud(c, 8);
    r->render(views);
    std::vector<Frame> frames;
    for (int v = 0; v < static_cast<int>(views.size()); ++v)
        frames.push_back({r->readColor(v), r->readDepth(v)});
    return frames;
}

/** A small deterministic generator (tests must give the same points on every run). */
struct Lcg {
    std::uint32_t state = 12345;
    double next() {
        state = state * 1664525u + 1013904223u;
        return (state >> 8) / double(1u << 24);
    }
};

/** n points in view's frustum between 2 and 20 m, each its own colour. */
cloud::PointChunk scatteredCloud(const View& view, int n, std::uint32_t seed,
                                 const glm::dvec3& shift = {}) {
    Lcg rng{seed};
    cloud::PointChunk chunk;
    chunk.reset(cloud::kRgb);
    for (int i = 0; i < n; ++i) {
        const glm::dvec2 pixel{rng.next() * view.width, rng.next() * view.height};
        chunk.position.push_back(unprojectPixel(view, pixel, 2.0 + 18.0 * rng.next()) + shift);
        chunk.rgb.push_back({static_cast<std::uint16_t>(40 + rng.next() * 215),
                             static_cast<std::uint16_t>(40 + rng.next() * 215),
                             static_cast<std::uint16_t>(40 + rng.next() * 215)});
    }
    return chunk;
}

/** Uploads `count` scattered clouds of n points (seeds seed, seed + 1, ...) into the pool as store
 *  nodes, node k with its offsets from origin(k); their draw nodes. */
template <typename Origin>
std::vector<DrawNode> uploadNodes(ChunkPool& pool, const View& view, std::uint32_t count, int n,
                                  std::uint32_t seed, Origin&& origin) {
    NodeColoring coloring;
    coloring.colorDepth = 8;
    coloring.mapping.source = detail::ColorSource::Rgb;
    std::vector<DrawNode> nodes;
    for (std::uint32_t k = 0; k < count; ++k) {
        const cloud::PointChunk c = scatteredCloud(view, n, seed + k);
        cloud::NodePoints node;
        node.origin = origin(k);
        for (std::size_t i = 0; i < c.size(); ++i) {
            node.offsets.push_back(glm::vec3(c.position[i]));
            node.rgba8.push_back(glm::u8vec4(glm::u8vec3(c.rgb[i]), 255));
        }
        const auto chunk = pool.upload({1, k}, node, coloring);
        EXPECT_TRUE(chunk);
        if (chunk) nodes.push_back(pool.drawNode(*chunk));
    }
    return nodes;
}

std::array<std::uint8_t, 4> rgbaAt(const Image& image, int x, int y) {
    return {image.at(x, y, 0), image.at(x, y, 1), image.at(x, y, 2), image.at(x, y, 3)};
}

/** Pixels where a and b differ in any colour channel or in depth. */
int differingPixels(const Frame& a, const Frame& b) {
    int n = 0;
    for (int y = 0; y < a.color.height; ++y)
        for (int x = 0; x < a.color.width; ++x)
            n += rgbaAt(a.color, x, y) != rgbaAt(b.color, x, y) ||
                 a.depth[static_cast<std::size_t>(y) * a.color.width + x] !=
                     b.depth[static_cast<std::size_t>(y) * b.color.width + x];
    return n;
}

int litPixels(const Frame& f) {
    int n = 0;
    for (float d : f.depth) n += d > 0.0f;
    return n;
}

// At 1 px the compute image is the GL_POINTS image: the same pixels lit with the same colours,
// and the same depth bits. Tolerance: pixels whose point lands within a rounding error of a pixel
// edge may be lit on either side by the two rasterizers (llvmpipe snaps window coordinates to
// 1/256 px): at most 1% of the lit pixels may differ.
TEST_F(ComputeRaster, MatchesGlPointsAtOnePixel) {
    const View view = makeView(160, 120);
    const std::vector<cloud::PointChunk> clouds = {scatteredCloud(view, 4000, 7)};
    const auto points = draw(settingsFor(RenderMethod::Points), clouds, std::span(&view, 1));
    const auto compute = draw(settingsFor(RenderMethod::Compute), clouds, std::span(&view, 1));
    ASSERT_EQ(points.size(), 1u);
    ASSERT_EQ(compute.size(), 1u);
    const int lit = litPixels(points[0]);
    EXPECT_GT(lit, 3000);
    EXPECT_LE(differingPixels(points[0], compute[0]), lit / 100);
    // The basic colour pass starts every pixel at the background's word, which it must know to
    // the bit, and its words replace the whole target: on a coloured background too (and in high
    // quality, whose resolve writes only the pixels points blended into), every pixel no point won
    // keeps the background.
    for (const ComputeQuality quality : {ComputeQuality::Basic, ComputeQuality::High}) {
        RenderSettings onGrey = settingsFor(RenderMethod::Points);
        onGrey.background = glm::vec3(0.3f, 0.5f, 0.7f);
        const auto a = draw(onGrey, clouds, std::span(&view, 1));
        onGrey.method = RenderMethod::Compute;
        onGrey.computeQuality = quality;
        const auto b = draw(onGrey, clouds, std::span(&view, 1));
        ASSERT_EQ(b.size(), 1u);
        int background = 0;
        for (int y = 0; y < 120; ++y)
            for (int x = 0; x < 160; ++x) {
                if (b[0].depth[y * 160 + x] != 0.0f) continue;
                ++background;
                ASSERT_EQ(rgbaAt(b[0].color, x, y),
                          (std::array<std::uint8_t, 4>{77, 128, 179, 255}))
                    << nameOf(quality) << " " << x << "," << y;
            }
        EXPECT_GT(background, 160 * 120 - lit - lit / 100);
        if (quality == ComputeQuality::Basic) {
            EXPECT_LE(differingPixels(a[0], b[0]), lit / 100);
        }
    }

    // Where exactly one point lands in a pixel (away from its edges), depth is bit-exact.
    std::vector<int> hits(160 * 120, 0);
    std::vector<float> expected(160 * 120, 0.0f);
    const cloud::PointChunk& c = clouds[0];
    for (const glm::dvec3& p : c.position) {
        // A point within 0.01 px of a pixel edge counts as landing on both sides.
        const glm::dvec2 px = projectToPixel(view, p);
        const glm::ivec2 lo = glm::clamp(glm::ivec2(glm::floor(px - 0.01)), 0, 159);
        const glm::ivec2 hi = glm::clamp(glm::ivec2(glm::floor(px + 0.01)), 0, 159);
        const bool sure = lo == hi;
        for (int y = lo.y; y <= std::min(hi.y, 119); ++y)
            for (int x = lo.x; x <= hi.x; ++x) hits[y * 160 + x] += sure ? 1 : 2;
    }
    int single = 0;
    for (int i = 0; i < 160 * 120; ++i) {
        if (hits[i] != 1) continue;
        ++single;
        EXPECT_EQ(compute[0].depth[i], points[0].depth[i]) << "pixel " << i % 160 << "," << i / 160;
        EXPECT_GT(compute[0].depth[i], 0.0f);
    }
    EXPECT_GT(single, 2000);
}

// Overlapping points: many points race for few pixels, in clouds drawn far-first and near-first.
// Every pixel takes the colour of its nearest point, and only that: a colour that encodes each
// point's rank by distance shows any loser that slipped through.
TEST_F(ComputeRaster, NoPixelTakesAColourFromAPointBehindTheNearest) {
    const View view = makeView(64, 64);
    constexpr int kPixels = 16;    // a 4 x 4 block of pixels at the centre
    constexpr int kPerPixel = 60;  // points per pixel, at distinct distances
    cloud::PointChunk farFirst, nearFirst;
    farFirst.reset(cloud::kRgb);
    nearFirst.reset(cloud::kRgb);
    Lcg rng{99};
    for (int p = 0; p < kPixels; ++p) {
        const glm::dvec2 pixel{30.5 + p % 4, 30.5 + p / 4};
        for (int k = 0; k < kPerPixel; ++k) {
            // Rank k at distance 3 + 0.05 k; rank 0 (nearest) is the only green point, and the
            // smallest RGBA8 word, so that a loser of the depth test would win the colour max.
            const glm::dvec2 jitter{rng.next() * 0.6 - 0.3, rng.next() * 0.6 - 0.3};
            const glm::dvec3 pos = unprojectPixel(view, pixel + jitter, 3.0 + 0.05 * k);
            const glm::u16vec3 rgb = k == 0 ? glm::u16vec3{0, 255, 0}
                                            : glm::u16vec3{255, 0, static_cast<std::uint16_t>(k)};
            cloud::PointChunk& into = (p + k) % 2 == 0 ? farFirst : nearFirst;
            into.position.push_back(pos);
            into.rgb.push_back(rgb);
        }
    }
    std::reverse(farFirst.position.begin(), farFirst.position.end());
    std::reverse(farFirst.rgb.begin(), farFirst.rgb.end());
    for (const ComputeQuality quality : {ComputeQuality::Basic, ComputeQuality::High}) {
        RenderSettings settings = settingsFor(RenderMethod::Compute);
        settings.computeQuality = quality;
        for (int run = 0; run < 3; ++run) {
            const auto frames = draw(settings, {farFirst, nearFirst}, std::span(&view, 1));
            ASSERT_EQ(frames.size(), 1u);
            for (int p = 0; p < kPixels; ++p) {
                const int x = 30 + p % 4, y = 30 + p / 4;
                EXPECT_EQ(rgbaAt(frames[0].color, x, y),
                          (std::array<std::uint8_t, 4>{0, 255, 0, 255}))
                    << nameOf(quality) << " pixel " << x << "," << y;
                EXPECT_NEAR(frames[0].depth[y * 64 + x], view.nearM / 3.0, 1e-6);
            }
            EXPECT_EQ(litPixels(frames[0]), kPixels);
        }
    }
}

// Points at the very same position: the winner is the same in every run and for every drawing
// order (the largest RGBA8 word), never a mix.
TEST_F(ComputeRaster, EqualDepthsResolveToTheSameColourEveryRun) {
    const View view = makeView(64, 64);
    const glm::dvec3 at = unprojectPixel(view, {20.5, 20.5}, 4.0);
    cloud::PointChunk a = solidCloud({at}, {10, 200, 30});
    cloud::PointChunk b = solidCloud({at}, {200, 10, 30});
    const RenderSettings settings = settingsFor(RenderMethod::Compute);
    const auto ab = draw(settings, {a, b}, std::span(&view, 1));
    const auto ba = draw(settings, {b, a}, std::span(&view, 1));
    ASSERT_EQ(ab.size(), 1u);
    ASSERT_EQ(ba.size(), 1u);
    // RGBA8 as a little-endian word: the larger blue-then-green-then-red value wins; blue ties,
    // green decides: (10, 200, 30) > (200, 10, 30).
    EXPECT_EQ(rgbaAt(ab[0].color, 20, 20), (std::array<std::uint8_t, 4>{10, 200, 30, 255}));
    EXPECT_EQ(differingPixels(ab[0], ba[0]), 0);

    // The colour pass takes a pixel that still holds the background's word for one no point has
    // won: a point of exactly the background's colour is written with alpha 254, so that a point
    // at its depth with a smaller word neither replaces it in one order nor loses in the other.
    RenderSettings onColour = settings;
    onColour.background = glm::vec3(200, 10, 30) / 255.0f;  // b's colour
    cloud::PointChunk c = solidCloud({at}, {5, 5, 5});      // a smaller word than b's
    const auto bc = draw(onColour, {b, c}, std::span(&view, 1));
    const auto cb = draw(onColour, {c, b}, std::span(&view, 1));
    const auto bAlone = draw(onColour, {b}, std::span(&view, 1));
    ASSERT_EQ(bc.size(), 1u);
    ASSERT_EQ(cb.size(), 1u);
    ASSERT_EQ(bAlone.size(), 1u);
    EXPECT_EQ(rgbaAt(bc[0].color, 20, 20), (std::array<std::uint8_t, 4>{5, 5, 5, 255}));
    EXPECT_EQ(differingPixels(bc[0], cb[0]), 0);
    EXPECT_EQ(rgbaAt(bAlone[0].color, 20, 20), (std::array<std::uint8_t, 4>{200, 10, 30, 254}));
    EXPECT_EQ(bAlone[0].depth[20 * 64 + 20], bc[0].depth[20 * 64 + 20]);
    EXPECT_GT(bAlone[0].depth[20 * 64 + 20], 0.0f);
}

// The colour pass skips the batches of which no point could win: a far cloud drawn after a
// near wall that hides it costs its batches in the depth pass only. Counts are read back in
// replays (syncGpuTimes); the pass's parts are timed apart. On llvmpipe one dispatch finishes
// before the next begins, so every far point reads the wall's depth.
TEST_F(ComputeRaster, TheColourPassSkipsBatchesHiddenBehindNearerPoints) {
    const View view = makeView(64, 48);
    std::vector<glm::dvec3> wall;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) wall.push_back(unprojectPixel(view, {x + 0.5, y + 0.5}, 3.0));
    cloud::PointChunk hidden = scatteredCloud(view, 1280, 17);  // 2 to 20 m
    for (glm::dvec3& p : hidden.position)
        p = view.eyeInWorld.position + 8.0 * (p - view.eyeInWorld.position);
    for (const ComputeQuality quality : {ComputeQuality::Basic, ComputeQuality::High}) {
        RenderSettings settings = settingsFor(RenderMethod::Compute);
        settings.computeQuality = quality;
        auto r = makeRenderer(settings);
        ASSERT_TRUE(r);
        r->addCloud(solidCloud(wall, {90, 90, 90}), 8);
        r->addCloud(hidden, 8);
        const FrameTimes t = r->render(std::span(&view, 1));
        constexpr std::uint64_t kWall = 64 * 48 / 128, kHidden = 1280 / 128;
        EXPECT_EQ(t.batches, kWall + kHidden) << nameOf(quality);
        EXPECT_EQ(t.batchesDrawn, kWall) << nameOf(quality);
        const Image color = r->readColor(0);
        for (int y = 0; y < 48; ++y)
            for (int x = 0; x < 64; ++x)
                ASSERT_EQ(rgbaAt(color, x, y), (std::array<std::uint8_t, 4>{90, 90, 90, 255}));
        std::vector<std::string> parts;
        double partsMs = 0.0;
        for (const PassTime& p : t.parts) {
            parts.push_back(p.name);
            partsMs += p.gpuMs;
        }
        const std::string second =
            quality == ComputeQuality::High ? "points.blend" : "points.colour";
        EXPECT_EQ(parts, (std::vector<std::string>{"points.init", "points.depth", second,
                                                   "points.resolve"}));
        double pointsMs = 0.0;
        for (const PassTime& p : t.passes)
            if (p.name == "points") pointsMs += p.gpuMs;
        EXPECT_LE(partsMs, pointsMs);
    }
}

// Both eyes projected in one dispatch give what each eye alone gives, bit for bit.
TEST_F(ComputeRaster, BothEyesMatchTwoSingleViewDispatches) {
    const View centre = makeView(96, 80);
    std::array<View, 2> eyes = {centre, centre};
    eyes[0].eyeInWorld.position.x -= 0.2;
    eyes[1].eyeInWorld.position.x += 0.2;
    eyes[1].width = 80;  // views of different sizes share the buffers at offsets
    const std::vector<cloud::PointChunk> clouds = {scatteredCloud(centre, 3000, 3),
                                                   scatteredCloud(centre, 500, 4)};
    for (const ComputeQuality quality : {ComputeQuality::Basic, ComputeQuality::High}) {
        RenderSettings settings = settingsFor(RenderMethod::Compute, 2.0f);
        settings.computeQuality = quality;
        const auto both = draw(settings, clouds, eyes);
        ASSERT_EQ(both.size(), 2u);
        for (int e = 0; e < 2; ++e) {
            const auto alone = draw(settings, clouds, std::span(&eyes[e], 1));
            ASSERT_EQ(alone.size(), 1u);
            EXPECT_GT(litPixels(alone[0]), 1000);
            EXPECT_EQ(differingPixels(both[e], alone[0]), 0) << nameOf(quality) << " eye " << e;
        }
    }
}

// The same cloud and eye moved by 1e7 m give the same image: the origin is subtracted in double.
// Tolerance: no pixel differs (the float offsets and camera-relative matrices are the same).
TEST_F(ComputeRaster, StableAtTenMillionMetres) {
    const View view = makeView(96, 80);
    const glm::dvec3 shift{1e7, -1e7, 1e7};
    View far = view;
    far.eyeInWorld.position += shift;
    const RenderSettings settings = settingsFor(RenderMethod::Compute, 2.0f);
    const auto near = draw(settings, {scatteredCloud(view, 3000, 11)}, std::span(&view, 1));
    const auto moved = draw(settings, {scatteredCloud(view, 3000, 11, shift)}, std::span(&far, 1));
    ASSERT_EQ(near.size(), 1u);
    ASSERT_EQ(moved.size(), 1u);
    EXPECT_GT(litPixels(near[0]), 2000);
    EXPECT_LE(differingPixels(near[0], moved[0]), 1);
}

// Sizes above 1 px are square (or round) footprints like GL_POINTS' sprites: fixed sizes, and
// adaptive sizes per draw from its spacing. Tolerance as at 1 px (edge pixels of footprints may
// fall either side): at most 2% of the lit pixels differ.
TEST_F(ComputeRaster, LargerPointsCoverTheFootprintsGlPointsCovers) {
    const View view = makeView(160, 120);
    std::vector<cloud::PointChunk> clouds = {scatteredCloud(view, 600, 21)};
    for (const Primitive primitive : {Primitive::Square, Primitive::Round}) {
        for (const float px : {2.0f, 3.0f, 5.0f}) {
            RenderSettings points = settingsFor(RenderMethod::Points, px);
            points.primitive = primitive;
            RenderSettings compute = points;
            compute.method = RenderMethod::Compute;
            const auto a = draw(points, clouds, std::span(&view, 1));
            const auto b = draw(compute, clouds, std::span(&view, 1));
            ASSERT_EQ(a.size(), 1u);
            ASSERT_EQ(b.size(), 1u);
            const int lit = litPixels(a[0]);
            EXPECT_GT(lit, 600) << px;
            EXPECT_LE(differingPixels(a[0], b[0]), lit / 50) << nameOf(primitive) << " " << px;
        }
    }
    // Adaptive: the cloud's spacing times the scale, projected at each point's distance.
    RenderSettings points = settingsFor(RenderMethod::Points);
    points.pointSize.mode = SizeMode::Adaptive;
    points.pointSize.scale = 8.0;
    RenderSettings compute = points;
    compute.method = RenderMethod::Compute;
    const auto a = draw(points, clouds, std::span(&view, 1));
    const auto b = draw(compute, clouds, std::span(&view, 1));
    ASSERT_EQ(a.size(), 1u);
    ASSERT_EQ(b.size(), 1u);
    const int lit = litPixels(a[0]);
    EXPECT_GT(lit, 2 * 600);  // the sizes are larger than 1 px
    EXPECT_LE(differingPixels(a[0], b[0]), lit / 50);
}

// High quality: points within 1% of the nearest distance are averaged, farther ones are not.
TEST_F(ComputeRaster, HighQualityBlendsThePointsNearTheNearest) {
    const View view = makeView(64, 64);
    const glm::dvec2 pixel{10.5, 12.5};
    const cloud::PointChunk red = solidCloud({unprojectPixel(view, pixel, 4.0)}, {200, 0, 0});
    const cloud::PointChunk blue = solidCloud({unprojectPixel(view, pixel, 4.02)}, {0, 0, 100});
    const cloud::PointChunk green = solidCloud({unprojectPixel(view, pixel, 4.2)}, {0, 250, 0});
    RenderSettings settings = settingsFor(RenderMethod::Compute);
    const auto basic = draw(settings, {green, blue, red}, std::span(&view, 1));
    settings.computeQuality = ComputeQuality::High;
    const auto high = draw(settings, {green, blue, red}, std::span(&view, 1));
    ASSERT_EQ(basic.size(), 1u);
    ASSERT_EQ(high.size(), 1u);
    EXPECT_EQ(rgbaAt(basic[0].color, 10, 12), (std::array<std::uint8_t, 4>{200, 0, 0, 255}));
    EXPECT_EQ(rgbaAt(high[0].color, 10, 12), (std::array<std::uint8_t, 4>{100, 0, 50, 255}));
    // Depth stays the nearest point's.
    EXPECT_NEAR(high[0].depth[12 * 64 + 10], view.nearM / 4.0, 1e-7);
    EXPECT_EQ(high[0].depth[12 * 64 + 10], basic[0].depth[12 * 64 + 10]);
}

// The passes after "points" read the same target: the edl effect on the compute image equals the
// edl effect on the GL_POINTS image (within the 1 px tolerance above), and the frame's passes
// are named as with GL_POINTS but without "resolve", which the compute method never needs.
TEST_F(ComputeRaster, PostEffectsRunOnTopOfTheComputeImage) {
    const View view = makeView(96, 80);
    const std::vector<cloud::PointChunk> clouds = {scatteredCloud(view, 6000, 5)};
    EffectSettings edl;
    edl.kind = EffectKind::Edl;
    RenderSettings points = settingsFor(RenderMethod::Points);
    points.effects = {edl};
    points.stereo = StereoMode::SinglePass;  // ignored by compute: no double-wide target
    RenderSettings compute = points;
    compute.method = RenderMethod::Compute;
    const auto plain = draw(settingsFor(RenderMethod::Compute), clouds, std::span(&view, 1));
    const auto a = draw(points, clouds, std::span(&view, 1));
    const auto b = draw(compute, clouds, std::span(&view, 1));
    ASSERT_EQ(a.size(), 1u);
    ASSERT_EQ(b.size(), 1u);
    const int lit = litPixels(a[0]);
    EXPECT_GT(differingPixels(plain[0], b[0]), lit / 4);  // edl changed the image
    EXPECT_LE(differingPixels(a[0], b[0]), lit / 50);
    auto r = makeRenderer(compute);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->passNames(), (std::vector<std::string>{"clear", "points", "edl"}));
}

// The hidden-area mask keeps its pixels: no point lands there, their depth stays 1 (the mask).
TEST_F(ComputeRaster, HiddenAreaPixelsAreNeverWritten) {
    const std::vector<glm::vec2> leftHalf = {{0, 0}, {0.5f, 0}, {0.5f, 1},
                                             {0, 0}, {0.5f, 1}, {0, 1}};
    const View view = makeView(64, 48);
    const std::array<View, 2> views = {view, view};
    RenderSettings settings = settingsFor(RenderMethod::Compute, 3.0f);
    settings.hiddenArea = true;
    for (const ComputeQuality quality : {ComputeQuality::Basic, ComputeQuality::High}) {
        settings.computeQuality = quality;
        auto r = makeRenderer(settings);
        ASSERT_TRUE(r);
        r->setHiddenArea(1, leftHalf);  // the right view only
        r->addCloud(scatteredCloud(view, 2000, 8), 8);
        r->render(views);
        const std::vector<float> unmasked = r->readDepth(0);
        const std::vector<float> masked = r->readDepth(1);
        const Image color = r->readColor(1);
        int hiddenLit = 0, visibleLit = 0, leftLitUnmasked = 0;
        for (int y = 0; y < 48; ++y)
            for (int x = 0; x < 64; ++x) {
                const float d = masked[y * 64 + x];
                if (x < 32) {
                    EXPECT_EQ(d, 1.0f) << x << "," << y;
                    hiddenLit += rgbaAt(color, x, y) != (std::array<std::uint8_t, 4>{0, 0, 0, 255});
                    leftLitUnmasked += unmasked[y * 64 + x] > 0.0f;
                } else {
                    visibleLit += d > 0.0f;
                }
            }
        EXPECT_EQ(hiddenLit, 0) << nameOf(quality);
        EXPECT_GT(visibleLit, 32 * 48 / 2) << nameOf(quality);
        EXPECT_GT(leftLitUnmasked, 32 * 48 / 2) << nameOf(quality);
    }
}

// Store nodes draw from the chunk pool, each with its own origin and adaptive size, like GL_POINTS.
TEST_F(ComputeRaster, StoreNodesDrawFromThePool) {
    const View view = makeView(96, 80);
    auto created = ChunkPool::create(4096, 4);
    ASSERT_TRUE(created.ok()) << created.error().message();
    ChunkPool& pool = **created;
    pool.beginFrame();
    // Far from the world origin, as stores are; node k 5k m farther from the eye.
    std::vector<DrawNode> nodes = uploadNodes(
        pool, view, 3, 3000, 30, [](std::uint32_t k) { return glm::dvec3(1e7, 2e6, -5.0 * k); });
    ASSERT_EQ(nodes.size(), 3u);
    for (std::size_t k = 0; k < nodes.size(); ++k) nodes[k].spacingM = 0.02 * (k + 1);
    View eye = view;
    eye.eyeInWorld.position = glm::dvec3(1e7, 2e6, 0.0);
    for (const SizeMode mode : {SizeMode::Fixed, SizeMode::Adaptive}) {
        RenderSettings points = settingsFor(RenderMethod::Points);
        points.pointSize.mode = mode;
        RenderSettings compute = points;
        compute.method = RenderMethod::Compute;
        Frame a, b;
        for (const auto& [settings, out] : {std::pair{&points, &a}, std::pair{&compute, &b}}) {
            auto r = makeRenderer(*settings);
            ASSERT_TRUE(r);
            const FrameTimes t = r->render(std::span(&eye, 1), pool, nodes);
            EXPECT_EQ(t.pointsDrawn, 9000u);
            *out = {r->readColor(0), r->readDepth(0)};
        }
        const int lit = litPixels(a);
        EXPECT_GT(lit, 3000) << nameOf(mode);
        EXPECT_LE(differingPixels(a, b), lit / 50) << nameOf(mode);
    }
}

// Draws longer than one storage block may bind (GL_MAX_SHADER_STORAGE_BLOCK_SIZE, 128 MiB on
// llvmpipe) or than one dispatch may run are split into several dispatches over ranges of the
// buffer. With either limit lowered, a cloud and pool nodes are split into many, and the image is
// the unsplit image to the bit (basic: the largest winning word; high: integer sums).
TEST_F(ComputeRaster, DrawsAboveTheStorageBlockLimitAreSplitIntoRanges) {
    const View view = makeView(96, 80);
    const cloud::PointChunk plain = scatteredCloud(view, 5000, 41);
    auto created = ChunkPool::create(4096, 3);
    ASSERT_TRUE(created.ok()) << created.error().message();
    ChunkPool& pool = **created;
    pool.beginFrame();
    const std::vector<DrawNode> nodes =
        uploadNodes(pool, view, 3, 4000, 50, [](std::uint32_t) { return glm::dvec3(0.0); });
    ASSERT_EQ(nodes.size(), 3u);
    const auto drawn = [&](const RenderSettings& settings, std::uint64_t& batches) {
        auto r = makeRenderer(settings);
        if (!r) return Frame{};
        r->addCloud(plain, 8);
        const FrameTimes t = r->render(std::span(&view, 1), pool, nodes);
        EXPECT_EQ(t.pointsDrawn, 17000u);
        batches = t.batches;
        return Frame{r->readColor(0), r->readDepth(0)};
    };
    for (const ComputeQuality quality : {ComputeQuality::Basic, ComputeQuality::High}) {
        RenderSettings whole = settingsFor(RenderMethod::Compute, 2.0f);
        whole.computeQuality = quality;
        RenderSettings ranges = whole;
        ranges.computeMaxBlockBytes = 300 * 16;  // bindings of 300 points
        RenderSettings dispatches = whole;
        dispatches.computeMaxGroups = 1;  // dispatches of one batch
        std::uint64_t batches[3] = {};
        const Frame a = drawn(whole, batches[0]);
        const Frame b = drawn(ranges, batches[1]);
        const Frame c = drawn(dispatches, batches[2]);
        EXPECT_GT(litPixels(a), 4000) << nameOf(quality);
        EXPECT_EQ(differingPixels(a, b), 0) << nameOf(quality);
        EXPECT_EQ(differingPixels(a, c), 0) << nameOf(quality);
        // Unsplit: ceil(5000 / 128) + 3 ceil(4000 / 128) batches. In ranges of 300 points, each
        // full range holds batches of 128, 128 and 44: the cloud 16 of them and a last of 200
        // (2 batches), each node 13 and a last of 100 (1).
        EXPECT_EQ(batches[0], 40u + 3 * 32u);
        EXPECT_EQ(batches[1], 16u * 3 + 2 + 3 * (13u * 3 + 1));
        EXPECT_EQ(batches[2], batches[0]);
    }
}

TEST_F(ComputeRaster, SettingsNameAndCheckTheMethod) {
    for (const RenderMethod m : {RenderMethod::Points, RenderMethod::Compute, RenderMethod::Auto}) {
        RenderMethod parsed{};
        EXPECT_TRUE(parse(nameOf(m), parsed));
        EXPECT_EQ(parsed, m);
    }
    for (const ComputeQuality q : {ComputeQuality::Basic, ComputeQuality::High}) {
        ComputeQuality parsed{};
        EXPECT_TRUE(parse(nameOf(q), parsed));
        EXPECT_EQ(parsed, q);
    }
    RenderMethod m{};
    EXPECT_FALSE(parse("gl_points", m));
    RenderSettings s = settingsFor(RenderMethod::Compute);
    s.msaa = 4;
    EXPECT_FALSE(validate(s).empty());
    EXPECT_FALSE(StereoRenderer::create(s).ok());
    // auto: compute, except where the scene asks for MSAA, which only GL_POINTS has.
    s.method = RenderMethod::Auto;
    EXPECT_EQ(StereoRenderer::resolveMethod(s), RenderMethod::Points);
    s.msaa = 0;
    EXPECT_EQ(StereoRenderer::resolveMethod(s), RenderMethod::Compute);
    auto r = makeRenderer(s);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->settings().method, RenderMethod::Compute);
}

// Measured auto (live sessions): the first frames alternate between the two methods, every one
// drawing the image GL_POINTS draws, until one is chosen and kept; where the scene asks for MSAA
// the rule stands (GL_POINTS) and nothing is timed. Which method wins is the machine's business,
// so the test does not say.
TEST_F(ComputeRaster, MeasuredAutoTimesBothMethodsThenKeepsOne) {
    const View view = makeView(96, 72);
    const std::vector<cloud::PointChunk> clouds = {scatteredCloud(view, 3000, 5)};
    const auto points = draw(settingsFor(RenderMethod::Points), clouds, std::span(&view, 1));
    ASSERT_EQ(points.size(), 1u);
    const int lit = litPixels(points[0]);
    RenderSettings s = settingsFor(RenderMethod::Auto);
    s.measureAuto = true;
    auto r = makeRenderer(s);
    ASSERT_TRUE(r);
    r->addCloud(clouds[0], 8);
    int used[2] = {0, 0};
    for (int f = 0; f < 2 + 2 * StereoRenderer::kAutoTrialFrames; ++f) {
        const RenderMethod m = r->settings().method;
        ASSERT_NE(m, RenderMethod::Auto);
        ++used[m == RenderMethod::Compute];
        r->render(std::span(&view, 1));
        EXPECT_LE(differingPixels(points[0], {r->readColor(0), r->readDepth(0)}), lit / 100)
            << "frame " << f;
    }
    EXPECT_EQ(used[0], 1 + StereoRenderer::kAutoTrialFrames);
    EXPECT_EQ(used[1], 1 + StereoRenderer::kAutoTrialFrames);
    const RenderMethod chosen = r->settings().method;
    for (int f = 0; f < 3; ++f) {
        r->render(std::span(&view, 1));
        EXPECT_EQ(r->settings().method, chosen);
        EXPECT_LE(differingPixels(points[0], {r->readColor(0), r->readDepth(0)}), lit / 100);
    }

    s.msaa = 4;
    auto withMsaa = makeRenderer(s);
    ASSERT_TRUE(withMsaa);
    withMsaa->addCloud(clouds[0], 8);
    for (int f = 0; f < 4; ++f) {
        withMsaa->render(std::span(&view, 1));
        EXPECT_EQ(withMsaa->settings().method, RenderMethod::Points);
    }
}

}  // namespace
}  // namespace pcvr::render::test
