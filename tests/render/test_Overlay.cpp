// Overlays over a finished eye image: lines where the projection puts them (at 5e6 m), hidden
// by nearer points, SDF labels that draw glyphs and not boxes, the vignette at the rim only, and
// passes that run only when the scene has something for them.

#include "render/Overlay.h"
#include "render/StereoRenderer.h"
#include "tests/render/GlTest.h"

#include <gtest/gtest.h>

#include <array>

namespace pcvr::render {
namespace {

using test::GlTest;

const glm::dvec3 kEye(5e6, 5e6, 100.0);

class OverlayTest : public GlTest {
  protected:
    void SetUp() override {
        GlTest::SetUp();
        make();
        view = test::makeView(128, 128, Pose{kEye});
    }
    /** The renderer (clearing to background) and the overlay, made anew. */
    void make() {
        overlay.reset();
        renderer.reset();
        RenderSettings s;
        s.syncGpuTimes = true;
        s.background = background;
        auto r = StereoRenderer::create(s);
        ASSERT_TRUE(r.ok()) << r.error().message();
        renderer = std::move(r).value();
        auto o = OverlayRenderer::create();
        ASSERT_TRUE(o.ok()) << o.error().message();
        overlay = std::move(o).value();
    }
    void TearDown() override {
        overlay.reset();
        renderer.reset();
        GlTest::TearDown();
    }
    Image draw(const OverlayScene& scene) {
        renderer->render(std::span(&view, 1));
        overlay->draw(std::span(&view, 1), *renderer, scene);
        return renderer->readColor(0);
    }
    std::vector<std::string> passes() const {
        std::vector<std::string> names;
        for (const PassTime& t : overlay->lastTimes()) names.push_back(t.name);
        return names;
    }

