// Data layers (render/Layers.h, docs/layers.md): the rules that put points in layers, and what
// hiding a layer and the focus techniques (mask, blend) do to a frame, pixel for pixel, on
// crafted scenes, a real classified scan (las/mvk-thin.las: classes 1, 2, 4, 5, 9, 12) and a
// store built from it.

#include "cloud/io/Reader.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "render/Layers.h"
#include "render/StereoRenderer.h"
#include "render/StoreClouds.h"
#include "tests/render/GlTest.h"
#include "tests/support/TestData.h"

#include <algorithm>
#include <array>
#include <set>

namespace pcvr::render::test {
namespace {

LayerSettings layer(std::string name, std::vector<std::uint8_t> classes,
                    LayerPriority priority = LayerPriority::Neutral) {
    LayerSettings l;
    l.name = std::move(name);
    l.select.classes = std::move(classes);
    l.priority = priority;
    return l;
}

ColorSettings constant(glm::vec3 rgb) {
    ColorSettings c;
    c.mode = ColorMode::Constant;
    c.constant = rgb;
    return c;
}

TEST(LayerRules, EachCriterionMustHoldAndMissingAttributesDoNot) {
    LayerPoint p;
    p.z = 12.0;
    p.classification = 6;
    p.returnNumber = 2;
    p.numberOfReturns = 3;
    p.intensity = 900;
    p.gpsTime = 5.5;
    LayerSelect all;
    EXPECT_TRUE(matches(all, 0, p));
    EXPECT_TRUE(matches(all, 3, LayerPoint{}));  // the whole cloud, whatever it holds
    LayerSelect s;
    s.classes = {2, 6};
    EXPECT_TRUE(matches(s, 0, p));
    s.classes = {2};
    EXPECT_FALSE(matches(s, 0, p));
    s.classes = {};
    s.returns = ReturnRule::Intermediate;
    EXPECT_TRUE(matches(s, 0, p));
    s.returns = ReturnRule::First;
    EXPECT_FALSE(matches(s, 0, p));
    s.returns = ReturnRule::Last;
    EXPECT_FALSE(matches(s, 0, p));
    s.returns = ReturnRule::Number;
    s.returnNumber = 2;
    EXPECT_TRUE(matches(s, 0, p));
    LayerPoint noReturns = p;
    noReturns.returnNumber = -1;
    EXPECT_FALSE(matches(s, 0, noReturns));
    s = {};
    s.intensity = std::array<double, 2>{900.0, 1000.0};  // closed ranges
    EXPECT_TRUE(matches(s, 0, p));
    s.intensity = std::array<double, 2>{901.0, 1000.0};
    EXPECT_FALSE(matches(s, 0, p));
    s = {};
    s.elevation = std::array<double, 2>{10.0, 12.0};
    EXPECT_TRUE(matches(s, 0, p));
    s.elevation = std::array<double, 2>{12.5, 20.0};
    EXPECT_FALSE(matches(s, 0, p));
    s = {};
    s.gpsTime = std::array<double, 2>{5.0, 6.0};
    EXPECT_TRUE(matches(s, 0, p));
    LayerPoint untimed = p;
    untimed.gpsTime.reset();
    EXPECT_FALSE(matches(s, 0, untimed));
    s = {};
    s.cloud = 1;
    EXPECT_FALSE(matches(s, 0, p));
    EXPECT_TRUE(matches(s, 1, p));
    s.classes = {6};
    s.elevation = std::array<double, 2>{0.0, 1.0};
    EXPECT_FALSE(matches(s, 1, p)) << "every criterion must hold";
}

TEST(LayerRules, APointIsInTheFirstLayerItMeets) {
    const std::vector<LayerSettings> layers = {layer("buildings", {6}), layer("also", {6, 2}),
                                               layer("rest", {})};
    LayerPoint p;
    p.classification = 6;
    EXPECT_EQ(layerOf(layers, 0, p), 0);
    p.classification = 2;
    EXPECT_EQ(layerOf(layers, 0, p), 1);
    p.classification = 9;
    EXPECT_EQ(layerOf(layers, 0, p), 2);
    EXPECT_EQ(layerOf({layer("water", {9})}, 0, LayerPoint{}), kNoLayer);
}

TEST(LayerRules, ValidationNamesTheField) {
    LayerFocus focus;
    EXPECT_EQ(validate({}, focus), "");
    EXPECT_NE(validate({layer("", {2})}, focus).find("layers[0].name"), std::string::npos);
    EXPECT_NE(validate({layer("a", {2}), layer("a", {6})}, focus).find("layers[1].name"),
              std::string::npos);
    std::vector<LayerSettings> many(kMaxLayers + 1, layer("x", {}));
    for (std::size_t i = 0; i < many.size(); ++i) many[i].name = "l" + std::to_string(i);
    EXPECT_NE(validate(many, focus).find("at most 16"), std::string::npos);
    LayerSettings bad = layer("a", {});
    bad.select.elevation = std::array<double, 2>{3.0, 1.0};
    EXPECT_NE(validate({bad}, focus).find("ranges"), std::string::npos);
    focus.technique = FocusTechnique::Mask;
    EXPECT_NE(validate({}, focus).find("needs layers"), std::string::npos);
    focus.blend = 2.0;
    EXPECT_NE(validate({layer("a", {})}, focus).find("focus.blend"), std::string::npos);
    RenderSettings compute;
    compute.method = RenderMethod::Compute;
    compute.layers = {layer("a", {})};
    EXPECT_NE(validate(compute).find("point pipeline"), std::string::npos);
    EXPECT_EQ(StereoRenderer::resolveMethod([] {
                  RenderSettings s;
                  s.method = RenderMethod::Auto;
                  s.layers = {layer("a", {})};
                  return s;
              }()),
              RenderMethod::Points);
}

bool same(const Image& a, const Image& b, int x, int y) {
    for (int c = 0; c < 3; ++c)
        if (a.at(x, y, c) != b.at(x, y, c)) return false;
    return true;
}

std::size_t differing(const Image& a, const Image& b) {
    std::size_t n = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) n += !same(a, b, x, y);
    return n;
}

bool isColor(const Image& image, int x, int y, std::array<int, 3> rgb) {
    return image.at(x, y, 0) == rgb[0] && image.at(x, y, 1) == rgb[1] &&
           image.at(x, y, 2) == rgb[2];
}

class Layers : public GlTest {
  protected:
    /** The left eye of one frame of points under settings. */
    Image frameOf(const RenderSettings& settings, const cloud::PointChunk& points,
                  const View& view) {
        auto r = StereoRenderer::create(settings);
        EXPECT_TRUE(r.ok()) << r.error().message();
        if (!r) return {};
        (*r)->addCloud(points, 0, 0);
        (*r)->render(std::span(&view, 1));
        return (*r)->readColor(0);
    }
};

/** The chunk's points of the classes in keep, in their order. */
cloud::PointChunk onlyClasses(const cloud::PointChunk& all, const std::set<int>& keep) {
    cloud::PointChunk out;
    out.reset(all.attributes);
    for (std::size_t i = 0; i < all.size(); ++i)
        if (keep.count(all.classification[i])) out.appendFrom(all, i);
    return out;
}

/** A 64 x 48 view and, on every fourth pixel, a point 10 m away of class 2 or 6 by turns, and a
 *  class 6 point 5 m away in front of every third of them: hiding the near ones reveals the far
 *  ones. Colours by class. */
cloud::PointChunk craftedClasses(const View& view) {
    cloud::PointChunk c;
    c.reset(cloud::kClassification);
    int i = 0;
    for (int y = 2; y < view.height; y += 4)
        for (int x = 2; x < view.width; x += 4, ++i) {
            const glm::dvec2 pixel(x + 0.5, y + 0.5);
            c.position.push_back(unprojectPixel(view, pixel, 10.0));
            c.classification.push_back(i % 2 ? 6 : 2);
            if (i % 3 == 0) {
                c.position.push_back(unprojectPixel(view, pixel, 5.0));
                c.classification.push_back(6);
            }
        }
    return c;
}

RenderSettings classColors() {
    RenderSettings s;
    s.color.mode = ColorMode::Classification;
    s.pointSize.px = 3.0f;
    return s;
}

TEST_F(Layers, HidingALayerRemovesExactlyItsPointsFromAPlainCloud) {
    const View view = makeView(64, 48);
    const cloud::PointChunk points = craftedClasses(view);
    RenderSettings plain = classColors();
    RenderSettings layered = plain;
    layered.layers = {layer("ground", {2}), layer("buildings", {6})};
    const Image all = frameOf(plain, points, view);
    // Layers without a style draw what the scene's settings draw.
    EXPECT_EQ(differing(frameOf(layered, points, view), all), 0u);
    layered.layers[1].visible = false;
    const Image hidden = frameOf(layered, points, view);
    EXPECT_EQ(differing(hidden, frameOf(plain, onlyClasses(points, {2}), view)), 0u);
    EXPECT_GT(differing(hidden, all), 100u);
    layered.layers[1].visible = true;
    layered.layers[0].visible = false;
    EXPECT_EQ(
        differing(frameOf(layered, points, view), frameOf(plain, onlyClasses(points, {6}), view)),
        0u);
}

TEST_F(Layers, SetLayerHidesAndShowsWithoutAnUpload) {
    const View view = makeView(64, 48);
    const cloud::PointChunk points = craftedClasses(view);
    RenderSettings layered = classColors();
    layered.layers = {layer("ground", {2}), layer("buildings", {6})};
    auto r = StereoRenderer::create(layered);
    ASSERT_TRUE(r.ok()) << r.error().message();
    (*r)->addCloud(points, 0, 0);
    (*r)->setLayer(1, false, LayerPriority::Neutral);
    (*r)->render(std::span(&view, 1));
    EXPECT_EQ(differing((*r)->readColor(0), frameOf(classColors(), onlyClasses(points, {2}), view)),
              0u);
    (*r)->setLayer(1, true, LayerPriority::Neutral);
    (*r)->render(std::span(&view, 1));
    EXPECT_EQ(differing((*r)->readColor(0), frameOf(classColors(), points, view)), 0u);
    EXPECT_EQ((*r)->passNames(), (std::vector<std::string>{"clear", "points"}));
}

TEST_F(Layers, AStyledLayerDrawsInItsOwnColourSizeAndPrimitive) {
    const View view = makeView(64, 48);
    const cloud::PointChunk points = craftedClasses(view);
    RenderSettings layered = classColors();
    layered.layers = {layer("ground", {2})};
    layered.layers[0].color = constant({1.0f, 1.0f, 0.0f});
    PointSize one;
    one.px = 1.0f;
    layered.layers[0].pointSize = one;
    layered.layers[0].primitive = Primitive::Round;
    const Image styled = frameOf(layered, points, view);
    // The styled ground points: one yellow pixel each; the buildings as the scene draws them.
    RenderSettings groundOnly;
    groundOnly.color = constant({1.0f, 1.0f, 0.0f});
    groundOnly.pointSize = one;
    const Image ground = frameOf(groundOnly, onlyClasses(points, {2}), view);
    const Image buildings = frameOf(classColors(), onlyClasses(points, {6}), view);
    std::size_t yellow = 0;
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            const bool isGround = isColor(ground, x, y, {255, 255, 0});
            const bool isBuilding = !isColor(buildings, x, y, {0, 0, 0});
            if (isBuilding)
                EXPECT_TRUE(same(styled, buildings, x, y)) << x << "," << y;
            else if (isGround)
                EXPECT_TRUE(isColor(styled, x, y, {255, 255, 0})) << x << "," << y;
            else
                EXPECT_TRUE(isColor(styled, x, y, {0, 0, 0})) << x << "," << y;
            yellow += isColor(styled, x, y, {255, 255, 0});
        }
    EXPECT_GT(yellow, 50u);
}

