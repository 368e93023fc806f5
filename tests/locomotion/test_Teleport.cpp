// Point & teleport and dash: target selection, bounds, heading, locked controls.

#include "tests/locomotion/Frames.h"

#include <gtest/gtest.h>

#include <random>

namespace pcvr::locomotion {
namespace {

using test::frameAt;
using test::frameTime;
using test::run;

void expectNear(const glm::dvec3& a, const glm::dvec3& b, double eps = 1e-9) {
    EXPECT_NEAR(a.x, b.x, eps);
    EXPECT_NEAR(a.y, b.y, eps);
    EXPECT_NEAR(a.z, b.z, eps);
}

/** The head's floor projection in the world. */
glm::dvec3 feet(const Rig& rig, const Locomotion& loco, const Pose& head) {
    return rig.worldPoint({head.position.x, -loco.heightOffsetM(), head.position.z});
}

// The default frame's controller is at tracking (0.2, 1.2, -0.3), world (0.2, 0.3, 1.2) at the
// origin, pointing along world +Y; the cross sits 4 m along the ray.
const glm::dvec3 kStep{0.2, 4.3, 1.2};

TEST(Teleport, TheCrossIsAtTheDistanceAlongTheRayAndThePressPutsTheFeetOnIt) {
    Rig rig;
    Locomotion loco(Settings{}, Technique::PointTeleport);
    hmd::FrameInput in = frameAt(0);
    loco.update(in, rig);
    ASSERT_TRUE(loco.target().has_value());
    expectNear(loco.target()->feetWorld, kStep);
    expectNear(loco.target()->rayWorld.origin, {0.2, 0.3, 1.2});
    expectNear(loco.target()->rayWorld.direction, {0.0, 1.0, 0.0}, 1e-12);
    EXPECT_FALSE(loco.target()->onSurface);
    EXPECT_FALSE(loco.target()->clamped);
    EXPECT_EQ(rig.positionWorld, glm::dvec3(0.0));

    in.displayTimeNs = frameTime(1);
    in.head.pose.position = {0.3, 1.7, 0.5};  // the viewer stepped aside in the tracking space
    in.buttons[hmd::kRightHand].trigger = 1.0f;
    loco.update(in, rig);
    expectNear(feet(rig, loco, in.head.pose), {0.2, 0.3 + 4.0, 1.2});
    EXPECT_EQ(rig.headingDeg, 0.0);
    EXPECT_EQ(loco.vignette(), 0.0);
}

TEST(Teleport, TenPressesInTenSecondsLandAnalytically) {
    for (const double heading : {0.0, 90.0, 123.4}) {
        Rig rig;
        rig.positionWorld = {10.0, -20.0, 3.0};
        rig.headingDeg = heading;
        const Rig start = rig;
        Locomotion loco(Settings{}, Technique::PointTeleport);
        run(loco, rig, 901, 90.0, [](std::int64_t i, hmd::FrameInput& in) {
            // Pressed for 10 frames each second, starting at 0.5 s.
            if (i >= 45 && (i - 45) % 90 < 10) in.buttons[hmd::kRightHand].trigger = 1.0f;
        });
        const glm::dvec3 step = glm::angleAxis(glm::radians(heading), glm::dvec3(0, 0, 1)) * kStep;
        expectNear(rig.positionWorld, start.positionWorld + 10.0 * step);
        EXPECT_EQ(rig.headingDeg, heading);  // bit for bit
    }
}

TEST(Teleport, OnlyARisingEdgeTeleportsWithHysteresis) {
    Rig rig;
    Locomotion loco(Settings{}, Technique::PointTeleport);  // press 0.5, release 0.3
    const float pulls[] = {0.0f, 0.6f, 1.0f, 0.4f, 0.55f, 1.0f, 0.2f, 0.49f, 0.5f, 0.5f};
    std::int64_t i = 0;
    int teleports = 0;
    for (const float p : pulls) {
        hmd::FrameInput in = frameAt(frameTime(i++));
        in.buttons[hmd::kRightHand].trigger = p;
        const glm::dvec3 before = rig.positionWorld;
        loco.update(in, rig);
        if (rig.positionWorld != before) ++teleports;
    }
    EXPECT_EQ(teleports, 2);  // at 0.6 and at 0.5 after the release to 0.2
}

TEST(Teleport, PadPushesAndPullsTheCrossWithinLimits) {
    Rig rig;
    Locomotion loco(Settings{}, Technique::PointTeleport);  // 4 m, 4 m/s, 0.5..50
    std::int64_t next = run(loco, rig, 91, 90.0, [](std::int64_t, hmd::FrameInput& in) {
        in.buttons[hmd::kRightHand].axis = {0.0f, 1.0f};
    });
    EXPECT_NEAR(loco.targetDistanceM(), 8.0, 1e-9);
    expectNear(loco.target()->feetWorld, {0.2, 0.3 + 8.0, 1.2});
    next = run(
        loco, rig, 2000, 90.0,
        [](std::int64_t, hmd::FrameInput& in) {
            in.buttons[hmd::kRightHand].axis = {0.0f, 1.0f};
        },
        next);
    EXPECT_EQ(loco.targetDistanceM(), 50.0);
    run(
        loco, rig, 2000, 90.0,
        [](std::int64_t, hmd::FrameInput& in) {
            in.buttons[hmd::kRightHand].axis = {0.1f, -1.0f};  // y dominates: no turning
        },
        next);
    EXPECT_EQ(loco.targetDistanceM(), 0.5);
    EXPECT_EQ(rig.headingDeg, 0.0);
    EXPECT_EQ(rig.positionWorld, glm::dvec3(0.0));
}

TEST(Teleport, PadXTurnsAndTheTurnPivotsAboutTheHead) {
    Settings s;
    s.turnMode = TurnMode::Snap;
    Rig rig;
    Locomotion loco(s, Technique::PointTeleport);
    run(loco, rig, 30, 90.0, [](std::int64_t i, hmd::FrameInput& in) {
        if (i >= 10 && i < 20) in.buttons[hmd::kRightHand].axis = {0.9f, 0.2f};
    });
    EXPECT_NEAR(rig.headingDeg, 330.0, 1e-12);
    EXPECT_EQ(loco.targetDistanceM(), 4.0);
}

TEST(Teleport, FeetNeverLeaveTheBoundingBox) {
    Settings s;
    s.bounds.extend(glm::dvec3(-10.0, -10.0, 0.0));
    s.bounds.extend(glm::dvec3(10.0, 10.0, 5.0));
    s.maxTargetDistanceM = 40.0;
    for (const Technique tech : {Technique::PointTeleport, Technique::Dash}) {
        Rig rig;
        rig.headingDeg = 17.0;
        Locomotion loco(s, tech);
        std::mt19937 rng(7);
        std::uniform_real_distribution<double> angle(-180.0, 180.0);
        std::uniform_real_distribution<float> pad(-1.0f, 1.0f);
        glm::dquat aim{1.0, 0.0, 0.0, 0.0};
        glm::vec2 axis{0.0f};
        int clamped = 0;
        for (std::int64_t i = 0; i < 3000; ++i) {
            if (i % 30 == 0) {
                aim = test::yaw(angle(rng)) * test::pitch(angle(rng) / 2.0);
                axis = {0.0f, pad(rng)};
            }
            hmd::FrameInput in = frameAt(frameTime(i));
            in.controllers[hmd::kRightHand].pose.orientation = aim;
            in.buttons[hmd::kRightHand].axis = axis;
            in.buttons[hmd::kRightHand].trigger = (i % 30 == 25) ? 1.0f : 0.0f;
            loco.update(in, rig);
            const glm::dvec3 f = feet(rig, loco, in.head.pose);
            for (int a = 0; a < 3; ++a) {
                ASSERT_GE(f[a], s.bounds.min[a] - 1e-9) << i;
                ASSERT_LE(f[a], s.bounds.max[a] + 1e-9) << i;
            }
            if (loco.target()) {
                EXPECT_TRUE(s.bounds.contains(loco.target()->feetWorld));
                clamped += loco.target()->clamped ? 1 : 0;
            }
            ASSERT_EQ(rig.headingDeg, 17.0);
        }
        EXPECT_GT(clamped, 100);  // the test did reach past the box
    }
}

TEST(Teleport, UntrackedControllerShowsNoCrossAndDoesNotTeleport) {
    Rig rig;
    Locomotion loco(Settings{}, Technique::PointTeleport);
    run(loco, rig, 10, 90.0, [](std::int64_t i, hmd::FrameInput& in) {
        in.controllers[hmd::kRightHand].valid = false;
        in.buttons[hmd::kRightHand].trigger = (i % 2) ? 1.0f : 0.0f;
    });
    EXPECT_FALSE(loco.target().has_value());
    EXPECT_EQ(rig.positionWorld, glm::dvec3(0.0));
}

TEST(Teleport, SwitchingTechniqueWithTheTriggerHeldIsNoPress) {
    Rig rig;
    Locomotion loco(Settings{}, Technique::JoystickFlying);
    hmd::FrameInput in = frameAt(0);
    in.buttons[hmd::kRightHand].trigger = 1.0f;
    loco.update(in, rig);
    loco.setTechnique(Technique::PointTeleport);
    for (std::int64_t i = 1; i < 5; ++i) {
        in.displayTimeNs = frameTime(i);
        loco.update(in, rig);
    }
    EXPECT_EQ(rig.positionWorld, glm::dvec3(0.0));
    EXPECT_TRUE(loco.target().has_value());
}

TEST(Dash, GlidesAtConstantSpeedAndStopsExactlyOnTheCross) {
    Settings s;
    s.dashSpeedMps = 20.0;
    Rig rig;
    rig.positionWorld = {5e6, 5e6, 300.0};
    Locomotion loco(s, Technique::Dash);
    hmd::FrameInput in = frameAt(0);
    loco.update(in, rig);
    const glm::dvec3 from = rig.positionWorld;
    const glm::dvec3 to = from + kStep;
    in.displayTimeNs = frameTime(1);
    in.buttons[hmd::kRightHand].trigger = 1.0f;
    loco.update(in, rig);
    EXPECT_TRUE(loco.dashing());
    EXPECT_EQ(rig.positionWorld, from);  // the glide starts at the press
    EXPECT_EQ(loco.vignette(), 1.0);
    const double length = glm::length(kStep);
    std::int64_t i = 2;
    for (; loco.dashing(); ++i) {
        in.displayTimeNs = frameTime(i);
        loco.update(in, rig);
        const double t = static_cast<double>(frameTime(i) - frameTime(1)) * 1e-9;
        if (loco.dashing()) {
            EXPECT_NEAR(glm::length(rig.positionWorld - from), 20.0 * t, 1e-6);
            EXPECT_NEAR(glm::length(glm::cross(rig.positionWorld - from, kStep)), 0.0, 1e-6);
            EXPECT_EQ(loco.vignette(), 1.0);
            EXPECT_FALSE(loco.target().has_value());
        } else {
            EXPECT_GE(20.0 * t, length);
        }
        ASSERT_LT(i, 100);
    }
    EXPECT_EQ(rig.positionWorld, to);  // bit for bit
    EXPECT_EQ(i - 2, static_cast<std::int64_t>(std::ceil(length / 20.0 * 90.0)));
    // Stopped: nothing moves further.
    in.displayTimeNs = frameTime(i);
    loco.update(in, rig);
    EXPECT_EQ(rig.positionWorld, to);
    EXPECT_EQ(loco.vignette(), 0.0);
}

Rig dashWithNoise(bool noise) {
    Settings s;
    s.dashSpeedMps = 2.0;  // 4.47 m: about 2.2 s
    s.turnMode = TurnMode::Snap;
    Rig rig;
    Locomotion loco(s, Technique::Dash);
    run(loco, rig, 300, 90.0, [noise](std::int64_t i, hmd::FrameInput& in) {
        hmd::ControllerState& b = in.buttons[hmd::kRightHand];
        if (i == 5) b.trigger = 1.0f;
        if (noise && i > 5 && i < 200) {
            b.trigger = (i % 20 < 10) ? 1.0f : 0.0f;
            b.axis = (i % 40 < 20) ? glm::vec2(0.0f, 1.0f) : glm::vec2(1.0f, 0.0f);
            in.controllers[hmd::kRightHand].pose.orientation = test::yaw(static_cast<double>(i));
            in.desktop.leftStick = {1.0f, 1.0f};
        }
    });
    EXPECT_FALSE(loco.dashing());
    EXPECT_EQ(loco.targetDistanceM(), 4.0);
    return rig;
}

TEST(Dash, ControlsAreLockedUntilArrival) {
    const Rig quiet = dashWithNoise(false);
    const Rig noisy = dashWithNoise(true);
    EXPECT_TRUE(test::bitIdentical(quiet, noisy));
    expectNear(quiet.positionWorld, kStep);
    EXPECT_EQ(quiet.headingDeg, 0.0);
}

TEST(Dash, TenDashesEndWhereTenTeleportsEnd) {
    const auto tenPresses = [](Technique tech) {
        Rig rig;
        rig.headingDeg = 45.0;
        rig.scale = 2.0;
        Locomotion loco(Settings{}, tech);
        run(loco, rig, 901, 90.0, [](std::int64_t i, hmd::FrameInput& in) {
            if (i >= 45 && (i - 45) % 90 < 10) in.buttons[hmd::kRightHand].trigger = 1.0f;
        });
        EXPECT_FALSE(loco.dashing());
        return rig;
    };
    const Rig dash = tenPresses(Technique::Dash);
    const Rig teleport = tenPresses(Technique::PointTeleport);
    expectNear(dash.positionWorld, teleport.positionWorld, 1e-9);
    expectNear(teleport.positionWorld,
               10.0 * 2.0 * (glm::angleAxis(glm::radians(45.0), glm::dvec3(0, 0, 1)) * kStep));
    EXPECT_EQ(dash.headingDeg, 45.0);
}

TEST(Dash, SwitchingTechniqueStopsTheDash) {
    Settings s;
    s.dashSpeedMps = 1.0;
    Rig rig;
    Locomotion loco(s, Technique::Dash);
    run(loco, rig, 46, 90.0, [](std::int64_t i, hmd::FrameInput& in) {
        if (i == 1) in.buttons[hmd::kRightHand].trigger = 1.0f;
    });
    ASSERT_TRUE(loco.dashing());
    loco.setTechnique(Technique::RealWalking);
    EXPECT_FALSE(loco.dashing());
    const Rig stopped = rig;
    EXPECT_NEAR(glm::length(stopped.positionWorld), 44.0 / 90.0, 1e-9);
    run(loco, rig, 10, 90.0, nullptr, 46);
    EXPECT_TRUE(test::bitIdentical(rig, stopped));
}

}  // namespace
}  // namespace pcvr::locomotion
