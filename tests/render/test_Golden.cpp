// Golden image: a fixed scene of three clouds (height-ramp terrain, intensity helix, 16-bit RGB
// sphere) from a turned eye, compared with tests/expected_images/render_scene.png.
//
// Tolerance: a pixel differs when a channel is off by more than 8 (background and colour
// conversion may round differently on other drivers); the test allows 0.5% differing pixels
// (point rasterization rules differ slightly between GPUs at pixel-centre ties). llvmpipe matches
// its own golden exactly.
//
// To regenerate after an intended change:
//   PCVR_UPDATE_GOLDEN=1 build-render/tests/test_render --gtest_filter='Golden*'
// then look at the new PNG before committing it. On failure the rendered image and a diff image
// (red: differing pixels) are written to <build>/test-scratch/golden.<pid>/.

#include "render/StereoRenderer.h"
#include "tests/render/GlTest.h"
#include "tests/support/TestData.h"

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <cstdlib>

namespace pcvr::render::test {
namespace {

using Golden = GlTest;

constexpr int kChannelTolerance = 8;
constexpr double kMaxDifferingFraction = 0.005;

cloud::PointChunk terrain() {
    cloud::PointChunk c;
    c.reset(0);
    for (int i = 0; i < 120; ++i)
        for (int j = 0; j < 120; ++j) {
            const double x = -6.0 + 0.1 * i;
            const double y = -6.0 + 0.1 * j;
            c.position.push_back({x, y, 0.6 * std::sin(x) * std::cos(0.7 * y)});
        }
    return c;
}

cloud::PointChunk helix() {
    cloud::PointChunk c;
    c.reset(cloud::kIntensity);
    for (int i = 0; i < 4000; ++i) {
        const double t = i * 0.005;
        c.position.push_back(
            {1.5 + 0.5 * std::cos(6.0 * t), 0.5 * std::sin(6.0 * t), 0.2 + 0.1 * t});
        c.intensity.push_back(static_cast<std::uint16_t>(i * 16));
    }
    return c;
}

cloud::PointChunk sphere() {
    cloud::PointChunk c;
    c.reset(cloud::kRgb);
    for (int i = 0; i < 6000; ++i) {
        // Fibonacci sphere: evenly spread, deterministic.
        const double z = 1.0 - 2.0 * (i + 0.5) / 6000.0;
        const double r = std::sqrt(1.0 - z * z);
        const double phi = i * 2.399963229728653;
        const glm::dvec3 n{r * std::cos(phi), r * std::sin(phi), z};
        c.position.push_back(glm::dvec3(-1.5, 1.0, 1.2) + 0.8 * n);
        c.rgb.push_back(glm::u16vec3((n + 1.0) * 0.5 * 65535.0));
    }
    return c;
}

TEST_F(Golden, SceneMatchesExpectedImage) {
    RenderSettings settings;
    settings.background = glm::vec3(0.1f, 0.1f, 0.15f);
    settings.pointSize.px = 2.0f;
    auto created = StereoRenderer::create(settings);
    ASSERT_TRUE(created.ok()) << created.error().message();
    auto& renderer = *created;
    renderer->addCloud(terrain(), 0);
    renderer->addCloud(helix(), 0);
    renderer->addCloud(sphere(), 16);
    // z is up in the clouds; the eye stands 7 m south-west, 3 m up, and looks at the origin.
    const glm::dvec3 eyePos{-4.0, -6.0, 3.0};
    const glm::dmat4 lookAt = glm::lookAt(eyePos, glm::dvec3(0.0, 0.0, 0.3), glm::dvec3(0, 0, 1));
    const Pose eye{eyePos, glm::quat_cast(glm::inverse(glm::dmat3(lookAt)))};
    const View view = makeView(160, 120, eye, FovTangents{-0.9, 0.8, 0.6, -0.7});
    renderer->render(std::span(&view, 1));
    const Image actual = renderer->readColor(0);

    const auto golden = pcvr::test::sourcePath("tests/expected_images/render_scene.png");
    const char* update = std::getenv("PCVR_UPDATE_GOLDEN");
    if (update && std::string(update) == "1") {
        ASSERT_TRUE(writePng(golden, actual).ok());
        GTEST_SKIP() << "golden image rewritten: " << golden;
    }
    auto expected = readImage(golden);
    ASSERT_TRUE(expected.ok()) << expected.error().message()
                               << " (regenerate with PCVR_UPDATE_GOLDEN=1)";
    const ImageDiff diff = compareImages(actual, *expected, kChannelTolerance);
    const auto maxPixels = static_cast<std::size_t>(kMaxDifferingFraction * 160 * 120);
    if (!diff.within(maxPixels)) {
        const auto dir = pcvr::test::scratchDir("golden");
        ASSERT_TRUE(writePng(dir / "render_scene.actual.png", actual).ok());
        if (diff.sameShape)
            ASSERT_TRUE(writePng(dir / "render_scene.diff.png", diff.diffImage).ok());
        ADD_FAILURE() << diff.differingPixels << " pixels differ (max " << maxPixels
                      << "), max channel difference " << diff.maxDifference << "; see " << dir;
    }
    // The scene must not be trivially empty: at least a third of the image shows points.
    std::size_t background = 0;
    for (int y = 0; y < actual.height; ++y)
        for (int x = 0; x < actual.width; ++x)
            background += actual.at(x, y, 0) == 26 && actual.at(x, y, 1) == 26;
    EXPECT_LT(background, 160u * 120u * 2u / 3u);
}

}  // namespace
}  // namespace pcvr::render::test