// A layer's primitive and size draw as the scene's own would: every point in one layer styled
// round, paraboloid or attenuated gives the frame of a scene with those settings, pixel for pixel.
TEST_F(Layers, ALayersPrimitiveAndSizeDrawAsTheScenesWould) {
    const View view = makeView(64, 48);
    // Points 16 px apart, 10 m away: their sprites do not overlap, so their corners show.
    cloud::PointChunk points;
    points.reset(cloud::kClassification);
    for (int y = 8; y < view.height; y += 16)
        for (int x = 8; x < view.width; x += 16) {
            points.position.push_back(unprojectPixel(view, {x + 0.5, y + 0.5}, 10.0));
            points.classification.push_back(x % 32 ? 2 : 6);
        }
    PointSize big;
    big.px = 7.0f;
    PointSize attenuated;
    attenuated.mode = SizeMode::Attenuated;
    attenuated.sizeM = 3.0;  // 7 px at 10 m in this view
    for (const Primitive primitive : {Primitive::Round, Primitive::Paraboloid})
        for (const PointSize& size : {big, attenuated}) {
            RenderSettings plain = classColors();
            plain.primitive = primitive;
            plain.pointSize = size;
            RenderSettings layered = classColors();
            layered.layers = {layer("all", {})};
            layered.layers[0].primitive = primitive;
            layered.layers[0].pointSize = size;
            const Image expected = frameOf(plain, points, view);
            EXPECT_EQ(differing(frameOf(layered, points, view), expected), 0u)
                << nameOf(primitive) << " " << nameOf(size.mode);
            // Not the square frame: the primitive took effect.
            RenderSettings square = plain;
            square.primitive = Primitive::Square;
            EXPECT_GT(differing(frameOf(square, points, view), expected), 20u)
                << nameOf(primitive) << " " << nameOf(size.mode);
        }
}

