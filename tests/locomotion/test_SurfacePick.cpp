// PointSetPick and snapping teleport targets onto the surface the ray hits.

#include "locomotion/SurfacePick.h"
#include "tests/locomotion/Frames.h"

#include <gtest/gtest.h>

#include <random>

namespace pcvr::locomotion {
namespace {

using test::frameAt;
using test::frameTime;

/** Points on a horizontal grid at height z, spacing step, over [-half, half]^2 around centre. */
std::vector<glm::dvec3> ground(glm::dvec3 centre, double half, double step) {
    std::vector<glm::dvec3> pts;
    const int n = static_cast<int>(std::lround(2.0 * half / step));
    for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j)
            pts.push_back(centre + glm::dvec3(-half + i * step, -half + j * step, 0.0));
    return pts;
}

/** The reference answer: every point, no blocks. */
std::optional<glm::dvec3> bruteForce(const std::vector<glm::dvec3>& pts, const Ray& ray,
                                     double radius, double maxDistance) {
    std::optional<glm::dvec3> best;
    double bestT = std::numeric_limits<double>::infinity();
    for (const glm::dvec3& p : pts) {
        const double t = glm::dot(p - ray.origin, ray.direction);
        if (t < 0.0 || t > maxDistance || t >= bestT) continue;
        if (glm::length(p - ray.origin - ray.direction * t) > radius) continue;
        bestT = t;
        best = p;
    }
    return best;
}

TEST(PointSetPick, HitsTheGroundWhereTheRayMeetsIt) {
    PointSetPick pick(ground({0, 0, 0}, 10.0, 0.1), 0.05);
    const Ray ray{{0.0, 0.0, 1.5}, glm::normalize(glm::dvec3(0.0, 1.0, -1.0))};
    const auto hit = pick.pick(ray);
    ASSERT_TRUE(hit.has_value());
    EXPECT_NEAR(hit->z, 0.0, 1e-12);
    EXPECT_NEAR(hit->x, 0.0, 1e-9);
    EXPECT_NEAR(hit->y, 1.5, 0.1);
}

TEST(PointSetPick, TheFrontSurfaceWinsOverPointsBehindIt) {
    std::vector<glm::dvec3> pts;
    for (int i = -20; i <= 20; ++i)
        for (int k = 0; k <= 40; ++k) {
            pts.push_back({i * 0.05, 8.0, k * 0.05});                // far wall, listed first
            pts.push_back({i * 0.05 + 0.01, 5.0, k * 0.05 + 0.01});  // near wall, offset
        }
    PointSetPick pick(pts, 0.02);
    const auto hit = pick.pick(Ray{{0.0, 0.0, 1.0}, {0.0, 1.0, 0.0}});
    ASSERT_TRUE(hit.has_value());
    // The far wall's (0, 8, 1) lies on the axis, nearer to it than any near-wall point, but it is
    // hidden behind the near wall: not chosen.
    EXPECT_EQ(hit->y, 5.0);
    EXPECT_NEAR(hit->x, 0.01, 1e-12);
    EXPECT_NEAR(hit->z, 1.01, 1e-12);
}

TEST(PointSetPick, RadiusOriginAndMaxDistanceBoundTheHit) {
    const std::vector<glm::dvec3> one{{0.2, 5.0, 0.0}};
    const Ray ray{{0.0, 0.0, 0.0}, {0.0, 1.0, 0.0}};
    EXPECT_FALSE(PointSetPick(one, 0.1).pick(ray).has_value());
    EXPECT_TRUE(PointSetPick(one, 0.3).pick(ray).has_value());
    EXPECT_FALSE(PointSetPick(one, 0.3).pick(Ray{{0.0, 0.0, 0.0}, {0.0, -1.0, 0.0}}).has_value());
    EXPECT_FALSE(PointSetPick(one, 0.3, 4.0).pick(ray).has_value());
    EXPECT_TRUE(PointSetPick(one, 0.3, 6.0).pick(ray).has_value());
    EXPECT_FALSE(PointSetPick(std::vector<glm::dvec3>{}, 0.3).pick(ray).has_value());
    const std::vector<glm::dvec3> bad{{std::nan(""), 5.0, 0.0},
                                      {0.0, std::numeric_limits<double>::infinity(), 0.0}};
    PointSetPick dropped(bad, 0.3);
    EXPECT_EQ(dropped.size(), 0u);
    EXPECT_FALSE(dropped.pick(ray).has_value());
}

TEST(PointSetPick, AgreesWithBruteForceOnRandomCloudsAndRays) {
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (const glm::dvec3 origin : {glm::dvec3(0.0), glm::dvec3(5e6, 5e6, 300.0)}) {
        std::vector<glm::dvec3> pts;
        for (int i = 0; i < 20000; ++i)
            pts.push_back(origin + glm::dvec3(50.0 * u(rng), 50.0 * u(rng), 10.0 * u(rng)));
        const double radius = 0.3;
        const double maxDistance = 80.0;
        PointSetPick pick(pts, radius, maxDistance);
        int hits = 0;
        for (int r = 0; r < 300; ++r) {
            const Ray ray{origin + glm::dvec3(40.0 * u(rng), 40.0 * u(rng), 5.0 * u(rng)),
                          glm::normalize(glm::dvec3(u(rng), u(rng), 0.3 * u(rng)))};
            const auto expected = bruteForce(pts, ray, radius, maxDistance);
            const auto got = pick.pick(ray);
            ASSERT_EQ(got.has_value(), expected.has_value()) << r;
            if (got) {
                EXPECT_EQ(*got, *expected) << r;
                ++hits;
            }
        }
        EXPECT_GT(hits, 100);
        EXPECT_LT(hits, 300);
    }
}

/** Always the same answer, counting the questions. */
class FixedPick final : public SurfacePick {
  public:
    explicit FixedPick(std::optional<glm::dvec3> answer) : mAnswer(answer) {}
    std::optional<glm::dvec3> pick(const Ray&) override {
        ++calls;
        return mAnswer;
    }
    int calls = 0;

