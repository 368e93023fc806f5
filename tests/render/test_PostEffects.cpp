// Post effects (render/PostEffects.h): what each must do on surfaces built pixel by pixel (one
// point at each pixel centre, drawn 1 px), what none may do at degenerate input, that only the
// listed effects exist, and golden images of each on a real scan (las/autzen_trim.las).
//
// Golden images: tests/expected_images/effect_<name>.png (tests/render/GoldenImage.h: channel
// tolerance 8, at most 0.5 % differing pixels). Refresh after an intended change with
// PCVR_UPDATE_GOLDEN=1 build/tests/test_render --gtest_filter='PostEffects.Golden*', and look at
// the new PNGs before committing them.

#include "cloud/io/Reader.h"
#include "render/StereoRenderer.h"
#include "tests/render/Autzen.h"
#include "tests/render/GlTest.h"
#include "tests/render/GoldenImage.h"
#include "tests/support/TestData.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <initializer_list>

namespace pcvr::render::test {
namespace {

constexpr int kSize = 64;
const glm::u16vec3 kNearColor{200, 160, 120};
const glm::u16vec3 kFarColor{40, 90, 200};

EffectSettings effect(EffectKind kind) {
    EffectSettings e;
    e.kind = kind;
    return e;
}

const std::vector<EffectKind> kAllKinds = {EffectKind::Fill, EffectKind::Edl, EffectKind::Ssao,
                                           EffectKind::Blur, EffectKind::Edges};

/** A view from the origin looking down -z (identity pose), kSize square, 90 degrees. */
View frontView(glm::dvec3 eye = glm::dvec3(0.0)) {
    return makeView(kSize, kSize, Pose{eye, {1, 0, 0, 0}});
}

/** One point at the centre of each pixel (x, y from the top left) for which keep(x, y), on the
 *  surface at distanceM(x, y) along the view axis. */
std::vector<glm::dvec3> perPixel(const View& view, const std::function<bool(int, int)>& keep,
                                 const std::function<double(int, int)>& distanceM) {
    std::vector<glm::dvec3> points;
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x)
            if (keep(x, y))
                points.push_back(unprojectPixel(view, {x + 0.5, y + 0.5}, distanceM(x, y)));
    return points;
}

class PostEffects : public GlTest {
  protected:
    struct Frame {
        Image color;
        std::vector<float> depth;
        FrameTimes times;
    };

    /** Draws clouds (1 px squares) with effects into view. */
    Frame draw(const std::vector<cloud::PointChunk>& clouds, const std::vector<EffectSettings>& fx,
               const View& view = frontView()) {
        RenderSettings settings;
        settings.pointSize.px = 1.0f;
        settings.effects = fx;
        settings.syncGpuTimes = true;
        auto r = StereoRenderer::create(settings);
        EXPECT_TRUE(r.ok()) << r.error().message();
        if (!r) return {};
        for (const cloud::PointChunk& c : clouds) (*r)->addCloud(c, 0);
        Frame f;
        f.times = (*r)->render(std::span(&view, 1));
        f.color = (*r)->readColor(0);
        f.depth = (*r)->readDepth(0);
        return f;
    }
};

bool isBackground(const Image& image, int x, int y) {
    return image.at(x, y, 0) == 0 && image.at(x, y, 1) == 0 && image.at(x, y, 2) == 0;
}

double brightness(const Image& image, int x, int y) {
    return (image.at(x, y, 0) + image.at(x, y, 1) + image.at(x, y, 2)) / 3.0;
}

/** Every depth finite and within [0, 1]. */
void expectSaneDepth(const std::vector<float>& depth, const std::string& what) {
    for (float d : depth) {
        ASSERT_TRUE(std::isfinite(d)) << what;
        ASSERT_GE(d, 0.0f) << what;
        ASSERT_LE(d, 1.0f) << what;
    }
}

// A plane 5 m away with single-pixel holes and 2x2 holes, in front of a far plane at 60 m that
// fills the view: filling closes every hole with the near plane and the near plane's silhouette
// stays where it is (the far plane around it keeps its colour and depth).
TEST_F(PostEffects, FillClosesHolesAndKeepsSilhouettes) {
    const View view = frontView();
    const auto inPlane = [](int x, int y) { return x >= 16 && x < 48 && y >= 16 && y < 48; };
    const auto hole = [](int x, int y) {
        return (x % 7 == 3 && y % 5 == 2) || ((x / 2) % 6 == 4 && (y / 2) % 6 == 3);
    };
    cloud::PointChunk nearPlane =
        solidCloud(perPixel(
                       view, [&](int x, int y) { return inPlane(x, y) && !hole(x, y); },
                       [](int, int) { return 5.0; }),
                   kNearColor);
    cloud::PointChunk farPlane =
        solidCloud(perPixel(
                       view, [](int, int) { return true; }, [](int, int) { return 60.0; }),
                   kFarColor);
    const Frame before = draw({nearPlane, farPlane}, {});
    const Frame after = draw({nearPlane, farPlane}, {effect(EffectKind::Fill)});
    ASSERT_EQ(after.color.width, kSize);
    int holes = 0;
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * kSize + x;
            if (inPlane(x, y)) {
                holes += hole(x, y);
                // Every pixel of the near plane shows it: near depth, near colour.
                EXPECT_NEAR(after.depth[i], view.nearM / 5.0, 1e-6) << x << "," << y;
                EXPECT_EQ(after.color.at(x, y, 2), kNearColor.z) << x << "," << y;
            } else {
                EXPECT_EQ(after.depth[i], before.depth[i]) << x << "," << y;
                EXPECT_EQ(after.color.at(x, y, 2), kFarColor.z) << x << "," << y;
            }
        }
    EXPECT_GT(holes, 40);  // the test has holes to close
}

