// See-through lenses (render/Lens.h, StereoRenderer::setLens, docs/layers.md "Lens"): on a
// crafted scene, a context wall in front of focus points, the lens shows the focus through the
// wall where the wall lies inside it, in each eye's own footprint, and leaves every pixel
// outside that footprint as the plain frame.

#include "render/Lens.h"
#include "render/StereoRenderer.h"
#include "tests/render/GlTest.h"

#include <array>
#include <string>

namespace pcvr::render::test {
namespace {

constexpr double kWallM = 5.0;
constexpr double kFocusM = 10.0;

LayerSettings layer(std::string name, std::uint8_t cls, LayerPriority priority, glm::vec3 rgb) {
    LayerSettings l;
    l.name = std::move(name);
    l.select.classes = {cls};
    l.priority = priority;
    ColorSettings c;
    c.mode = ColorMode::Constant;
    c.constant = rgb;
    l.color = c;
    return l;
}

RenderSettings wallSettings() {
    RenderSettings s;
    s.pointSize.px = 1.0f;
    s.layers = {layer("wall", 6, LayerPriority::Context, {1.0f, 0.0f, 0.0f}),
                layer("terrain", 2, LayerPriority::Focus, {0.0f, 1.0f, 0.0f})};
    return s;
}

/** A wall (class 6) on the plane z = -kWallM on every pixel of view, eight pixels beyond each
 *  side, and focus points (class 2) on z = -kFocusM on every other pixel: eyes on the x axis
 *  looking down -z see both planes at those view-axis distances. */
cloud::PointChunk craftedWall(const View& view) {
    cloud::PointChunk c;
    c.reset(cloud::kClassification);
    for (int y = 0; y < view.height; ++y)
        for (int x = -8; x < view.width + 8; ++x) {
            c.position.push_back(unprojectPixel(view, {x + 0.5, y + 0.5}, kWallM));
            c.classification.push_back(6);
            if ((x + y) % 2 == 0) {
                c.position.push_back(unprojectPixel(view, {x + 0.5, y + 0.5}, kFocusM));
                c.classification.push_back(2);
            }
        }
    return c;
}

bool same(const Image& a, const Image& b, int x, int y) {
    for (int c = 0; c < 3; ++c)
        if (a.at(x, y, c) != b.at(x, y, c)) return false;
    return true;
}

/** Whether the wall at pixel (x, y) of an image (rows from the top) lies within lens. */
bool wallInside(const Lens& lens, const View& view, int x, int y) {
    const std::optional<glm::dvec2> range =
        lensDepthRange(lens, view, {x + 0.5, view.height - 1 - y + 0.5});
    const double depth = view.nearM / kWallM;
    return range && depth <= range->x && depth >= range->y;
}

Lens scaled(Lens lens, double factor) {
    lens.radiusM *= factor;
    return lens;
}

/** Checks one eye pixel by pixel: where the wall surely lies inside the lens (inside it even
 *  3% smaller) the pixel is that of the frame without the wall (the focus shows through, or
 *  the background); where it surely lies outside (outside it 3% larger) the plain frame's.
 *  The pixels inside. */
int checkEye(const Image& plain, const Image& noWall, const Image& lensed, const View& view,
             const Lens& lens) {
    int inside = 0;
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            if (wallInside(scaled(lens, 0.97), view, x, y)) {
                ++inside;
                EXPECT_TRUE(same(lensed, noWall, x, y)) << "inside at " << x << "," << y;
            } else if (!wallInside(scaled(lens, 1.03), view, x, y)) {
                EXPECT_TRUE(same(lensed, plain, x, y)) << "outside at " << x << "," << y;
            }
        }
    return inside;
}

TEST(LensContains, IsLensDepthRangesTestAtThePointsPixel) {
    // Points on a grid in front of an eye turned off the axes: inside the lens by lensContains
    // exactly where their depth lies within lensDepthRange at the pixel they fall on (but for
    // points on the boundary, where the two sums may round apart).
    Pose pose;
    pose.position = {3.0, -2.0, 1.5};
    pose.orientation = glm::angleAxis(0.4, glm::dvec3(0.0, 1.0, 0.0)) *
                       glm::angleAxis(-0.2, glm::dvec3(1.0, 0.0, 0.0));
    const View view = makeView(64, 48, pose);
    Lens sphere;
    sphere.centre = pose.position + pose.orientation * glm::dvec3(0.3, -0.2, -4.0);
    sphere.radiusM = 1.2;
    Lens box = sphere;
    box.shape = LensShape::Box;
    box.radiusM = 0.9;
    box.orientation = glm::angleAxis(0.7, glm::normalize(glm::dvec3(1.0, 2.0, 0.5)));
    Lens cone = sphere;
    cone.shape = LensShape::Cone;
    cone.centre = pose.position + pose.orientation * glm::dvec3(0.1, 0.0, -0.5);
    cone.radiusM = 0.08;
    const glm::dquat toEye = glm::conjugate(pose.orientation);
    for (const Lens& lens : {sphere, box, cone}) {
        SCOPED_TRACE(std::string(nameOf(lens.shape)));
        int inside = 0, outside = 0;
        for (int i = -12; i <= 12; ++i)
            for (int j = -9; j <= 9; ++j)
                for (int k = 1; k <= 16; ++k) {
                    const double depth = 0.5 * k;
                    const glm::dvec3 q(0.045 * i * depth, 0.045 * j * depth, -depth);
                    const glm::dvec3 p = pose.position + pose.orientation * q;
                    const glm::dvec3 e = toEye * (p - pose.position);
                    const FovTangents& f = view.fov;
                    const glm::dvec2 pixel((e.x / -e.z - f.left) / (f.right - f.left) * view.width,
                                           (e.y / -e.z - f.down) / (f.up - f.down) * view.height);
                    const std::optional<glm::dvec2> range = lensDepthRange(lens, view, pixel);
                    const double d = view.nearM / -e.z;
                    const bool byRange = range && d <= range->x && d >= range->y;
                    const bool contained = lensContains(lens, pose.position, p);
                    if (contained != byRange) {
                        EXPECT_NE(lensContains(scaled(lens, 0.999), pose.position, p),
                                  lensContains(scaled(lens, 1.001), pose.position, p))
                            << "off the boundary at " << i << "," << j << "," << k;
                    }
                    (contained ? inside : outside) += 1;
                }
        EXPECT_GT(inside, 30);
        EXPECT_GT(outside, 1000);
    }
    // Only the cone depends on the eye.
    const glm::dvec3 elsewhere = pose.position + glm::dvec3(0.0, 0.0, 3.0);
    EXPECT_TRUE(lensContains(sphere, elsewhere, sphere.centre));
    EXPECT_TRUE(lensContains(cone, pose.position, cone.centre + (cone.centre - pose.position)));
    EXPECT_FALSE(lensContains(cone, elsewhere, cone.centre + (cone.centre - pose.position)));
}

class LensTest : public GlTest {
  protected:
    /** Both eyes of one frame of points under settings with lens (nullopt: none). */
    std::array<Image, 2> frames(RenderSettings settings, const cloud::PointChunk& points,
                                const std::array<View, 2>& views,
                                std::optional<Lens> lens = std::nullopt) {
        auto r = StereoRenderer::create(settings);
        EXPECT_TRUE(r.ok()) << r.error().message();
        if (!r) return {};
        (*r)->addCloud(points, 0, 0);
        if (lens) {
            const Status set = (*r)->setLens(*lens);
            EXPECT_TRUE(set.ok()) << set.error().message();
        }
        (*r)->render(views);
        return {(*r)->readColor(0), (*r)->readColor(1)};
    }
};

/** Eyes 0.625 m apart: at the wall the eyes' pixels lie 4 px apart, at the focus 2 px, so
 *  the same points fall on whole pixels of both. */
std::array<View, 2> eyes() {
    Pose left, right;
    left.position = {-0.3125, 0.0, 0.0};
    right.position = {0.3125, 0.0, 0.0};
    return {makeView(64, 48, left), makeView(64, 48, right)};
}

/** The lens with and without MSAA (the parameter: samples, 0 off). The lens is tested per
 *  pixel (its range at the pixel's centre, a smooth volume); every point here is a 1 px square
 *  on a pixel's centre, covering all of its samples, so the checks are the single-sampled ones. */
class LensMsaa : public LensTest, public ::testing::WithParamInterface<int> {
  protected:
    RenderSettings wall() const {
        RenderSettings s = wallSettings();
        s.msaa = GetParam();
        return s;
    }
};

TEST_P(LensMsaa, EachShapeShowsTheFocusInsideAndLeavesEveryPixelOutside) {
    const std::array<View, 2> views = eyes();
    const cloud::PointChunk points = craftedWall(views[0]);
    RenderSettings hidden = wall();
    hidden.layers[0].visible = false;
    const auto plain = frames(wall(), points, views);
    const auto noWall = frames(hidden, points, views);
    ASSERT_NE(plain[0].pixels, noWall[0].pixels);
    Lens sphere;
    sphere.centre = {0.0, 0.0, -kWallM};
    sphere.radiusM = 1.5;
    Lens box = sphere;
    box.shape = LensShape::Box;
    box.radiusM = 1.0;
    box.orientation = glm::angleAxis(0.6, glm::dvec3(0.0, 0.0, 1.0)) *
                      glm::angleAxis(0.3, glm::dvec3(1.0, 0.0, 0.0));
    Lens cone = sphere;
    cone.shape = LensShape::Cone;
    cone.centre = {0.0, 0.0, -2.0};
    cone.radiusM = 0.4;
    for (const Lens& lens : {sphere, box, cone}) {
        SCOPED_TRACE(std::string(nameOf(lens.shape)));
        const auto lensed = frames(wall(), points, views, lens);
        for (int e = 0; e < 2; ++e) {
            const int inside = checkEye(plain[e], noWall[e], lensed[e], views[e], lens);
            EXPECT_GT(inside, 60) << "eye " << e;
        }
    }
    // The cone is each eye's own: from the right eye its footprint lies 5 px further left.
    int leftOnly = 0;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x)
            leftOnly += wallInside(cone, views[0], x, y) != wallInside(cone, views[1], x, y);
    EXPECT_GT(leftOnly, 50);
}

