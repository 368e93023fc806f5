// The pick pass: an orthographic depth-only look down a ray finds a known plane of points from
// 1 m and from 500 m within the point spacing, at georeferenced coordinates; nothing hit is
// nothing.

#include "render/PointPick.h"
#include "render/StereoRenderer.h"
#include "tests/render/GlTest.h"

#include <gtest/gtest.h>

#include <cmath>

namespace pcvr::render {
namespace {

using test::GlTest;

constexpr double kSpacingM = 0.05;

/** A 1 m x 1 m patch of points, kSpacingM apart, in the plane through centre spanned by u, v. */
std::vector<glm::dvec3> patch(const glm::dvec3& centre, const glm::dvec3& u, const glm::dvec3& v) {
    std::vector<glm::dvec3> pts;
    for (int i = -10; i <= 10; ++i)
        for (int j = -10; j <= 10; ++j)
            pts.push_back(centre + (i * kSpacingM) * u + (j * kSpacingM) * v);
    return pts;
}

class PointPickTest : public GlTest {
  protected:
    void SetUp() override {
        GlTest::SetUp();
        auto r = StereoRenderer::create(RenderSettings{});
        ASSERT_TRUE(r.ok()) << r.error().message();
        renderer = std::move(r).value();
        auto p = PointPick::create();
        ASSERT_TRUE(p.ok()) << p.error().message();
        pick = std::move(p).value();
    }
    void TearDown() override {
        pick.reset();
        renderer.reset();
        GlTest::TearDown();
    }
    std::optional<glm::dvec3> pickAlong(const glm::dvec3& from, const glm::dvec3& to,
                                        double maxDistanceM = 1000.0) {
        PickQuery q{Ray{from, glm::normalize(to - from)}, 0.02, maxDistanceM};
        return pick->pick(q, renderer->gpuClouds());
    }

    std::unique_ptr<StereoRenderer> renderer;
    std::unique_ptr<PointPick> pick;
};

const glm::dvec3 kCentre(5e6 + 0.3, 5e6 - 0.7, 210.0);

TEST_F(PointPickTest, FindsALevelPlaneFromOneAndFiveHundredMetres) {
    renderer->addCloud(test::solidCloud(patch(kCentre, {1, 0, 0}, {0, 1, 0}), {255, 255, 255}), 8);
    const glm::dvec3 target = kCentre + glm::dvec3(0.12, -0.21, 0.0);
    for (double distance : {1.0, 500.0}) {
        for (const glm::dvec3& from : {target + glm::dvec3(0, 0, distance),
                                       target + distance * glm::normalize(glm::dvec3(1, 1, 1))}) {
            const auto hit = pickAlong(from, target);
            ASSERT_TRUE(hit) << distance;
            EXPECT_LT(std::abs(hit->z - kCentre.z), kSpacingM) << distance;
            EXPECT_LT(glm::length(*hit - target), kSpacingM) << distance;
            // Straight down every splat is at the plane's depth: only float depth is left.
            if (from.x == target.x) {
                EXPECT_LT(glm::length(*hit - target), 1e-3) << distance;
            }
        }
    }
    EXPECT_GT(pick->lastMs(), 0.0);
}

TEST_F(PointPickTest, FindsATiltedPlaneAndTheNearerOfTwo) {
    const glm::dvec3 u = glm::normalize(glm::dvec3(1, 0, 1));
    renderer->addCloud(test::solidCloud(patch(kCentre, u, {0, 1, 0}), {255, 255, 255}), 8);
    // A second patch 2 m behind the first along the ray: hidden.
    renderer->addCloud(
        test::solidCloud(patch(kCentre - glm::dvec3(0, 0, 2), {1, 0, 0}, {0, 1, 0}), {9, 9, 9}), 8);
    const glm::dvec3 normal = glm::cross(u, glm::dvec3(0, 1, 0));
    for (double distance : {1.0, 500.0}) {
        const auto hit = pickAlong(kCentre + glm::dvec3(0.05, 0.1, distance),
                                   kCentre + glm::dvec3(0.05, 0.1, 0));
        ASSERT_TRUE(hit) << distance;
        EXPECT_LT(std::abs(glm::dot(*hit - kCentre, normal)), kSpacingM) << distance;
        EXPECT_GT(hit->z, kCentre.z - 0.5);
    }
}

TEST_F(PointPickTest, NothingHitIsNothing) {
    renderer->addCloud(test::solidCloud(patch(kCentre, {1, 0, 0}, {0, 1, 0}), {255, 255, 255}), 8);
    // Away from the points, past the patch's side, and short of it.
    EXPECT_FALSE(pickAlong(kCentre + glm::dvec3(0, 0, 1), kCentre + glm::dvec3(0, 0, 2)));
    EXPECT_FALSE(pickAlong(kCentre + glm::dvec3(3, 0, 10), kCentre + glm::dvec3(3, 0, 0)));
    EXPECT_FALSE(pickAlong(kCentre + glm::dvec3(0, 0, 10), kCentre, 9.0));
    EXPECT_TRUE(pickAlong(kCentre + glm::dvec3(0, 0, 10), kCentre, 11.0));
    // No clouds at all.
    PickQuery q{Ray{kCentre + glm::dvec3(0, 0, 1), {0, 0, -1}}, 0.02, 100.0};
    EXPECT_FALSE(pick->pick(q, {}));
}

}  // namespace
}  // namespace pcvr::render