// Holes in a plane in front of nothing (background) are closed as well, and the plane does not
// grow into the background.
TEST_F(PostEffects, FillClosesHolesInFrontOfBackground) {
    const View view = frontView();
    const auto inPlane = [](int x, int y) { return x >= 10 && x < 54 && y >= 20 && y < 44; };
    const auto hole = [](int x, int y) { return (x + 3 * y) % 9 == 0; };
    const cloud::PointChunk plane =
        solidCloud(perPixel(
                       view, [&](int x, int y) { return inPlane(x, y) && !hole(x, y); },
                       [](int, int) { return 3.0; }),
                   kNearColor);
    const Frame after = draw({plane}, {effect(EffectKind::Fill)});
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x)
            EXPECT_EQ(isBackground(after.color, x, y), !inPlane(x, y)) << x << "," << y;
}

// A view-facing plane that fills the whole image, borders included, is left exactly as it was by
// every effect: EDL and SSAO find no crease, blur mixes one colour, edges find no jump, filling
// finds no hole, and neighbours outside the image are not read as background.
TEST_F(PostEffects, FlatViewFacingPlaneStaysFlatToTheBorder) {
    const View view = frontView();
    const cloud::PointChunk plane =
        solidCloud(perPixel(
                       view, [](int, int) { return true; }, [](int, int) { return 4.0; }),
                   kNearColor);
    const Frame plain = draw({plane}, {});
    for (EffectKind kind : kAllKinds) {
        const Frame f = draw({plane}, {effect(kind)});
        const ImageDiff diff = compareImages(f.color, plain.color, 1);
        EXPECT_TRUE(diff.within(0)) << nameOf(kind) << ": " << diff.differingPixels
                                    << " pixels changed, by up to " << diff.maxDifference;
        EXPECT_EQ(f.depth, plain.depth) << nameOf(kind);
    }
}

/** Mean brightness of columns x over the rows away from the image's top and bottom. */
double columnBrightness(const Image& image, std::initializer_list<int> columns) {
    double sum = 0.0;
    int n = 0;
    for (int y = 8; y < kSize - 8; ++y)
        for (int x : columns) {
            sum += brightness(image, x, y);
            ++n;
        }
    return sum / n;
}

/** A V-shaped groove along the image's vertical, its crease at column 32, depthM away, the
 *  walls coming riseM nearer at the image's sides. */
cloud::PointChunk groove(double depthM, double riseM) {
    const View view = frontView();
    return solidCloud(perPixel(
                          view, [](int, int) { return true; },
                          [=](int x, int) { return depthM - riseM * std::abs(x - 32) / 32.0; }),
                      glm::u16vec3{220, 220, 220});
}