TEST_F(Layers, HidingAClassOfARealScanRemovesExactlyItsPoints) {
    auto points = cloud::readAll(pcvr::test::sharedData("las/mvk-thin.las"), 100000);
    ASSERT_TRUE(points.ok()) << points.error().message();
    ASSERT_TRUE(points->has(cloud::kClassification));
    Box3d box;
    for (const glm::dvec3& p : points->position) box.extend(p);
    const glm::dvec3 centre = box.center();
    const View view =
        makeView(96, 72, Pose{{centre.x, centre.y, box.max.z + 1500.0}, {1, 0, 0, 0}});
    RenderSettings plain = classColors();
    plain.pointSize.px = 2.0f;
    RenderSettings layered = plain;
    layered.layers = {layer("vegetation", {4, 5}), layer("ground", {2})};
    layered.layers[0].visible = false;
    const Image hidden = frameOf(layered, *points, view);
    EXPECT_EQ(differing(hidden, frameOf(plain, onlyClasses(*points, {1, 2, 9, 12}), view)), 0u);
    EXPECT_GT(differing(hidden, frameOf(plain, *points, view)), 200u);
}

/** mvk-thin.las as a store of 1024-point nodes, once per test binary. */
const std::filesystem::path& mvkStore() {
    static const std::filesystem::path store = [] {
        const auto path = pcvr::test::scratchDir("layers") / "mvk.pcvr";
        const std::filesystem::path inputs[1] = {pcvr::test::sharedData("las/mvk-thin.las")};
        cloud::BuildOptions options;
        options.nodePoints = 1024;
        auto built = cloud::buildStore(inputs, path, options);
        EXPECT_TRUE(built.ok()) << built.error().message();
        return path;
    }();
    return store;
}

