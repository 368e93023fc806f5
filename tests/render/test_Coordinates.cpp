// RenderSettings::coordinates and worldShift, the instruments of the profile's numerical accuracy:
// moved to 1e7 m, pcvr's camera-relative doubles draw the same image as at the origin, while the
// naive float pipeline they replace visibly does not.

#include "render/StereoRenderer.h"
#include "tests/render/GlTest.h"

#include <cmath>

namespace pcvr::render::test {
namespace {

using Coordinates = render::Coordinates;

class CoordinatesTest : public GlTest {
  protected:
    Image draw(Coordinates coordinates, glm::dvec3 shift) {
        RenderSettings settings;
        settings.pointSize.px = 1.0f;
        settings.coordinates = coordinates;
        settings.worldShift = shift;
        auto r = StereoRenderer::create(settings);
        EXPECT_TRUE(r.ok()) << r.error().message();
        if (!r) return {};
        // A 1 cm grid of points 2 m ahead that fills the view (a pixel is about 3 cm there).
        std::vector<glm::dvec3> grid;
        for (int y = 0; y < 200; ++y)
            for (int x = 0; x < 200; ++x) grid.push_back({0.01 * x - 1.0, 0.01 * y - 1.0, -2.0});
        (*r)->addCloud(solidCloud(grid, glm::u16vec3{255, 200, 100}), 8);
        const View view = makeView(64, 64, Pose{{0.001, 0.002, 0.0}, {1, 0, 0, 0}},
                                   FovTangents{-0.5, 0.5, 0.5, -0.5});
        (*r)->render(std::span(&view, 1));
        return (*r)->readColor(0);
    }
};

TEST_F(CoordinatesTest, CameraRelativeIsExactFarFromTheOriginAndFloatIsNot) {
    const Image home = draw(Coordinates::CameraRelative, glm::dvec3(0.0));
    const glm::dvec3 far(1e7, -1e7, 1e5);
    const Image relativeFar = draw(Coordinates::CameraRelative, far);
    const Image floatHome = draw(Coordinates::WorldFloat, glm::dvec3(0.0));
    const Image floatFar = draw(Coordinates::WorldFloat, far);
    // Near the origin both pipelines agree to the odd pixel-centre tie.
    EXPECT_LT(compareImages(floatHome, home, 0).differingFraction, 0.02);
    // At 1e7 m the camera-relative image is the same; the float one has collapsed the grid onto
    // float's 1 m spacing there.
    EXPECT_LT(compareImages(relativeFar, home, 0).differingFraction, 0.02);
    EXPECT_GT(compareImages(floatFar, home, 0).differingFraction, 0.3);
}

}  // namespace
}  // namespace pcvr::render::test