// EDL darkens where neighbours are nearer: the crease of a shallow groove (both sides nearer)
// more than its walls (one side nearer).
TEST_F(PostEffects, EdlDarkensCreases) {
    const Frame f = draw({groove(8.0, 0.6)}, {effect(EffectKind::Edl)});
    const double crease = columnBrightness(f.color, {32});
    const double wall = columnBrightness(f.color, {12, 52});
    EXPECT_LT(crease, 0.85 * wall) << "crease " << crease << ", walls " << wall;
    EXPECT_GT(wall, 100.0);  // the walls are not all dark
}

// SSAO closes in the crease of a right-angled groove and leaves its flat walls open.
TEST_F(PostEffects, SsaoDarkensCreases) {
    EffectSettings ssao = effect(EffectKind::Ssao);
    ssao.ssao.radiusM = 2.0;  // about 8 pixels at the crease
    ssao.ssao.samples = 32;
    const Frame f = draw({groove(8.0, 6.0)}, {ssao});
    const double crease = columnBrightness(f.color, {31, 32, 33});
    const double wall = columnBrightness(f.color, {12, 52});
    EXPECT_LT(crease, 0.85 * wall) << "crease " << crease << ", walls " << wall;
    EXPECT_GT(wall, 0.95 * 220);  // flat walls: next to no occlusion
}

// Degenerate frames: nothing drawn, one point, a point so far that its depth is nearly 0,
// points on the image border. Every effect gives depths in [0, 1], keeps background as it was and
// leaves the single points' own pixels lit.
TEST_F(PostEffects, DegenerateFramesStayFinite) {
    const View view = frontView();
    std::vector<std::vector<cloud::PointChunk>> frames;
    frames.push_back({});
    frames.push_back({solidCloud({unprojectPixel(view, {20.5, 30.5}, 2.0)}, kNearColor)});
    frames.push_back({solidCloud({unprojectPixel(view, {40.5, 10.5}, 1e9)}, kNearColor)});
    frames.push_back({solidCloud(
        {unprojectPixel(view, {0.5, 0.5}, 2.0), unprojectPixel(view, {63.5, 63.5}, 3.0),
         unprojectPixel(view, {0.5, 63.5}, 2.5), unprojectPixel(view, {63.5, 0.5}, 2.0)},
        kNearColor)});
    std::vector<EffectSettings> all;
    for (EffectKind k : kAllKinds) all.push_back(effect(k));
    all[4].edges.color = glm::vec3(1.0f, 0.5f, 0.0f);  // edges of lone points: not background
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const Frame plain = draw(frames[i], {});
        for (const std::vector<EffectSettings>& fx : std::vector<std::vector<EffectSettings>>{
                 {all[0]}, {all[1]}, {all[2]}, {all[3]}, {all[4]}, all}) {
            const std::string what = "frame " + std::to_string(i) + ", " +
                                     std::string(nameOf(fx[0].kind)) + (fx.size() > 1 ? "..." : "");
            const Frame f = draw(frames[i], fx);
            expectSaneDepth(f.depth, what);
            for (int y = 0; y < kSize; ++y)
                for (int x = 0; x < kSize; ++x) {
                    EXPECT_EQ(isBackground(f.color, x, y), isBackground(plain.color, x, y))
                        << what << " at " << x << "," << y;
                    EXPECT_EQ(f.depth[static_cast<std::size_t>(y) * kSize + x] == 0.0f,
                              plain.depth[static_cast<std::size_t>(y) * kSize + x] == 0.0f)
                        << what << " at " << x << "," << y;
                }
        }
    }
}