    glm::vec3 background{0.0f};
    std::unique_ptr<StereoRenderer> renderer;
    std::unique_ptr<OverlayRenderer> overlay;
    View view;
};

TEST_F(OverlayTest, LinesLandWhereTheyProjectAndNearerPointsHideThem) {
    // Points 1 m away cover the left half of the view; the line is 2 m away.
    std::vector<glm::dvec3> wall;
    for (int i = 0; i < 200; ++i)
        for (int j = 0; j < 200; ++j)
            wall.push_back(kEye + glm::dvec3(-1.0 + i * 0.005, -0.5 + j * 0.005, -1.0));
    renderer->addCloud(test::solidCloud(wall, {0, 0, 255}), 8);
    OverlayScene scene;
    scene.lines.push_back(
        {kEye + glm::dvec3(-1.5, 0, -2), kEye + glm::dvec3(1.5, 0, -2), {1, 0, 0, 1}});
    scene.lineWidthPerM = 0.02;
    const Image img = draw(scene);
    ASSERT_TRUE(img.valid());
    const int row = 64;
    EXPECT_GT(img.at(100, row, 0), 200);  // right half: the line
    EXPECT_LT(img.at(100, row, 2), 50);
    EXPECT_LT(img.at(30, row, 0), 50);  // left half: the points in front
    EXPECT_GT(img.at(30, row, 2), 200);
    EXPECT_LT(img.at(100, 20, 0), 50);  // off the line
    EXPECT_EQ(passes(), std::vector<std::string>{"overlay"});
}

TEST_F(OverlayTest, LabelsDrawGlyphsNotBoxes) {
    OverlayScene scene;
    scene.labels.push_back({kEye + glm::dvec3(0, 0, -2), "2.000 m", 0.4, {1, 1, 1, 1}});
    const Image img = draw(scene);
    ASSERT_TRUE(overlay->hasFont());
    // 0.4 m at 2 m is 12.8 px of em here: the text sits centred just above the anchor (row 64),
    // lit where the glyphs are, not over its whole box.
    int lit = 0;
    glm::ivec2 lo(128), hi(-1);
    for (int y = 0; y < 128; ++y)
        for (int x = 0; x < 128; ++x)
            if (img.at(x, y, 0) > 128) {
                ++lit;
                lo = glm::min(lo, glm::ivec2(x, y));
                hi = glm::max(hi, glm::ivec2(x, y));
            }
    ASSERT_GT(lit, 0);
    EXPECT_GT(lo.x, 20);
    EXPECT_LT(hi.x, 108);
    EXPECT_GT(lo.y, 45);
    EXPECT_LE(hi.y, 65);
    EXPECT_NEAR((lo.x + hi.x) * 0.5, 64.0, 4.0);  // centred on the anchor
    const int box = (hi.x - lo.x + 1) * (hi.y - lo.y + 1);
    EXPECT_GT(lit, box / 8);
    EXPECT_LT(lit, box * 7 / 10);
    EXPECT_EQ(passes(), std::vector<std::string>{"labels"});
}

TEST_F(OverlayTest, VignetteDarkensTheRimOnly) {
    background = glm::vec3(1.0f);
    make();  // again, with a white background
    OverlayScene scene;
    scene.vignette = 1.0;
    const Image img = draw(scene);
    EXPECT_EQ(img.at(64, 64, 0), 255);
    EXPECT_LT(img.at(2, 2, 0), 40);
    EXPECT_EQ(passes(), std::vector<std::string>{"vignette"});
}

TEST_F(OverlayTest, TheMenuPanelReadsInBothEyes) {
    // Two eyes 64 mm apart; a panel 0.5 m ahead of them, facing them, over everything (a wall
    // of points nearer than it does not hide it).
    std::vector<glm::dvec3> wall;
    for (int i = 0; i < 100; ++i)
        for (int j = 0; j < 100; ++j)
            wall.push_back(kEye + glm::dvec3(-0.2 + i * 0.004, -0.2 + j * 0.004, -0.3));
    renderer->addCloud(test::solidCloud(wall, {0, 255, 0}), 8);
    const std::array<View, 2> eyes{test::makeView(128, 128, Pose{kEye - glm::dvec3(0.032, 0, 0)}),
                                   test::makeView(128, 128, Pose{kEye + glm::dvec3(0.032, 0, 0)})};
    OverlayScene scene;
    OverlayScene::Panel panel;
    panel.topLeft = kEye + glm::dvec3(-0.3, 0.17, -0.5);
    panel.right = {1, 0, 0};
    panel.down = {0, -1, 0};
    panel.widthM = 0.6;
    panel.rowHeightM = 0.08;
    panel.rows = {"tool: measure", "measure: distance", "points: round", "edl: off"};
    panel.highlighted = 1;
    scene.panel = panel;
    renderer->render(eyes);
    overlay->draw(eyes, *renderer, scene);
    ASSERT_TRUE(overlay->hasFont());
    EXPECT_EQ(passes(), std::vector<std::string>{"menu"});
    std::array<int, 2> barLeft{};
    for (int e = 0; e < 2; ++e) {
        const Image img = renderer->readColor(e);
        // The highlighted row's bar: its middle, blue; the panel elsewhere dark, not green.
        const glm::dvec2 bar =
            test::projectToPixel(eyes[e], panel.topLeft + glm::dvec3(0.3, -0.14, 0));
        const int bx = static_cast<int>(bar.x), by = static_cast<int>(bar.y);
        EXPECT_GT(img.at(bx, by, 2), 150) << "eye " << e;
        const glm::dvec2 dark =
            test::projectToPixel(eyes[e], panel.topLeft + glm::dvec3(0.58, -0.30, 0));
        EXPECT_LT(img.at(static_cast<int>(dark.x), static_cast<int>(dark.y), 1), 80) << e;
        // White glyphs in the first row, not a white box: some lit, most not.
        int lit = 0, total = 0;
        const glm::dvec2 a = test::projectToPixel(eyes[e], panel.topLeft + glm::dvec3(0, -0.02, 0));
        const glm::dvec2 b =
            test::projectToPixel(eyes[e], panel.topLeft + glm::dvec3(0.6, -0.10, 0));
        for (int y = static_cast<int>(a.y); y <= static_cast<int>(b.y); ++y)
            for (int x = static_cast<int>(a.x); x <= static_cast<int>(b.x); ++x, ++total)
                lit += img.at(x, y, 0) > 160 && img.at(x, y, 1) > 160 && img.at(x, y, 2) > 160;
        EXPECT_GT(lit, total / 30) << "eye " << e;
        EXPECT_LT(lit, total / 2) << "eye " << e;
        // The bar's left end, found along its row.
        int x = 0;
        while (x < 127 && img.at(x, by, 2) < 100) ++x;
        barLeft[e] = x;
    }
    // One quad seen from two eyes: the left eye sees it further right, by the disparity of
    // 64 mm at 0.5 m (64 px per unit of tangent here: 8.2 px).
    EXPECT_NEAR(barLeft[0] - barLeft[1], 0.064 / 0.5 * 64.0, 1.5);
}

TEST_F(OverlayTest, AnEmptySceneRunsNoPass) {
    OverlayScene scene;
    EXPECT_TRUE(scene.empty());
    const Image img = draw(scene);
    EXPECT_EQ(img.at(64, 64, 0), 0);
    EXPECT_TRUE(passes().empty());
    EXPECT_FALSE(overlay->hasFont());  // no label, no font
}

}  // namespace
}  // namespace pcvr::render
