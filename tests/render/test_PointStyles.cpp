// Primitives, point sizes, MSAA, the hidden-area mask and single-pass stereo on a real scan
// (las/autzen_trim.las, 110,000 points, drawn whole), plus the properties each must keep.
//
// Golden images: tests/expected_images/style_<name>.png (tests/render/GoldenImage.h: channel
// tolerance 8, at most 0.5 % differing pixels). To refresh them after an intended change:
// PCVR_UPDATE_GOLDEN=1 build/tests/test_render --gtest_filter='PointStyles.Golden*', then look at
// the new PNGs before committing them.

#include "cloud/io/Reader.h"
#include "render/StereoRenderer.h"
#include "tests/render/Autzen.h"
#include "tests/render/GlTest.h"
#include "tests/render/GoldenImage.h"
#include "tests/support/TestData.h"

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <cstdlib>
#include <map>
#include <set>

namespace pcvr::render::test {
namespace {

/** Straight down from `height` above the scan's middle (units of the file: US feet). */
View overhead(int width, int height, double z, const FovTangents& fov = {}) {
    return makeView(width, height, Pose{{636590.0, 849216.0, z}, {1, 0, 0, 0}}, fov);
}

class PointStyles : public GlTest {
  protected:
    std::unique_ptr<StereoRenderer> renderer(const RenderSettings& settings) {
        auto r = StereoRenderer::create(settings);
        EXPECT_TRUE(r.ok()) << r.error().message();
        if (!r) return nullptr;
        (*r)->addCloud(autzen(), 0);
        return std::move(r).value();
    }
};

bool isBackground(const Image& image, int x, int y) {
    return image.at(x, y, 0) == 0 && image.at(x, y, 1) == 0 && image.at(x, y, 2) == 0;
}

std::size_t litPixels(const Image& image) {
    std::size_t lit = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) lit += !isBackground(image, x, y);
    return lit;
}

void expectStyleGolden(const Image& actual, const std::string& name) {
    render::test::expectMatchesGolden(actual, "style_" + name + ".png", "golden_styles");
    // Not trivially empty: a quarter of the image shows points.
    EXPECT_GT(litPixels(actual), static_cast<std::size_t>(actual.width * actual.height / 4));
}

TEST_F(PointStyles, GoldenPrimitivesAndSizeModes) {
    struct Case {
        std::string name;
        Primitive primitive;
        PointSize size;
    };
    PointSize fixed;
    fixed.px = 4.0f;
    PointSize attenuated;
    attenuated.mode = SizeMode::Attenuated;
    attenuated.sizeM = 2.5;  // feet, in this scan
    PointSize adaptive;
    adaptive.mode = SizeMode::Adaptive;
    const std::vector<Case> cases = {
        {"square_fixed", Primitive::Square, fixed},
        {"round_fixed", Primitive::Round, fixed},
        {"paraboloid_fixed", Primitive::Paraboloid, fixed},
        {"round_attenuated", Primitive::Round, attenuated},
        {"square_adaptive", Primitive::Square, adaptive},
    };
    const View view = autzenOblique(160, 120);
    for (const Case& c : cases) {
        RenderSettings settings;
        settings.primitive = c.primitive;
        settings.pointSize = c.size;
        auto r = renderer(settings);
        ASSERT_TRUE(r);
        r->render(std::span(&view, 1));
        expectStyleGolden(r->readColor(0), c.name);
    }
}

TEST_F(PointStyles, RoundSplatsDropTheCornersOfSquares) {
    RenderSettings settings;
    settings.pointSize.px = 9.0f;
    const View view = overhead(128, 96, 2000.0);  // far: points stand apart
    auto square = renderer(settings);
    settings.primitive = Primitive::Round;
    auto round = renderer(settings);
    ASSERT_TRUE(square && round);
    square->render(std::span(&view, 1));
    round->render(std::span(&view, 1));
    const std::size_t s = litPixels(square->readColor(0));
    const std::size_t r = litPixels(round->readColor(0));
    EXPECT_GT(r, 0u);
    EXPECT_LT(r, s);
}

TEST_F(PointStyles, ParaboloidDepthBulgesTowardTheEyeAndStaysInRange) {
    // A few points at 1e7 m, one of them just past the near plane; 24 px splats.
    const glm::dvec3 base{1.0e7, -1.0e7, 250.0};
    std::vector<glm::dvec3> positions = {base + glm::dvec3(-0.03, 0.03, -0.051),
                                         base + glm::dvec3(0.02, 0.01, -1.0),
                                         base + glm::dvec3(-0.5, 0.3, -5.0)};
    RenderSettings settings;
    settings.primitive = Primitive::Paraboloid;
    settings.pointSize.px = 24.0f;
    auto r = StereoRenderer::create(settings);
    ASSERT_TRUE(r.ok());
    (*r)->addCloud(solidCloud(positions, {255, 255, 255}), 8);
    const View view = makeView(64, 64, Pose{base, {1, 0, 0, 0}});
    (*r)->render(std::span(&view, 1));
    const std::vector<float> depth = (*r)->readDepth(0);
    ASSERT_EQ(depth.size(), 64u * 64u);
    for (const float d : depth) {
        ASSERT_TRUE(std::isfinite(d));
        ASSERT_GE(d, 0.0f);
        ASSERT_LE(d, 1.0f);
    }
    // The point 1 m ahead: its centre is nearer than its rim (reverse-Z: larger), by at most its
    // radius: 12 px at 1 m with 32 px per unit of tangent is 0.375 m.
    const glm::dvec2 c = projectToPixel(view, positions[1]);
    const int cx = static_cast<int>(c.x), cy = static_cast<int>(c.y);
    // Depth rows run top to bottom like images; sample right of the centre.
    const float centre = depth[cy * 64 + cx + 4];
    const float rim = depth[cy * 64 + cx + 11];
    EXPECT_GT(centre, rim);
    EXPECT_LE(view.nearM / centre, 1.0 + 1e-3);
    EXPECT_GE(view.nearM / rim, 1.0 - 0.375 - 1e-3);
    // The point at the near plane: depth clamps at 1 (the near plane) and is never NaN.
    const glm::dvec2 n = projectToPixel(view, positions[0]);
    EXPECT_FLOAT_EQ(depth[static_cast<int>(n.y) * 64 + static_cast<int>(n.x)], 1.0f);
}

TEST_F(PointStyles, HiddenAreaMaskKeepsEveryCoveredPixelEmpty) {
    // The mask covers the left half and a corner triangle on the right.
    const std::vector<glm::vec2> mask = {{0, 0}, {0.5f, 0},  {0.5f, 1}, {0, 0},    {0.5f, 1},
                                         {0, 1}, {0.75f, 1}, {1, 1},    {1, 0.75f}};
    for (const StereoMode stereo : {StereoMode::TwoPass, StereoMode::SinglePass}) {
        RenderSettings settings;
        settings.hiddenArea = true;
        settings.stereo = stereo;
        settings.pointSize.px = 3.0f;
        auto r = renderer(settings);
        ASSERT_TRUE(r);
        r->setHiddenArea(0, mask);
        r->setHiddenArea(1, mask);
        const View eye = overhead(96, 64, 700.0);
        const std::array<View, 2> views = {eye, eye};
        r->render(views);
        for (int v = 0; v < 2; ++v) {
            const Image image = r->readColor(v);
            std::size_t inside = 0, outside = 0;
            for (int y = 0; y < image.height; ++y)
                for (int x = 0; x < image.width; ++x) {
                    // Pixel centre in normalised viewport coordinates (origin lower left).
                    const glm::dvec2 p{(x + 0.5) / image.width, 1.0 - (y + 0.5) / image.height};
                    const bool hidden = p.x < 0.5 || p.x + p.y > 1.75;
                    if (hidden)
                        inside += !isBackground(image, x, y);
                    else
                        outside += !isBackground(image, x, y);
                }
            EXPECT_EQ(inside, 0u) << nameOf(stereo) << " view " << v;
            EXPECT_GT(outside, 96u * 64u / 4u) << nameOf(stereo) << " view " << v;
        }
        // The pass runs and is timed under its name.
        EXPECT_EQ(r->passNames()[1], "hidden_area");
    }
}

TEST_F(PointStyles, SinglePassAgreesWithTwoPass) {
    const View centre = autzenOblique(120, 96);
    std::array<View, 2> eyes = {centre, centre};
    eyes[0].eyeInWorld.position -= centre.eyeInWorld.orientation * glm::dvec3(0.1, 0, 0);
    eyes[1].eyeInWorld.position += centre.eyeInWorld.orientation * glm::dvec3(0.1, 0, 0);
    RenderSettings settings;
    settings.pointSize.px = 2.0f;
    auto twoPass = renderer(settings);
    settings.stereo = StereoMode::SinglePass;
    auto singlePass = renderer(settings);
    ASSERT_TRUE(twoPass && singlePass);
    const FrameTimes a = twoPass->render(eyes);
    const FrameTimes b = singlePass->render(eyes);
    EXPECT_EQ(a.pointsDrawn, b.pointsDrawn);
    for (int v = 0; v < 2; ++v) {
        const ImageDiff diff = compareImages(singlePass->readColor(v), twoPass->readColor(v), 8);
        ASSERT_TRUE(diff.sameShape);
        // Only points within a pixel of the inner border may shrink; allow 1 % of the pixels.
        EXPECT_LE(diff.differingFraction, 0.01) << "view " << v;
    }
    EXPECT_EQ(singlePass->passNames().back(), "resolve");
}

TEST_F(PointStyles, SinglePassKeepsPointsOutOfTheOtherEye) {
    // One large point just inside the left eye's right border, one just inside the right eye's
    // left border: neither may spill across.
    const View eye = makeView(40, 40, Pose{{0, 0, 0}, {1, 0, 0, 0}});
    const std::vector<glm::dvec3> positions = {unprojectPixel(eye, {39.0, 20.0}, 5.0),
                                               unprojectPixel(eye, {1.0, 20.0}, 5.0)};
    RenderSettings settings;
    settings.stereo = StereoMode::SinglePass;
    settings.pointSize.px = 16.0f;
    auto r = StereoRenderer::create(settings);
    ASSERT_TRUE(r.ok());
    (*r)->addCloud(solidCloud(positions, {255, 255, 255}), 8);
    const std::array<View, 2> views = {eye, eye};
    (*r)->render(views);
    const Image left = (*r)->readColor(0), right = (*r)->readColor(1);
    // Each eye shows its own border point shrunk to fit, and nothing of the other's.
    EXPECT_FALSE(isBackground(left, 39, 20));
    EXPECT_FALSE(isBackground(right, 1, 20));
    EXPECT_FALSE(isBackground(left, 1, 20));  // both points in both eyes: the views are equal
    // The border points did not stay 16 px wide: nothing of them 5 px inside, and nothing of
    // the left eye's spilled into the right eye's first pixels (nor the reverse).
    EXPECT_TRUE(isBackground(left, 34, 20));
    EXPECT_TRUE(isBackground(right, 6, 20));
    // At the outer borders the same points keep their size.
    EXPECT_FALSE(isBackground(left, 6, 20));
    EXPECT_FALSE(isBackground(right, 34, 20));
}

TEST_F(PointStyles, MsaaResolvesBlendedEdgesIntoTheViewTarget) {
    RenderSettings settings;
    settings.primitive = Primitive::Round;
    settings.pointSize.px = 7.0f;
    settings.color.mode = ColorMode::Constant;
    const View view = overhead(96, 64, 2000.0);
    auto plain = renderer(settings);
    settings.msaa = 4;
    auto msaa = renderer(settings);
    ASSERT_TRUE(plain && msaa);
    plain->render(std::span(&view, 1));
    msaa->render(std::span(&view, 1));
    const auto greys = [](const Image& image) {
        std::size_t partial = 0;
        for (int y = 0; y < image.height; ++y)
            for (int x = 0; x < image.width; ++x)
                partial += image.at(x, y, 0) > 0 && image.at(x, y, 0) < 255;
        return partial;
    };
    EXPECT_EQ(greys(plain->readColor(0)), 0u);  // white discs on black, nothing between
    EXPECT_GT(greys(msaa->readColor(0)), 10u);  // anti-aliased rims
    EXPECT_EQ(msaa->passNames().back(), "resolve");
    // Depth is resolved too.
    std::size_t drawn = 0;
    for (const float d : msaa->readDepth(0)) drawn += d > 0.0f;
    EXPECT_GT(drawn, 0u);
}

TEST_F(PointStyles, PrimitiveSwitchesAtRunTime) {
    // Switched on a renderer that has drawn: the image is the one a renderer made with the new
    // primitive draws, bit for bit, for both render methods; the passes stay as they were.
    const View view = overhead(128, 96, 2000.0);
    for (const RenderMethod method : {RenderMethod::Points, RenderMethod::Compute}) {
        RenderSettings settings;
        settings.method = method;
        settings.pointSize.px = 7.0f;
        settings.effects = {effectOf(EffectKind::Edl)};
        auto switched = renderer(settings);
        ASSERT_TRUE(switched);
        const std::vector<std::string> passes = switched->passNames();
        switched->render(std::span(&view, 1));
        const Image squares = switched->readColor(0);
        for (const Primitive p : {Primitive::Round, Primitive::Paraboloid, Primitive::Square}) {
            ASSERT_TRUE(switched->setPrimitive(p).ok());
            EXPECT_EQ(switched->settings().primitive, p);
            EXPECT_EQ(switched->passNames(), passes);
            switched->render(std::span(&view, 1));
            settings.primitive = p;
            auto fresh = renderer(settings);
            ASSERT_TRUE(fresh);
            fresh->render(std::span(&view, 1));
            const Image a = switched->readColor(0);
            EXPECT_TRUE(a.pixels == fresh->readColor(0).pixels)
                << nameOf(method) << " " << nameOf(p);
            // Round and paraboloid splats leave the squares' corners dark.
            if (p == Primitive::Round) {
                EXPECT_LT(litPixels(a), litPixels(squares));
            }
        }
        EXPECT_TRUE(switched->readColor(0).pixels == squares.pixels);
    }
    // While a live session's render.method auto is still timing both methods, frame by frame:
    // each frame looks like a fresh renderer of the method it drew with.
    RenderSettings settings;
    settings.pointSize.px = 7.0f;
    settings.primitive = Primitive::Round;
    std::map<RenderMethod, Image> expected;
    for (const RenderMethod method : {RenderMethod::Points, RenderMethod::Compute}) {
        settings.method = method;
        auto fresh = renderer(settings);
        ASSERT_TRUE(fresh);
        fresh->render(std::span(&view, 1));
        expected[method] = fresh->readColor(0);
    }
    settings.method = RenderMethod::Auto;
    settings.measureAuto = true;
    settings.primitive = Primitive::Square;
    auto trial = renderer(settings);
    ASSERT_TRUE(trial);
    trial->render(std::span(&view, 1));
    ASSERT_TRUE(trial->setPrimitive(Primitive::Round).ok());
    std::set<RenderMethod> seen;
    for (int frame = 0; frame < 6; ++frame) {
        const RenderMethod method = trial->settings().method;
        seen.insert(method);
        trial->render(std::span(&view, 1));
        EXPECT_TRUE(trial->readColor(0).pixels == expected[method].pixels)
            << "frame " << frame << " " << nameOf(method);
    }
    EXPECT_EQ(seen.size(), 2u);  // both methods drew
}

TEST_F(PointStyles, SizeModeSwitchesAtRunTime) {
    // As the primitive: switched on a renderer that has drawn, the image is a fresh renderer's
    // with the new size, bit for bit, for both methods; a size validate() rejects changes
    // nothing.
    const View view = overhead(128, 96, 2000.0);
    for (const RenderMethod method : {RenderMethod::Points, RenderMethod::Compute}) {
        RenderSettings settings;
        settings.method = method;
        settings.pointSize.px = 2.0f;
        settings.pointSize.sizeM = 200.0;  // attenuated: wider than the 2 px at this distance
        auto switched = renderer(settings);
        ASSERT_TRUE(switched);
        const std::vector<std::string> passes = switched->passNames();
        switched->render(std::span(&view, 1));
        const Image fixed = switched->readColor(0);
        for (const SizeMode m : {SizeMode::Attenuated, SizeMode::Adaptive, SizeMode::Fixed}) {
            PointSize size = settings.pointSize;
            size.mode = m;
            ASSERT_TRUE(switched->setPointSize(size).ok());
            EXPECT_EQ(switched->settings().pointSize.mode, m);
            EXPECT_EQ(switched->passNames(), passes);
            switched->render(std::span(&view, 1));
            RenderSettings fresh = settings;
            fresh.pointSize = size;
            auto made = renderer(fresh);
            ASSERT_TRUE(made);
            made->render(std::span(&view, 1));
            const Image a = switched->readColor(0);
            EXPECT_TRUE(a.pixels == made->readColor(0).pixels)
                << nameOf(method) << " " << nameOf(m);
            if (m == SizeMode::Attenuated) EXPECT_GT(litPixels(a), litPixels(fixed));
        }
        PointSize bad = settings.pointSize;
        bad.px = -1.0f;
        const Status refused = switched->setPointSize(bad);
        ASSERT_FALSE(refused.ok());
        EXPECT_EQ(refused.error().kind, ErrorKind::BadInput);
        EXPECT_EQ(switched->settings().pointSize.px, 2.0f);
        switched->render(std::span(&view, 1));
        EXPECT_TRUE(switched->readColor(0).pixels == fixed.pixels);
    }
}

TEST_F(PointStyles, OnlyThePassesTheSettingsUseExist) {
    EXPECT_EQ(StereoRenderer::create(RenderSettings{}).value()->passNames(),
              (std::vector<std::string>{"clear", "points"}));
    RenderSettings all;
    all.hiddenArea = true;
    all.msaa = 2;
    EXPECT_EQ(StereoRenderer::create(all).value()->passNames(),
              (std::vector<std::string>{"clear", "hidden_area", "points", "resolve"}));
    RenderSettings bad;
    bad.msaa = 3;
    EXPECT_EQ(StereoRenderer::create(bad).error().kind, ErrorKind::BadInput);
}

}  // namespace
}  // namespace pcvr::render::test