TEST_F(Layers, HidingALayerOfAStoreRemovesItsPointsAndNothingElse) {
    auto opened = cloud::Store::open(mvkStore());
    ASSERT_TRUE(opened.ok()) << opened.error().message();
    const Box3d box = (*opened)->header().bounds;
    const glm::dvec3 centre = box.center();
    const View view =
        makeView(96, 72, Pose{{centre.x, centre.y, box.max.z + 1500.0}, {1, 0, 0, 0}});
    // Vegetation in its own colour, so that the frames show where its points were drawn.
    std::vector<LayerSettings> layers = {layer("vegetation", {4, 5})};
    layers[0].color = constant({1.0f, 0.0f, 1.0f});
    const auto frame = [&](bool visible) {
        RenderSettings s = classColors();
        s.pointSize.px = 2.0f;
        s.layers = layers;
        s.layers[0].visible = visible;
        auto r = StereoRenderer::create(s);
        EXPECT_TRUE(r.ok()) << r.error().message();
        std::vector<std::unique_ptr<cloud::LodSource>> stores;
        auto store = cloud::Store::open(mvkStore());
        EXPECT_TRUE(store.ok());
        stores.push_back(std::move(store).value());
        StoreCloudsSettings settings;
        settings.budgetPoints = 1'000'000;  // every point
        settings.color = s.color;
        settings.layers = s.layers;
        settings.sceneClouds = {0};
        auto clouds = StoreClouds::create(std::move(stores), settings);
        EXPECT_TRUE(clouds.ok()) << clouds.error().message();
        EXPECT_TRUE((*clouds)->render(**r, std::span(&view, 1)).ok());
        return (*r)->readColor(0);
    };
    const Image shown = frame(true);
    const Image hidden = frame(false);
    std::size_t magenta = 0;
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            EXPECT_FALSE(isColor(hidden, x, y, {255, 0, 255})) << x << "," << y;
            if (isColor(shown, x, y, {255, 0, 255}))
                ++magenta;
            else
                EXPECT_TRUE(same(shown, hidden, x, y)) << x << "," << y;
        }
    EXPECT_GT(magenta, 100u);
}

