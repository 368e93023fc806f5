// Panorama geometry: equirectangular directions and pixels, and markers at known directions drawn
// into mono and omni-directional stereo panoramas where those directions say.

#include "render/GlContext.h"
#include "serve/Panorama.h"
#include "tests/serve/Markers.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <numbers>

namespace pcvr::serve {
namespace {

using test::Marker;

constexpr double kPi = std::numbers::pi;

TEST(Equirect, CentreColumnLooksAlongTheHeadingAndLeftIsCounterClockwise) {
    const int w = 360, h = 180;
    const glm::dvec3 north = equirectDirection(0.0, w, h, 180.0, 90.0);
    EXPECT_NEAR(north.x, 0.0, 1e-12);
    EXPECT_NEAR(north.y, 1.0, 1e-12);
    const glm::dvec3 west = equirectDirection(0.0, w, h, 90.0, 90.0);
    EXPECT_NEAR(west.x, -1.0, 1e-12);
    const glm::dvec3 zenith = equirectDirection(0.0, w, h, 10.0, 0.0);
    EXPECT_NEAR(zenith.z, 1.0, 1e-12);
    // Heading 90 (west) puts west in the middle.
    const glm::dvec3 mid = equirectDirection(90.0, w, h, 180.0, 90.0);
    EXPECT_NEAR(mid.x, -1.0, 1e-12);
}

TEST(Equirect, PixelInvertsDirectionEverywhere) {
    const int w = 512, h = 256;
    for (double heading : {0.0, 37.0, -120.0})
        for (double x = 0.5; x < w; x += 31.0)
            for (double y = 1.5; y < h; y += 17.0) {
                const glm::dvec2 p =
                    equirectPixel(heading, w, h, 3.0 * equirectDirection(heading, w, h, x, y));
                EXPECT_NEAR(p.x, x, 1e-9) << heading << " " << x << " " << y;
                EXPECT_NEAR(p.y, y, 1e-9);
            }
}

TEST(Equirect, LookPoseLooksAlongForward) {
    const Pose p = lookPose({1, 2, 3}, {0, 0, -1}, {0, 1, 0});
    const glm::dvec3 f = p.forward();
    EXPECT_NEAR(f.z, -1.0, 1e-12);
    const glm::dvec3 up = p.orientation * glm::dvec3(0, 1, 0);
    EXPECT_NEAR(up.y, 1.0, 1e-12);
}

TEST(PanoramaRequest, OutOfRangeParametersNameThemselves) {
    auto whereOf = [](const PanoramaRequest& r) {
        const Status s = validatePanorama(r);
        EXPECT_FALSE(s.ok());
        if (s.ok()) return std::string();
        EXPECT_EQ(s.error().kind, ErrorKind::BadInput);
        return s.error().where;
    };
    PanoramaRequest r;
    EXPECT_TRUE(validatePanorama(r).ok());
    r.width = 1023;
    EXPECT_EQ(whereOf(r), "width");
    r.width = kMaxPanoramaWidth + 2;
    EXPECT_EQ(whereOf(r), "width");
    r.width = 960;
    r.stereo = true;
    r.strips = 7;
    EXPECT_EQ(whereOf(r), "strips");
    r.strips = 2;
    EXPECT_EQ(whereOf(r), "strips");
    r.strips = 32;
    r.ipdM = -0.01;
    EXPECT_EQ(whereOf(r), "ipd");
    r.ipdM = 0.064;
    r.centreWorld.y = std::nan("");
    EXPECT_EQ(whereOf(r), "y");
    r.centreWorld.y = 0.0;
    r.headingDeg = INFINITY;
    EXPECT_EQ(whereOf(r), "heading");
    r.headingDeg = 0.0;
    // A mono request ignores the stereo knobs.
    r.stereo = false;
    r.strips = 7;
    EXPECT_TRUE(validatePanorama(r).ok());
}

TEST(PanoramaStyle, NamesTheScenesEffectsNoneOrAChain) {
    std::vector<render::EffectSettings> scene = {render::effectOf(render::EffectKind::Ssao)};
    auto own = styleEffects("scene", scene);
    ASSERT_TRUE(own.ok());
    ASSERT_EQ(own->size(), 1u);
    EXPECT_EQ((*own)[0].kind, render::EffectKind::Ssao);
    auto none = styleEffects("none", scene);
    ASSERT_TRUE(none.ok());
    EXPECT_TRUE(none->empty());
    auto chain = styleEffects("fill+edl", scene);
    ASSERT_TRUE(chain.ok()) << chain.error().message();
    ASSERT_EQ(chain->size(), 2u);
    EXPECT_EQ((*chain)[0].kind, render::EffectKind::Fill);
    EXPECT_EQ((*chain)[1].kind, render::EffectKind::Edl);
    for (const char* bad : {"sparkle", "edl+edl", "", "fill+", "Scene"}) {
        auto r = styleEffects(bad, scene);
        ASSERT_FALSE(r.ok()) << bad;
        EXPECT_EQ(r.error().where, "style") << bad;
    }
    PanoramaRequest req;
    req.style = "edl+sparkle";
    EXPECT_EQ(validatePanorama(req).error().where, "style");
}

class PanoramaRender : public ::testing::Test {
  protected:
    void SetUp() override {
        auto ctx = render::GlContext::createHeadless();
        ASSERT_TRUE(ctx.ok()) << ctx.error().message();
        mContext = std::move(ctx).value();
    }
    /** A renderer of markers about kCentre. */
    std::unique_ptr<PanoramaRenderer> renderer(const std::vector<Marker>& markers,
                                               const std::string& name) {
        const auto file = pcvr::test::scratchDir(name) / "markers.las";
        test::writeMarkers(file, kCentre, markers);
        auto r = PanoramaRenderer::create(test::markerScene(file));
        EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message());
        return r.ok() ? std::move(r).value() : nullptr;
    }