// Only what is listed exists: no effect, no post pass, no post target, no GPU-time row; listing
// effects adds exactly their passes (in order), a scratch target per view and SSAO's occlusion
// textures; clearing them frees it all again.
TEST_F(PostEffects, OnlyListedEffectsAreAllocatedAndRun) {
    RenderSettings settings;
    settings.syncGpuTimes = true;
    auto created = StereoRenderer::create(settings);
    ASSERT_TRUE(created.ok()) << created.error().message();
    StereoRenderer& r = **created;
    r.addCloud(solidCloud({{0.0, 0.0, -3.0}}, kNearColor), 8);
    const std::array<View, 2> views = {frontView({-0.03, 0, 0}), frontView({0.03, 0, 0})};
    const auto rows = [](const FrameTimes& t) {
        std::vector<std::string> names;
        for (const PassTime& p : t.passes) names.push_back(p.name);
        return names;
    };
    const std::vector<std::string> base = {"clear", "points"};
    EXPECT_EQ(r.passNames(), base);
    FrameTimes t = r.render(views);
    EXPECT_EQ(rows(t), base);
    const std::size_t baseBytes = r.targetBytes();
    EXPECT_EQ(baseBytes, std::size_t{2} * 8 * kSize * kSize);  // two views, RGBA8 + depth32F

    ASSERT_TRUE(r.setEffects({effect(EffectKind::Ssao), effect(EffectKind::Edl)}).ok());
    const std::vector<std::string> withFx = {"clear", "points", "ssao", "edl"};
    EXPECT_EQ(r.passNames(), withFx);
    t = r.render(views);
    EXPECT_EQ(rows(t), withFx);
    for (const PassTime& p : t.passes) EXPECT_GE(p.gpuMs, 0.0) << p.name;
    // A scratch target per view (8 bytes a pixel), two R8 occlusion textures per view.
    EXPECT_EQ(r.targetBytes(), 2 * baseBytes + std::size_t{2} * 2 * kSize * kSize);

    ASSERT_TRUE(r.setEffects({effect(EffectKind::Blur)}).ok());
    t = r.render(views);
    EXPECT_EQ(rows(t), (std::vector<std::string>{"clear", "points", "blur"}));
    EXPECT_EQ(r.targetBytes(), 2 * baseBytes);

    ASSERT_TRUE(r.setEffects({}).ok());
    t = r.render(views);
    EXPECT_EQ(rows(t), base);
    EXPECT_EQ(r.targetBytes(), baseBytes);

    // Bad lists are refused and change nothing.
    EffectSettings bad = effect(EffectKind::Fill);
    bad.fill.radiusPx = 0;
    EXPECT_EQ(r.setEffects({bad}).error().kind, ErrorKind::BadInput);
    EXPECT_EQ(r.setEffects({effect(EffectKind::Edl), effect(EffectKind::Edl)}).error().kind,
              ErrorKind::BadInput);
    EXPECT_EQ(r.passNames(), base);
}

// The chain runs in the listed order: edges then blur (blurred outlines) differs from blur then
// edges (sharp outlines).
TEST_F(PostEffects, ChainRunsInListedOrder) {
    const View view = frontView();
    const cloud::PointChunk square =
        solidCloud(perPixel(
                       view, [](int x, int y) { return x > 20 && x < 44 && y > 20 && y < 44; },
                       [](int x, int) { return 3.0 + 0.01 * x; }),
                   kNearColor);
    const Frame a = draw({square}, {effect(EffectKind::Edges), effect(EffectKind::Blur)});
    const Frame b = draw({square}, {effect(EffectKind::Blur), effect(EffectKind::Edges)});
    EXPECT_GT(compareImages(a.color, b.color, 2).differingPixels, 20u);
}

TEST_F(PostEffects, GoldenEachEffectAndAChainOnARealScan) {
    const View view = autzenOblique(160, 120);
    EffectSettings ssao = effect(EffectKind::Ssao);
    ssao.ssao.radiusM = 15.0;  // feet: a few point spacings of this scan
    // At 160 x 120 a pixel spans several feet of ground, so neighbouring depths differ more
    // than at a headset's resolution: a quarter of Potree's strength shades alike.
    EffectSettings edl = effect(EffectKind::Edl);
    edl.edl.strength = 0.25;
    struct Case {
        std::string name;
        std::vector<EffectSettings> effects;
    };
    const std::vector<Case> cases = {
        {"fill", {effect(EffectKind::Fill)}},
        {"edl", {edl}},
        {"ssao", {ssao}},
        {"blur", {effect(EffectKind::Blur)}},
        {"edges", {effect(EffectKind::Edges)}},
        {"chain",
         {effect(EffectKind::Fill), ssao, edl, effect(EffectKind::Blur),
          effect(EffectKind::Edges)}},
    };
    const Frame plain = draw({autzen()}, {}, view);
    for (const Case& c : cases) {
        const Frame f = draw({autzen()}, c.effects, view);
        expectSaneDepth(f.depth, c.name);
        // Each does something to this scan.
        EXPECT_GT(compareImages(f.color, plain.color, 2).differingPixels, 100u) << c.name;
        expectMatchesGolden(f.color, "effect_" + c.name + ".png", "golden_effects");
    }
}

}  // namespace
}  // namespace pcvr::render::test