TEST_P(LensMsaa, SinglePassStereoMasksEachEyesOwnCone) {
    const std::array<View, 2> views = eyes();
    const cloud::PointChunk points = craftedWall(views[0]);
    RenderSettings single = wall();
    single.stereo = StereoMode::SinglePass;
    RenderSettings hidden = single;
    hidden.layers[0].visible = false;
    Lens cone;
    cone.shape = LensShape::Cone;
    cone.centre = {0.0, 0.0, -2.0};
    cone.radiusM = 0.4;
    const auto plain = frames(single, points, views);
    const auto noWall = frames(hidden, points, views);
    const auto lensed = frames(single, points, views, cone);
    for (int e = 0; e < 2; ++e)
        EXPECT_GT(checkEye(plain[e], noWall[e], lensed[e], views[e], cone), 60) << "eye " << e;
}

TEST_F(LensTest, ALargerLensMovesTheBoundaryOutward) {
    const std::array<View, 2> views = eyes();
    const cloud::PointChunk points = craftedWall(views[0]);
    Lens small;
    small.centre = {0.0, 0.0, -kWallM};
    small.radiusM = 1.0;
    const Lens large = scaled(small, 1.5);
    const auto plain = frames(wallSettings(), points, views);
    const auto a = frames(wallSettings(), points, views, small);
    const auto b = frames(wallSettings(), points, views, large);
    // The ring between the two footprints: plain under the small lens, see-through under the
    // large one (a wall pixel with nothing behind it turns from red to black there).
    int ring = 0;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x)
            if (!wallInside(scaled(small, 1.03), views[0], x, y) &&
                wallInside(scaled(large, 0.97), views[0], x, y)) {
                ++ring;
                EXPECT_TRUE(same(a[0], plain[0], x, y)) << x << "," << y;
                EXPECT_FALSE(same(b[0], plain[0], x, y) && (x + y) % 2 == 1) << x << "," << y;
            }
    EXPECT_GT(ring, 60);
}