  private:
    std::optional<glm::dvec3> mAnswer;
};

TEST(SnapToSurface, TeleportLandsOnThePickedGroundEvenAtLargeCoordinates) {
    for (const glm::dvec3 origin : {glm::dvec3(0.0), glm::dvec3(5e6, 5e6, 300.0)}) {
        PointSetPick pick(ground(origin, 8.0, 0.05), 0.03);
        Settings s;
        s.snapToSurface = true;
        Rig rig;
        rig.positionWorld = origin;
        Locomotion loco(s, Technique::PointTeleport);
        loco.setSurfacePick(&pick);
        hmd::FrameInput in = frameAt(0);
        // 45 degrees down from 1.2 m: the ground is met 1.2 m ahead of the controller.
        in.controllers[hmd::kRightHand].pose.orientation = test::pitch(-45.0);
        loco.update(in, rig);
        ASSERT_TRUE(loco.target() && loco.target()->onSurface);
        const glm::dvec3 cross = loco.target()->feetWorld;
        EXPECT_NEAR(cross.z, origin.z, 1e-9);
        EXPECT_NEAR(cross.x - origin.x, 0.2, 0.03);
        EXPECT_NEAR(cross.y - origin.y, 0.3 + 1.2, 0.05);
        in.displayTimeNs = frameTime(1);
        in.buttons[hmd::kRightHand].trigger = 1.0f;
        loco.update(in, rig);
        const glm::dvec3 f = rig.worldPoint({0.0, 0.0, 0.0});
        EXPECT_NEAR(glm::length(f - cross), 0.0, 1e-9);
    }
}

TEST(SnapToSurface, AMissOrNoPickFallsBackToTheDistanceAndBoundsStillHold) {
    Settings s;
    s.snapToSurface = true;
    s.bounds.extend(glm::dvec3(-1.0, -1.0, 0.0));
    s.bounds.extend(glm::dvec3(1.0, 3.0, 2.0));
    Rig rig;
    Locomotion loco(s, Technique::PointTeleport);
    loco.update(frameAt(0), rig);
    EXPECT_FALSE(loco.target()->onSurface);
    const glm::dvec3 clamped = loco.target()->feetWorld;  // y 4.3 clamped to 3
    EXPECT_NEAR(glm::length(clamped - glm::dvec3(0.2, 3.0, 1.2)), 0.0, 1e-12);
    EXPECT_TRUE(loco.target()->clamped);

    FixedPick miss(std::nullopt);
    loco.setSurfacePick(&miss);
    loco.update(frameAt(frameTime(1)), rig);
    EXPECT_EQ(miss.calls, 1);
    EXPECT_FALSE(loco.target()->onSurface);

    FixedPick far(glm::dvec3(50.0, 2.0, -3.0));
    loco.setSurfacePick(&far);
    loco.update(frameAt(frameTime(2)), rig);
    EXPECT_TRUE(loco.target()->onSurface);
    EXPECT_EQ(loco.target()->feetWorld, glm::dvec3(1.0, 2.0, 0.0));

    s.snapToSurface = false;
    loco.setSettings(s);
    loco.update(frameAt(frameTime(3)), rig);
    EXPECT_EQ(far.calls, 1);
    EXPECT_FALSE(loco.target()->onSurface);
}

}  // namespace
}  // namespace pcvr::locomotion