/** A 64 x 48 view: a context wall (class 6, red) 5 m away over the middle third, focus points
 *  (class 2, green) 10 m away on every other pixel of the whole width, and neutral points (class
 *  1, blue) 8 m away in the top rows. */
/** Appends a point of class cls depthM away on pixel (x, y) of view (rows from the top). */
void addOnPixel(cloud::PointChunk& c, const View& view, int x, int y, double depthM,
                std::uint8_t cls) {
    c.position.push_back(unprojectPixel(view, {x + 0.5, y + 0.5}, depthM));
    c.classification.push_back(cls);
}

cloud::PointChunk craftedWall(const View& view) {
    cloud::PointChunk c;
    c.reset(cloud::kClassification);
    const auto add = [&](int x, int y, double depth, std::uint8_t cls) {
        addOnPixel(c, view, x, y, depth, cls);
    };
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            if (x >= view.width / 3 && x < 2 * view.width / 3 && y >= 8) add(x, y, 5.0, 6);
            if ((x + y) % 2 == 0 && y >= 8) add(x, y, 10.0, 2);
            if (y < 8 && x % 3 == 0) add(x, y, 8.0, 1);
        }
    return c;
}

RenderSettings wallSettings(FocusTechnique technique) {
    RenderSettings s;
    s.pointSize.px = 1.0f;
    s.layers = {layer("wall", {6}, LayerPriority::Context),
                layer("terrain", {2}, LayerPriority::Focus)};
    s.layers[0].color = constant({1.0f, 0.0f, 0.0f});
    s.layers[1].color = constant({0.0f, 1.0f, 0.0f});
    s.color = constant({0.0f, 0.0f, 1.0f});
    s.focus.technique = technique;
    s.focus.blend = 0.25;
    return s;
}

/** The focus techniques with and without MSAA (the parameter: samples, 0 off): on these
 *  scenes every point is a 1 px square on a pixel's centre, so it covers all of that pixel's
 *  samples and nothing else, and the MSAA frame is pixel for pixel the single-sampled one. */
class LayersMsaa : public Layers, public ::testing::WithParamInterface<int> {
  protected:
    RenderSettings wall(FocusTechnique technique) const {
        RenderSettings s = wallSettings(technique);
        s.msaa = GetParam();
        return s;
    }
    /** names, and "resolve" last with MSAA. */
    std::vector<std::string> passes(std::vector<std::string> names) const {
        if (GetParam() > 0) names.emplace_back("resolve");
        return names;
    }
};

TEST_P(LayersMsaa, MaskShowsTheFocusBehindTheContextWallAndLeavesEveryOtherPixel) {
    const View view = makeView(64, 48);
    const cloud::PointChunk points = craftedWall(view);
    const Image plain = frameOf(wall(FocusTechnique::None), points, view);
    const Image masked = frameOf(wall(FocusTechnique::Mask), points, view);
    std::size_t revealed = 0;
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            const bool wall = x >= view.width / 3 && x < 2 * view.width / 3 && y >= 8;
            const bool focusBehind = wall && (x + y) % 2 == 0;
            if (focusBehind) {
                EXPECT_TRUE(isColor(plain, x, y, {255, 0, 0}));
                EXPECT_TRUE(isColor(masked, x, y, {0, 255, 0})) << x << "," << y;
                ++revealed;
            } else {
                EXPECT_TRUE(same(masked, plain, x, y)) << x << "," << y;
            }
        }
    EXPECT_GT(revealed, 300u);
    auto r = StereoRenderer::create(wall(FocusTechnique::Mask));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ((*r)->passNames(), passes({"clear", "mask", "points"}));
}