TEST_F(LensTest, NoLensNoPassAndRemovingItGivesThePlainFrameBack) {
    const std::array<View, 2> views = eyes();
    const cloud::PointChunk points = craftedWall(views[0]);
    auto r = StereoRenderer::create(wallSettings());
    ASSERT_TRUE(r.ok());
    EXPECT_EQ((*r)->passNames(), (std::vector<std::string>{"clear", "points"}));
    (*r)->addCloud(points, 0, 0);
    (*r)->render(views);
    const Image plain = (*r)->readColor(0);
    const std::size_t plainBytes = (*r)->targetBytes();
    Lens lens;
    lens.centre = {0.0, 0.0, -kWallM};
    ASSERT_TRUE((*r)->setLens(lens).ok());
    EXPECT_EQ((*r)->passNames(), (std::vector<std::string>{"clear", "lens", "points"}));
    const FrameTimes times = (*r)->render(views);
    EXPECT_NE((*r)->readColor(0).pixels, plain.pixels);
    EXPECT_EQ((*r)->targetBytes(), plainBytes + 2 * 8 * 64 * 48);  // an RG32F target per eye
    (void)times;
    // Untracked this frame: the pass stays and masks nothing.
    ASSERT_TRUE((*r)->setLens(std::nullopt).ok());
    (*r)->render(views);
    EXPECT_EQ((*r)->readColor(0).pixels, plain.pixels);
    EXPECT_EQ((*r)->passNames(), (std::vector<std::string>{"clear", "lens", "points"}));
    ASSERT_TRUE((*r)->removeLens().ok());
    EXPECT_EQ((*r)->passNames(), (std::vector<std::string>{"clear", "points"}));
    (*r)->render(views);
    EXPECT_EQ((*r)->readColor(0).pixels, plain.pixels);
    EXPECT_EQ((*r)->targetBytes(), plainBytes);
    lens.radiusM = 0.0;
    EXPECT_FALSE((*r)->setLens(lens).ok());
    EXPECT_EQ((*r)->passNames(), (std::vector<std::string>{"clear", "points"}));
}