    // Far from the origin, so camera-relative coordinates carry the precision.
    const glm::dvec3 kCentre{512300.25, 5402100.5, 310.0};
    std::unique_ptr<render::GlContext> mContext;
};

// Tolerance: 2 px in y, and 2 px stretched by 1 / cos(elevation) in x, where the equirect image
// stretches a point's square; at 256 px wide a pixel is 1.4 degrees.
void expectMarkerAt(const render::Image& image, int top, int rows, double headingDeg,
                    const Marker& m) {
    const glm::dvec2 want = equirectPixel(headingDeg, image.width, rows, test::markerDirection(m));
    const auto got = test::centroidOf(image, m.rgb, top, rows, want.x);
    ASSERT_TRUE(got) << "marker at azimuth " << m.azimuthDeg << " elevation " << m.elevationDeg
                     << " not drawn";
    const double xTolerance = 2.0 / std::cos(m.elevationDeg * kPi / 180.0);
    EXPECT_NEAR(got->x, want.x, xTolerance) << m.azimuthDeg << " " << m.elevationDeg;
    EXPECT_NEAR(got->y, want.y, 2.0) << m.azimuthDeg << " " << m.elevationDeg;
}

const std::vector<Marker>& compassMarkers() {
    static const std::vector<Marker> markers = {
        {0.0, 0.0, 10.0, {255, 0, 0}},      {90.0, 30.0, 10.0, {0, 255, 0}},
        {-135.0, -20.0, 8.0, {0, 0, 255}},  {45.0, 72.0, 10.0, {255, 255, 0}},
        {178.0, 5.0, 10.0, {255, 0, 255}},  {-60.0, -80.0, 6.0, {0, 255, 255}},
        {-30.0, 50.0, 12.0, {255, 128, 0}},
    };
    return markers;
}

TEST_F(PanoramaRender, MonoMarkersLandWhereTheirDirectionsSay) {
    auto r = renderer(compassMarkers(), "PanoramaMono");
    ASSERT_TRUE(r);
    for (double heading : {0.0, 100.0}) {
        PanoramaRequest req;
        req.centreWorld = kCentre;
        req.headingDeg = heading;
        req.width = 256;
        auto pano = r->render(req);
        ASSERT_TRUE(pano.ok()) << pano.error().message();
        ASSERT_EQ(pano->image.width, 256);
        ASSERT_EQ(pano->image.height, 128);
        EXPECT_EQ(pano->views, 6);
        for (const Marker& m : compassMarkers()) expectMarkerAt(pano->image, 0, 128, heading, m);
    }
}

TEST_F(PanoramaRender, StereoHalvesDifferByTheParallaxOfANearPointOnly) {
    // 16 strips of 22.5 degrees; strip 8 is centred on azimuth -11.25 at heading 0, where the
    // near marker stands, so each eye sees it through that strip's own point of the circle.
    const double stripCentre = -11.25;
    const Marker nearMarker{stripCentre, 0.0, 1.0, {255, 0, 0}, 0.02};
    const Marker farMarker{stripCentre + 90.0, 10.0, 60.0, {0, 255, 0}, 1.0};
    const Marker highMarker{120.0, 75.0, 10.0, {0, 0, 255}};
    auto r = renderer({nearMarker, farMarker, highMarker}, "PanoramaStereo");
    ASSERT_TRUE(r);
    PanoramaRequest req;
    req.centreWorld = kCentre;
    req.width = 256;
    req.stereo = true;
    req.strips = 16;
    req.ipdM = 0.2;
    auto pano = r->render(req);
    ASSERT_TRUE(pano.ok()) << pano.error().message();
    ASSERT_EQ(pano->image.width, 256);
    ASSERT_EQ(pano->image.height, 256);
    EXPECT_EQ(pano->views, 2 * 16 + 2);
    const render::Image& image = pano->image;
    const glm::dvec2 mid = equirectPixel(0.0, 256, 128, test::markerDirection(nearMarker));
    const auto left = test::centroidOf(image, nearMarker.rgb, 0, 128, mid.x);
    const auto right = test::centroidOf(image, nearMarker.rgb, 128, 128, mid.x);
    ASSERT_TRUE(left && right);
    // Each eye half the ipd aside: the marker turns atan(0.1 / 1) toward the other side.
    const double expected = 2.0 * std::atan(0.1 / 1.0) * 256 / (2.0 * kPi);
    EXPECT_NEAR(left->x - right->x, expected, 1.5);
    EXPECT_NEAR(0.5 * (left->x + right->x), mid.x, 1.0);
    EXPECT_NEAR(left->y, right->y, 1.0);
    // The far marker (parallax 0.1 px) and the polar one (drawn from the centre) agree.
    for (const Marker& m : {farMarker, highMarker}) {
        expectMarkerAt(image, 0, 128, 0.0, m);
        expectMarkerAt(image, 128, 128, 0.0, m);
        const glm::dvec2 at = equirectPixel(0.0, 256, 128, test::markerDirection(m));
        const auto l = test::centroidOf(image, m.rgb, 0, 128, at.x);
        const auto rr = test::centroidOf(image, m.rgb, 128, 128, at.x);
        ASSERT_TRUE(l && rr);
        EXPECT_NEAR(l->x, rr->x, 1.0 / std::cos(m.elevationDeg * kPi / 180.0));
    }
}

TEST_F(PanoramaRender, AStyleSwitchesTheEffectsForItsPanoramaOnly) {
    auto r = renderer(compassMarkers(), "PanoramaStyle");
    ASSERT_TRUE(r);
    PanoramaRequest req;
    req.centreWorld = kCentre;
    req.width = 128;
    auto scene = r->render(req);
    ASSERT_TRUE(scene.ok()) << scene.error().message();
    req.style = "edges";
    auto edges = r->render(req);
    ASSERT_TRUE(edges.ok()) << edges.error().message();
    req.style = "none";
    auto none = r->render(req);
    ASSERT_TRUE(none.ok());
    req.style = "scene";
    auto again = r->render(req);
    ASSERT_TRUE(again.ok());
    // The marker scene lists no effects: none is the scene's look; edges outline the markers.
    EXPECT_EQ(none->image.pixels, scene->image.pixels);
    EXPECT_GT(render::compareImages(edges->image, scene->image, 8).differingPixels, 20u);
    EXPECT_EQ(again->image.pixels, scene->image.pixels);
}

/** A scene file of the markers at file with render (a "render" block) and styles. */
session::Scene markerSceneFile(const std::filesystem::path& markers, const nlohmann::json& render,
                               const nlohmann::json& styles, const std::string& name) {
    nlohmann::json doc = {{"format", "pcvr-scene"},
                          {"version", 1},
                          {"clouds", {{{"path", markers.string()}}}},
                          {"render", render}};
    if (!styles.is_null()) doc["styles"] = styles;
    const auto file = markers.parent_path() / (name + ".json");
    pcvr::test::writeFile(file, doc.dump());
    auto scene = session::loadScene(file);
    EXPECT_TRUE(scene.ok()) << scene.error().message();
    return scene.ok() ? *scene : session::Scene{};
}

TEST_F(PanoramaRender, ANamedStyleDrawsAsASceneOfItsSettings) {
    const auto dir = pcvr::test::scratchDir("PanoramaNamedStyle");
    test::writeMarkers(dir / "markers.las", kCentre, compassMarkers());
    const nlohmann::json plain = {{"primitive", "square"},
                                  {"point_size_px", 3},
                                  {"color", "rgb"},
                                  {"effects", nlohmann::json::array()}};
    const nlohmann::json look = {{"primitive", "round"},
                                 {"point_size_px", 6},
                                 {"color", "elevation"},
                                 {"effects", {"edges"}}};
    auto styled = PanoramaRenderer::create(
        markerSceneFile(dir / "markers.las", plain, {{"heights", look}}, "styled"));
    ASSERT_TRUE(styled.ok()) << styled.error().message();
    nlohmann::json direct = plain;
    direct.update(look);
    auto drawn =
        PanoramaRenderer::create(markerSceneFile(dir / "markers.las", direct, nullptr, "direct"));
    ASSERT_TRUE(drawn.ok()) << drawn.error().message();
    EXPECT_EQ((*styled)->styleNames(), std::vector<std::string>{"heights"});

    PanoramaRequest req;
    req.centreWorld = kCentre;
    req.width = 128;
    auto before = (*styled)->render(req);
    ASSERT_TRUE(before.ok()) << before.error().message();
    req.style = "heights";
    auto named = (*styled)->render(req);
    ASSERT_TRUE(named.ok()) << named.error().message();
    req.stereo = true;
    req.strips = 8;
    auto namedStereo = (*styled)->render(req);
    ASSERT_TRUE(namedStereo.ok()) << namedStereo.error().message();
    req.style = "scene";
    auto ownStereo = (*drawn)->render(req);
    ASSERT_TRUE(ownStereo.ok());
    req.stereo = false;
    auto own = (*drawn)->render(req);
    ASSERT_TRUE(own.ok());
    auto after = (*styled)->render(req);
    ASSERT_TRUE(after.ok());
    // The style's panorama is the directly drawn scene's, byte for byte, mono and stereo...
    EXPECT_EQ(named->image.pixels, own->image.pixels);
    EXPECT_EQ(namedStereo->image.pixels, ownStereo->image.pixels);
    // ...and not the plain look, which the scene's requests still get.
    EXPECT_GT(render::compareImages(named->image, before->image, 8).differingPixels, 100u);
    EXPECT_EQ(after->image.pixels, before->image.pixels);

    // A name that is no style of the scene and no effect style is bad input naming style,
    // listing the scene's styles.
    req.style = "height";
    auto unknown = (*styled)->render(req);
    ASSERT_FALSE(unknown.ok());
    EXPECT_EQ(unknown.error().where, "style");
    EXPECT_NE(unknown.error().what.find("heights"), std::string::npos) << unknown.error().what;
}

TEST_F(PanoramaRender, BadRequestIsBadInputAndDrawsNothing) {
    auto r = renderer({Marker{}}, "PanoramaBad");
    ASSERT_TRUE(r);
    PanoramaRequest req;
    req.width = 255;
    auto pano = r->render(req);
    ASSERT_FALSE(pano.ok());
    EXPECT_EQ(pano.error().kind, ErrorKind::BadInput);
    EXPECT_EQ(pano.error().where, "width");
}

}  // namespace
}  // namespace pcvr::serve