TEST_P(LayersMsaa, MaskTestsEachSampleAgainstTheSameSampleOfTheFocus) {
    // Focus points a quarter pixel right of the pixels' centres, on every other pixel, cover
    // some samples of two pixels each: masking the wall in front of them must leave exactly the
    // frame in which the wall stands behind them (each sample shows the focus where it has one,
    // the wall elsewhere), also where a pixel holds both.
    const View view = makeView(64, 48);
    const auto scene = [&](double wallM) {
        cloud::PointChunk c;
        c.reset(cloud::kClassification);
        for (int y = 8; y < 40; ++y)
            for (int x = 16; x < 48; ++x) {
                addOnPixel(c, view, x, y, wallM, 6);
                if ((x + y) % 2 == 0) {
                    c.position.push_back(unprojectPixel(view, {x + 0.75, y + 0.5}, 10.0));
                    c.classification.push_back(2);
                }
            }
        return c;
    };
    const Image masked = frameOf(wall(FocusTechnique::Mask), scene(5.0), view);
    const Image behind = frameOf(wall(FocusTechnique::None), scene(15.0), view);
    EXPECT_EQ(differing(masked, behind), 0u);
    std::size_t mixed = 0;
    for (int y = 8; y < 40; ++y)
        for (int x = 16; x < 48; ++x)
            mixed += !isColor(masked, x, y, {255, 0, 0}) && !isColor(masked, x, y, {0, 255, 0});
    // With MSAA most pixels of the area hold focus and wall samples both.
    if (GetParam() > 0) EXPECT_GT(mixed, 500u);
}

TEST_P(LayersMsaa, BlendMixesTheContextOverTheFocusWhereItOccludesIt) {
    const View view = makeView(64, 48);
    const cloud::PointChunk points = craftedWall(view);
    const Image plain = frameOf(wall(FocusTechnique::None), points, view);
    const Image blended = frameOf(wall(FocusTechnique::Blend), points, view);
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            const bool wall = x >= view.width / 3 && x < 2 * view.width / 3 && y >= 8;
            if (wall && (x + y) % 2 == 0) {
                // 0.25 red over green: (64, 191, 0), within the rounding of RGBA8.
                EXPECT_NEAR(blended.at(x, y, 0), 64, 1) << x << "," << y;
                EXPECT_NEAR(blended.at(x, y, 1), 191, 1) << x << "," << y;
                EXPECT_EQ(blended.at(x, y, 2), 0);
            } else {
                EXPECT_TRUE(same(blended, plain, x, y)) << x << "," << y;
            }
        }
    auto r = StereoRenderer::create(wall(FocusTechnique::Blend));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ((*r)->passNames(), passes({"clear", "blend", "points"}));
}

TEST_P(LayersMsaa, HaloCutsADiscOfTheContextAroundEachFocusPoint) {
    // The wall of craftedWall in front of one focus point: a disc of 4 px about it is cut out
    // of the wall, every other pixel is the plain frame's.
    const View view = makeView(64, 48);
    cloud::PointChunk points;
    points.reset(cloud::kClassification);
    for (int y = 8; y < view.height; ++y)
        for (int x = view.width / 3; x < 2 * view.width / 3; ++x) {
            points.position.push_back(unprojectPixel(view, {x + 0.5, y + 0.5}, 5.0));
            points.classification.push_back(6);
        }
    const int fx = 32, fy = 28;
    points.position.push_back(unprojectPixel(view, {fx + 0.5, fy + 0.5}, 10.0));
    points.classification.push_back(2);
    const Image plain = frameOf(wall(FocusTechnique::None), points, view);
    RenderSettings halo = wall(FocusTechnique::Halo);
    halo.focus.haloPx = 4;
    const Image cut = frameOf(halo, points, view);
    std::size_t inside = 0;
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            // Image rows count from the top, GL's from the bottom.
            const int dx = x - fx, dy = (view.height - 1 - y) - (view.height - 1 - fy);
            if (dx * dx + dy * dy <= 16) {
                ++inside;
                if (dx == 0 && dy == 0)
                    EXPECT_TRUE(isColor(cut, x, y, {0, 255, 0})) << "the focus point";
                else
                    EXPECT_TRUE(isColor(cut, x, y, {0, 0, 0})) << x << "," << y;
                EXPECT_TRUE(isColor(plain, x, y, {255, 0, 0})) << x << "," << y;
            } else {
                EXPECT_TRUE(same(cut, plain, x, y)) << x << "," << y;
            }
        }
    EXPECT_EQ(inside, 49u);  // the pixels within 4 px of one
    auto r = StereoRenderer::create(halo);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ((*r)->passNames(), passes({"clear", "halo", "points"}));
    halo.focus.haloPx = 0;
    EXPECT_NE(validate(halo).find("focus.halo_px"), std::string::npos);
}

