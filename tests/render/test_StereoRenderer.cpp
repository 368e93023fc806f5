#include "render/StereoRenderer.h"
#include "tests/render/GlTest.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <array>

namespace pcvr::render::test {
namespace {

using Renderer = GlTest;

constexpr std::array<std::uint8_t, 4> kBlack{0, 0, 0, 255};

std::array<std::uint8_t, 4> pixel(const Image& image, int x, int y) {
    return {image.at(x, y, 0), image.at(x, y, 1), image.at(x, y, 2), image.at(x, y, 3)};
}

std::unique_ptr<StereoRenderer> makeRenderer(float pointSizePx = 2.0f) {
    RenderSettings settings;
    settings.pointSize.px = pointSizePx;
    settings.syncGpuTimes = true;
    auto r = StereoRenderer::create(settings);
    EXPECT_TRUE(r.ok()) << r.error().message();
    return r.ok() ? std::move(r).value() : nullptr;
}

// (a) A 15 x 15 grid of red points on a plane 2 m in front of the eye. A 2 px point lights the
// pixels whose centres lie in the 2 x 2 px square around its projection: pixels nearer than 0.9
// px (in both axes) to a projected point must be red, pixels farther than 1.1 px from every one
// must be background.
TEST_F(Renderer, GridOfPointsLightsPredictedPixelsOnly) {
    auto renderer = makeRenderer(2.0f);
    ASSERT_TRUE(renderer);
    std::vector<glm::dvec3> grid;
    for (int i = 0; i < 15; ++i)
        for (int j = 0; j < 15; ++j) grid.push_back({-0.7 + 0.1 * i, -0.7 + 0.1 * j, -2.0});
    const glm::u16vec3 red{200, 30, 40};
    renderer->addCloud(solidCloud(grid, red), 8);
    const View view = makeView(256, 256);
    const FrameTimes times = renderer->render(std::span(&view, 1));
    EXPECT_EQ(times.pointsDrawn, 225u);
    const Image image = renderer->readColor(0);
    const std::vector<float> depth = renderer->readDepth(0);
    ASSERT_EQ(image.width, 256);
    ASSERT_EQ(depth.size(), 256u * 256u);

    std::vector<glm::dvec2> projected;
    for (const glm::dvec3& p : grid) projected.push_back(projectToPixel(view, p));
    int lit = 0;
    for (int y = 0; y < 256; ++y) {
        for (int x = 0; x < 256; ++x) {
            double nearest = 1e9;
            for (const glm::dvec2& c : projected)
                nearest =
                    std::min(nearest, std::max(std::abs(x + 0.5 - c.x), std::abs(y + 0.5 - c.y)));
            const auto px = pixel(image, x, y);
            const float d = depth[static_cast<std::size_t>(y) * 256 + x];
            if (nearest < 0.9) {
                ++lit;
                ASSERT_EQ(px, (std::array<std::uint8_t, 4>{200, 30, 40, 255})) << x << "," << y;
                EXPECT_NEAR(d, 0.05f / 2.0f, 1e-6f) << x << "," << y;  // reverse-Z: near / distance
            } else if (nearest > 1.1) {
                ASSERT_EQ(px, kBlack) << x << "," << y;
                EXPECT_EQ(d, 0.0f) << x << "," << y;
            }
        }
    }
    EXPECT_GE(lit, 225);
}

// (b) The same cloud at the origin and shifted by 5e6 m (eye shifted with it) gives the same image:
// tolerance 0 per channel, at most 1 differing pixel (in practice 0).
TEST_F(Renderer, FarFromOriginRendersLikeNearOrigin) {
    std::vector<glm::dvec3> points;
    std::uint32_t state = 12345;
    auto next = [&state] {
        state = state * 1664525u + 1013904223u;
        return (state >> 8) / double(1 << 24);
    };
    for (int i = 0; i < 3000; ++i)
        points.push_back({next() * 2.0 - 1.0, next() * 2.0 - 1.0, -3.0 - next()});
    const Pose eye{{0.1, -0.05, 0.2}, glm::angleAxis(0.15, glm::normalize(glm::dvec3(1, 2, 0)))};
    const glm::dvec3 shift{5e6, 5e6, 5e6};

    auto renderAt = [&](const glm::dvec3& offset) {
        auto renderer = makeRenderer(1.0f);
        std::vector<glm::dvec3> moved = points;
        for (glm::dvec3& p : moved) p += offset;
        auto c = solidCloud(moved, {0, 0, 0});
        c.reset(0);  // height ramp: colour varies, so misplaced points show
        c.position = moved;
        renderer->addCloud(c, 0);
        View view = makeView(128, 128, Pose{eye.position + offset, eye.orientation});
        renderer->render(std::span(&view, 1));
        return renderer->readColor(0);
    };
    const Image nearOrigin = renderAt(glm::dvec3(0.0));
    const Image far = renderAt(shift);
    const ImageDiff diff = compareImages(nearOrigin, far, 0);
    EXPECT_TRUE(diff.within(1)) << diff.differingPixels << " pixels differ";
    std::size_t lit = 0;
    for (int y = 0; y < 128; ++y)
        for (int x = 0; x < 128; ++x) lit += pixel(nearOrigin, x, y) != kBlack;
    EXPECT_GT(lit, 1000u);

    // Why it works: the renderer's float path (offsets from the cloud origin, camera-relative MVP
    // formed in double) lands within 0.01 px of the exact projection, while the naive path (float
    // world coordinates, float eye position) is off by several pixels: at 5e6 m a float steps by
    // 0.5 m.
    View view = makeView(128, 128, Pose{eye.position + shift, eye.orientation});
    Box3d bounds;
    for (const glm::dvec3& p : points) bounds.extend(p + shift);
    const glm::mat4 mvp = cameraRelativeMvp(view, bounds.center());
    const glm::mat4 rotation(glm::mat4_cast(glm::quat(glm::conjugate(eye.orientation))));
    const glm::mat4 naiveView = glm::translate(rotation, -glm::vec3(view.eyeInWorld.position));
    const glm::mat4 naiveMvp = reverseZProjection(view.fov, view.nearM) * naiveView;
    auto toPixel = [](const glm::vec4& clip) {
        return glm::dvec2((clip.x / clip.w * 0.5 + 0.5) * 128, (0.5 - clip.y / clip.w * 0.5) * 128);
    };
    double cameraRelativeError = 0.0;
    double naiveError = 0.0;
    for (const glm::dvec3& p : points) {
        const glm::dvec3 world = p + shift;
        const glm::dvec2 exact = projectToPixel(view, world);
        const glm::vec3 offset(world - bounds.center());
        const glm::dvec2 relative = toPixel(mvp * glm::vec4(offset, 1.0f));
        const glm::dvec2 naive = toPixel(naiveMvp * glm::vec4(glm::vec3(world), 1.0f));
        cameraRelativeError = std::max(cameraRelativeError, glm::length(relative - exact));
        naiveError = std::max(naiveError, glm::length(naive - exact));
    }
    EXPECT_LT(cameraRelativeError, 0.01);
    EXPECT_GT(naiveError, 5.0);
}

// (c) Reverse-Z with GL_GREATER: the nearer of two overlapping squares wins whatever the draw
// order, and depth holds near / distance.
TEST_F(Renderer, NearerPointsWinInEitherOrder) {
    const View view = makeView(64, 64);
    auto square = [&](int x0, int x1, double distance) {
        std::vector<glm::dvec3> out;
        for (int y = x0; y < x1; ++y)
            for (int x = x0; x < x1; ++x)
                out.push_back(unprojectPixel(view, {x + 0.5, y + 0.5}, distance));
        return out;
    };
    const auto nearSquare = solidCloud(square(24, 40, 2.0), {0, 255, 0});
    const auto farSquare = solidCloud(square(16, 48, 4.0), {0, 0, 255});
    for (bool nearFirst : {true, false}) {
        auto renderer = makeRenderer(1.0f);
        if (nearFirst) renderer->addCloud(nearSquare, 8);
        renderer->addCloud(farSquare, 8);
        if (!nearFirst) renderer->addCloud(nearSquare, 8);
        renderer->render(std::span(&view, 1));
        const Image image = renderer->readColor(0);
        const std::vector<float> depth = renderer->readDepth(0);
        EXPECT_EQ(pixel(image, 32, 32), (std::array<std::uint8_t, 4>{0, 255, 0, 255})) << nearFirst;
        EXPECT_EQ(pixel(image, 25, 38), (std::array<std::uint8_t, 4>{0, 255, 0, 255})) << nearFirst;
        EXPECT_EQ(pixel(image, 18, 18), (std::array<std::uint8_t, 4>{0, 0, 255, 255})) << nearFirst;
        EXPECT_EQ(pixel(image, 2, 2), kBlack);
        EXPECT_NEAR(depth[32 * 64 + 32], 0.05f / 2.0f, 1e-6f);
        EXPECT_NEAR(depth[18 * 64 + 18], 0.05f / 4.0f, 1e-6f);
        EXPECT_EQ(depth[2 * 64 + 2], 0.0f);
    }
}

// (d) An asymmetric frustum (a left eye: more view to the left than to the right, more below
// than above) from a turned and moved eye: one 1 px point lights exactly the pixel the tangents
// predict. A symmetric frustum would have put it far from there.
TEST_F(Renderer, AsymmetricFrustumPutsPointWhereTangentsPredict) {
    const FovTangents leftEye{-1.3, 0.7, 0.9, -1.1};
    const Pose eye{{10.0, 20.0, 30.0},
                   glm::angleAxis(0.5, glm::normalize(glm::dvec3(0.2, 1, 0.1)))};
    View view = makeView(200, 160, eye, leftEye);
    const int targetX = 137;
    const int targetY = 41;
    // 0.2 px inside the pixel from its centre, so that exactly one pixel centre is covered.
    const glm::dvec3 world = unprojectPixel(view, {targetX + 0.7, targetY + 0.7}, 3.0);
    const glm::dvec2 back = projectToPixel(view, world);
    ASSERT_NEAR(back.x, targetX + 0.7, 1e-9);
    ASSERT_NEAR(back.y, targetY + 0.7, 1e-9);

    auto renderer = makeRenderer(1.0f);
    renderer->addCloud(solidCloud({world}, {255, 255, 255}), 8);
    renderer->render(std::span(&view, 1));
    const Image image = renderer->readColor(0);
    int lit = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            if (pixel(image, x, y) != kBlack) {
                ++lit;
                EXPECT_EQ(x, targetX);
                EXPECT_EQ(y, targetY);
            }
    EXPECT_EQ(lit, 1);

    View symmetric = view;
    symmetric.fov = FovTangents{-1.0, 1.0, 1.0, -1.0};
    const glm::dvec2 elsewhere = projectToPixel(symmetric, world);
    EXPECT_GT(glm::length(elsewhere - glm::dvec2(targetX + 0.5, targetY + 0.5)), 10.0);
}

TEST_F(Renderer, TwoEyesTimesAndSkippedViews) {
    auto renderer = makeRenderer();
    std::vector<glm::dvec3> points;
    for (int i = 0; i < 100; ++i) points.push_back({0.01 * i - 0.5, 0.0, -2.0});
    const CloudId id = renderer->addCloud(solidCloud(points, {255, 255, 0}), 8);
    const CloudId empty = renderer->addCloud(cloud::PointChunk{}, 8);
    EXPECT_NE(id, empty);
    EXPECT_EQ(renderer->cloudCount(), 2u);
    ASSERT_TRUE(renderer->cloudOrigin(id).has_value());
    EXPECT_NEAR(renderer->cloudOrigin(id)->x, -0.005, 1e-12);

    const std::array<View, 3> views{makeView(48, 40), makeView(0, 40), makeView(32, 32)};
    const FrameTimes t = renderer->render(views);
    EXPECT_EQ(t.frame, 0u);
    EXPECT_EQ(t.pointsDrawn, 200u);  // two usable views of 100 points; the empty view is skipped
    EXPECT_GE(t.cpuMs, 0.0);
    ASSERT_TRUE(t.gpuValid);  // syncGpuTimes
    EXPECT_EQ(t.gpuFrame, 0u);
    ASSERT_EQ(t.passes.size(), 2u);
    EXPECT_EQ(t.passes[0].name, "clear");
    EXPECT_EQ(t.passes[1].name, "points");
    EXPECT_DOUBLE_EQ(t.gpuMs, t.passes[0].gpuMs + t.passes[1].gpuMs);
    EXPECT_LT(t.gpuMs, 1000.0);  // 200 points on llvmpipe: milliseconds, not the context's uptime
    EXPECT_EQ(renderer->viewCount(), 3);
    EXPECT_EQ(renderer->readColor(0).width, 48);
    EXPECT_EQ(renderer->readColor(1).pixels.size(), 0u);
    EXPECT_TRUE(renderer->readDepth(1).empty());
    EXPECT_EQ(renderer->readColor(2).height, 32);
    EXPECT_EQ(renderer->readColor(3).pixels.size(), 0u);
    EXPECT_EQ(renderer->readColor(-1).pixels.size(), 0u);
    EXPECT_EQ(glIsTexture(renderer->colorTexture(0)), GL_TRUE);
    EXPECT_EQ(glIsTexture(renderer->depthTexture(2)), GL_TRUE);
    EXPECT_NE(renderer->colorTexture(0), renderer->colorTexture(2));
    EXPECT_EQ(renderer->colorTexture(1), 0u);
    EXPECT_EQ(renderer->depthTexture(3), 0u);

    renderer->removeCloud(id);
    renderer->removeCloud(CloudId{999});
    EXPECT_FALSE(renderer->cloudOrigin(id).has_value());
    const FrameTimes second = renderer->render(std::span(views.data(), 1));
    EXPECT_EQ(second.frame, 1u);
    EXPECT_EQ(second.pointsDrawn, 0u);
    EXPECT_EQ(renderer->viewCount(), 1);
    const Image cleared = renderer->readColor(0);
    for (int y = 0; y < cleared.height; ++y)
        for (int x = 0; x < cleared.width; ++x) ASSERT_EQ(pixel(cleared, x, y), kBlack);
}

TEST_F(Renderer, AsyncTimesArriveLater) {
    RenderSettings settings;
    settings.background = glm::vec3(1.0f, 0.0f, 0.0f);
    auto created = StereoRenderer::create(settings);
    ASSERT_TRUE(created.ok()) << created.error().message();
    auto& renderer = *created;
    const View view = makeView(16, 16);
    FrameTimes t;
    for (int i = 0; i < 6; ++i) {
        t = renderer->render(std::span(&view, 1));
        if (t.gpuValid) {
            EXPECT_LT(t.gpuFrame, t.frame);
        }
    }
    const auto last = renderer->waitGpuTimes();
    ASSERT_TRUE(last.has_value());
    EXPECT_EQ(last->frame, 5u);
    EXPECT_EQ(pixel(renderer->readColor(0), 3, 3), (std::array<std::uint8_t, 4>{255, 0, 0, 255}));
}

TEST_F(Renderer, RejectsNonPositivePointSize) {
    RenderSettings settings;
    settings.pointSize.px = 0.0f;
    auto r = StereoRenderer::create(settings);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().kind, ErrorKind::BadInput);
}

}  // namespace
}  // namespace pcvr::render::test
