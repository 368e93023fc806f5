// The bundled loco_*.json traces replayed through the simulated headset: analytic end poses.

#include "hmd/SimulatedHmd.h"
#include "hmd/Trace.h"
#include "tests/locomotion/Frames.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

namespace pcvr::locomotion {
namespace {

struct Replayed {
    Rig rig;
    std::int64_t frames = 0;
    TimeNs lastNs = 0;
    hmd::FrameInput last;
};

Replayed replay(const std::string& trace, Technique tech, const Rig& start,
                const std::string& profile = "vive") {
    auto t = hmd::loadTrace(pcvr::test::sourcePath("scenes/traces/" + trace));
    EXPECT_TRUE(t.ok()) << (t.ok() ? "" : t.error().message());
    if (!t.ok()) return {};
    auto p = hmd::profileByName(profile);
    EXPECT_TRUE(p.ok());
    hmd::SimulatedHmd hmd(*p, *t);
    Locomotion loco(Settings{}, tech);
    Replayed r{start};
    hmd::FrameInput in;
    while (hmd.waitFrame(in)) {
        loco.update(in, r.rig);
        ++r.frames;
        r.lastNs = in.displayTimeNs;
        r.last = in;
    }
    EXPECT_FALSE(loco.dashing());
    return r;
}

Rig origin(glm::dvec3 at = glm::dvec3(0.0)) {
    Rig rig;
    rig.positionWorld = at;
    return rig;
}

void expectNear(const glm::dvec3& a, const glm::dvec3& b, double eps) {
    EXPECT_NEAR(a.x, b.x, eps);
    EXPECT_NEAR(a.y, b.y, eps);
    EXPECT_NEAR(a.z, b.z, eps);
}

TEST(LocoTraces, GamepadTraceEndsAnalytically) {
    for (const char* profile : {"vive", "index"}) {  // 90 and 120 Hz
        const glm::dvec3 at(5e6, 5e6, 100.0);
        const Replayed r = replay("loco_gamepad.json", Technique::Gamepad, origin(at), profile);
        EXPECT_EQ(r.lastNs, 10'000'000'000);
        const double h = glm::radians(60.0);
        expectNear(r.rig.positionWorld - at, {-8.0 * std::sin(h), 10.0 + 8.0 * std::cos(h), 0.0},
                   test::kMm);
        EXPECT_NEAR(test::headingDiff(r.rig.headingDeg, 60.0), 0.0, 1e-6) << profile;
    }
}

TEST(LocoTraces, FlyingTraceEndsAnalytically) {
    const Replayed r = replay("loco_flying.json", Technique::JoystickFlying, origin());
    expectNear(r.rig.positionWorld,
               {0.0, 30.0 * std::cos(glm::radians(30.0)), 30.0 * std::sin(glm::radians(30.0))},
               test::kMm);
    EXPECT_EQ(r.rig.headingDeg, 0.0);
}

TEST(LocoTraces, TeleportTraceEndsAnalytically) {
    Rig start = origin({100.0, 200.0, 5.0});
    start.headingDeg = 90.0;
    const Replayed r = replay("loco_teleport.json", Technique::PointTeleport, start);
    // Tracking-frame step (0.6, 16.9, 3.6) turned by heading 90: (x, y) -> (-y, x).
    expectNear(r.rig.positionWorld - start.positionWorld, {-16.9, 0.6, 3.6}, test::kMm);
    EXPECT_EQ(r.rig.headingDeg, 90.0);
}

TEST(LocoTraces, DashTraceEndsAnalyticallyWithControlsLocked) {
    const Replayed r = replay("loco_dash.json", Technique::Dash, origin());
    expectNear(r.rig.positionWorld, {1.0, 21.5, 6.0}, test::kMm);
    EXPECT_EQ(r.rig.headingDeg, 0.0);
    // The same trace by teleport: the presses during the dashes count there (the re-clicks at
    // +100 ms), which is what the lock prevents.
    const Replayed t = replay("loco_dash.json", Technique::PointTeleport, origin());
    EXPECT_GT(t.rig.positionWorld.y, 21.5 + 4.0);
}

TEST(LocoTraces, WalkingTraceLeavesTheRigAndFollowsTheHead) {
    Rig start = origin({637200.0, 851200.0, 420.0});
    start.scale = 1.5;
    const Replayed r = replay("loco_walking.json", Technique::RealWalking, start);
    EXPECT_TRUE(test::bitIdentical(r.rig, start));
    const Pose head = r.rig.worldPose(r.last.head.pose);
    expectNear(head.position - start.positionWorld, {0.0, 4.5, 0.3}, 1e-9);
    expectNear(head.forward(), {0.0, 0.0, 1.0}, 1e-9);
}

}  // namespace
}  // namespace pcvr::locomotion