TEST_P(LayersMsaa, MaskWorksInBothEyesOfSinglePassStereo) {
    const View view = makeView(64, 48);
    const cloud::PointChunk points = craftedWall(view);
    const auto frames = [&](FocusTechnique t) {
        RenderSettings s = wall(t);
        s.stereo = StereoMode::SinglePass;
        auto r = StereoRenderer::create(s);
        EXPECT_TRUE(r.ok());
        (*r)->addCloud(points, 0, 0);
        const std::array<View, 2> views = {view, view};
        (*r)->render(views);
        return std::array<Image, 2>{(*r)->readColor(0), (*r)->readColor(1)};
    };
    const auto twoPass = frameOf(wall(FocusTechnique::Mask), points, view);
    const auto single = frames(FocusTechnique::Mask);
    EXPECT_EQ(differing(single[0], twoPass), 0u);
    EXPECT_EQ(differing(single[1], twoPass), 0u);
}

/** A 64 x 48 view: focus points (class 2, green) 10 m away on every pixel of x 16..47, y
 *  12..39, and a context wall (class 6, red) 5 m away on every pixel of x 24..39 on every row:
 *  the wall occludes the focus over x 24..39, y 12..39. */
cloud::PointChunk craftedOcclusion(const View& view) {
    cloud::PointChunk c;
    c.reset(cloud::kClassification);
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            if (x >= 16 && x < 48 && y >= 12 && y < 40) addOnPixel(c, view, x, y, 10.0, 2);
            if (x >= 24 && x < 40) addOnPixel(c, view, x, y, 5.0, 6);
        }
    return c;
}

RenderSettings blueprintSettings(int msaa) {
    RenderSettings s = wallSettings(FocusTechnique::Blueprint);
    s.msaa = msaa;
    s.focus.blueprintPx = 2;
    s.focus.blueprintColor = {1.0f, 1.0f, 0.0f};
    return s;
}

TEST_P(LayersMsaa, BlueprintOutlinesTheWallsFootprintOverTheFocusAndShowsTheFocusInside) {
    const View view = makeView(64, 48);
    const cloud::PointChunk points = craftedOcclusion(view);
    const Image plain = frameOf(wall(FocusTechnique::None), points, view);
    const Image drawn = frameOf(blueprintSettings(GetParam()), points, view);
    std::size_t outline = 0;
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            const bool area = x >= 24 && x < 40 && y >= 12 && y < 40;
            // Within 2 px of a pixel outside the area: for a rectangle, its two outer rows and
            // columns on each side.
            const bool border = area && (x < 26 || x >= 38 || y < 14 || y >= 38);
            if (border) {
                ++outline;
                EXPECT_TRUE(isColor(drawn, x, y, {255, 255, 0})) << "outline at " << x << "," << y;
            } else if (area) {
                EXPECT_TRUE(isColor(drawn, x, y, {0, 255, 0})) << "inside at " << x << "," << y;
            } else {
                EXPECT_TRUE(same(drawn, plain, x, y)) << "outside at " << x << "," << y;
            }
            if (area) EXPECT_TRUE(isColor(plain, x, y, {255, 0, 0})) << x << "," << y;
        }
    EXPECT_EQ(outline, 16u * 28u - 12u * 24u);
    auto r = StereoRenderer::create(blueprintSettings(GetParam()));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ((*r)->passNames(), passes({"clear", "blueprint", "points", "blueprint_outline"}));
    RenderSettings wide = blueprintSettings(GetParam());
    wide.focus.blueprintPx = 17;
    EXPECT_NE(validate(wide).find("focus.blueprint_px"), std::string::npos);
}

TEST_P(LayersMsaa, BlueprintWorksInBothEyesOfSinglePassStereo) {
    const View view = makeView(64, 48);
    const cloud::PointChunk points = craftedOcclusion(view);
    RenderSettings s = blueprintSettings(GetParam());
    s.stereo = StereoMode::SinglePass;
    auto r = StereoRenderer::create(s);
    ASSERT_TRUE(r.ok());
    (*r)->addCloud(points, 0, 0);
    const std::array<View, 2> views = {view, view};
    (*r)->render(views);
    const Image twoPass = frameOf(blueprintSettings(GetParam()), points, view);
    EXPECT_EQ(differing((*r)->readColor(0), twoPass), 0u);
    EXPECT_EQ(differing((*r)->readColor(1), twoPass), 0u);
}

INSTANTIATE_TEST_SUITE_P(Samples, LayersMsaa, ::testing::Values(0, 4),
                         [](const ::testing::TestParamInfo<int>& info) {
                             return "msaa" + std::to_string(info.param);
                         });

}  // namespace
}  // namespace pcvr::render::test