TEST_F(LensTest, WithoutLayersTheLensMasksEveryPoint) {
    const std::array<View, 2> views = eyes();
    const cloud::PointChunk points = craftedWall(views[0]);
    RenderSettings plainSettings;
    plainSettings.pointSize.px = 1.0f;
    Lens lens;
    lens.centre = {0.0, 0.0, -kWallM};
    lens.radiusM = 1.5;
    const auto plain = frames(plainSettings, points, views);
    const auto lensed = frames(plainSettings, points, views, lens);
    // The wall's points inside are left out, so what shows there is what lies behind: the
    // focus plane's points (outside the lens) on every other pixel.
    int inside = 0;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) {
            if (wallInside(scaled(lens, 0.97), views[0], x, y)) {
                ++inside;
                EXPECT_EQ(lensed[0].at(x, y, 0) == 0 && lensed[0].at(x, y, 1) == 0 &&
                              lensed[0].at(x, y, 2) == 0,
                          (x + y) % 2 == 1)
                    << x << "," << y;
            } else if (!wallInside(scaled(lens, 1.03), views[0], x, y)) {
                EXPECT_TRUE(same(lensed[0], plain[0], x, y)) << x << "," << y;
            }
        }
    EXPECT_GT(inside, 150);
}

INSTANTIATE_TEST_SUITE_P(Samples, LensMsaa, ::testing::Values(0, 4),
                         [](const ::testing::TestParamInfo<int>& info) {
                             return "msaa" + std::to_string(info.param);
                         });

}  // namespace
}  // namespace pcvr::render::test
