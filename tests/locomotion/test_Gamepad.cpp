// Gamepad and keyboard: gaze-relative motion, altitude, turning, boost.

#include "tests/locomotion/Frames.h"

#include <gtest/gtest.h>

namespace pcvr::locomotion {
namespace {

using test::frameAt;
using test::headingDiff;
using test::kMm;
using test::run;

constexpr std::int64_t kTenSeconds = 901;  // frames 0..900 at 90 Hz: 10 s of held input

Rig startRig() {
    Rig rig;
    rig.positionWorld = {100.0, 200.0, 10.0};
    return rig;
}

glm::dvec3 moved(const Settings& s, const std::function<void(hmd::FrameInput&)>& edit,
                 Rig rig = startRig()) {
    Locomotion loco(s, Technique::Gamepad);
    const glm::dvec3 start = rig.positionWorld;
    run(loco, rig, kTenSeconds, 90.0, [&](std::int64_t, hmd::FrameInput& in) { edit(in); });
    return rig.positionWorld - start;
}

void expectNear(const glm::dvec3& a, const glm::dvec3& b, double eps = 1e-9) {
    EXPECT_NEAR(a.x, b.x, eps);
    EXPECT_NEAR(a.y, b.y, eps);
    EXPECT_NEAR(a.z, b.z, eps);
}

TEST(Gamepad, LeftStickMovesAlongGazeWithSpeedProportionalToTilt) {
    Settings s;  // walkSpeedMps 2
    expectNear(moved(s,
                     [](hmd::FrameInput& in) {
                         in.desktop.leftStick = {0.0f, 1.0f};
                     }),
               {0.0, 20.0, 0.0});
    expectNear(moved(s,
                     [](hmd::FrameInput& in) {
                         in.desktop.leftStick = {0.0f, 0.5f};
                     }),
               {0.0, 10.0, 0.0});
    expectNear(moved(s,
                     [](hmd::FrameInput& in) {
                         in.desktop.leftStick = {0.0f, -0.25f};
                     }),
               {0.0, -5.0, 0.0});
    expectNear(moved(s,
                     [](hmd::FrameInput& in) {
                         in.desktop.leftStick = {1.0f, 0.0f};
                     }),
               {20.0, 0.0, 0.0});
    // Beyond the unit circle (a square gate) the speed stays at full.
    const glm::dvec3 corner = moved(s, [](hmd::FrameInput& in) {
        in.desktop.leftStick = {1.0f, 1.0f};
    });
    EXPECT_NEAR(glm::length(corner), 20.0, 1e-9);
    EXPECT_EQ(moved(s, [](hmd::FrameInput&) {}), glm::dvec3(0.0));
}

TEST(Gamepad, GazeIsTheHeadsYawOnly) {
    Settings s;
    // Looking left (toward tracking -X, world -X at heading 0) and 40 degrees down: horizontal
    // motion at full speed, no change of altitude.
    expectNear(moved(s,
                     [](hmd::FrameInput& in) {
                         in.head.pose.orientation = test::yaw(90.0) * test::pitch(-40.0);
                         in.desktop.leftStick = {0.0f, 1.0f};
                     }),
               {-20.0, 0.0, 0.0});
    // Straight down: the top of the head gives the direction.
    expectNear(moved(s,
                     [](hmd::FrameInput& in) {
                         in.head.pose.orientation = test::yaw(-90.0) * test::pitch(-90.0);
                         in.desktop.leftStick = {0.0f, 1.0f};
                     }),
               {20.0, 0.0, 0.0});
}

TEST(Gamepad, RigHeadingTurnsTheMotion) {
    Rig rig = startRig();
    rig.headingDeg = 90.0;  // tracking forward is world -X
    expectNear(moved(
                   Settings{},
                   [](hmd::FrameInput& in) {
                       in.desktop.leftStick = {0.0f, 1.0f};
                   },
                   rig),
               {-20.0, 0.0, 0.0});
}

TEST(Gamepad, WasdMoveAtFullSpeedAndDiagonalsAreNotFaster) {
    Settings s;
    expectNear(moved(s, [](hmd::FrameInput& in) { in.desktop.keysDown = {"W"}; }),
               {0.0, 20.0, 0.0});
    expectNear(moved(s, [](hmd::FrameInput& in) { in.desktop.keysDown = {"A"}; }),
               {-20.0, 0.0, 0.0});
    expectNear(moved(s,
                     [](hmd::FrameInput& in) {
                         in.desktop.keysDown = {"S", "D"};
                     }),
               {20.0 / std::sqrt(2.0), -20.0 / std::sqrt(2.0), 0.0});
    // W and S cancel.
    EXPECT_EQ(moved(s,
                    [](hmd::FrameInput& in) {
                        in.desktop.keysDown = {"W", "S"};
                    }),
              glm::dvec3(0.0));
}

TEST(Gamepad, RightStickYAndUpDownKeysChangeAltitude) {
    Settings s;  // verticalSpeedMps 1.5
    expectNear(moved(s,
                     [](hmd::FrameInput& in) {
                         in.desktop.rightStick = {0.0f, 1.0f};
                     }),
               {0.0, 0.0, 15.0});
    expectNear(moved(s,
                     [](hmd::FrameInput& in) {
                         in.desktop.rightStick = {0.0f, -0.5f};
                     }),
               {0.0, 0.0, -7.5});
    expectNear(moved(s, [](hmd::FrameInput& in) { in.desktop.keysDown = {"UP"}; }),
               {0.0, 0.0, 15.0});
    expectNear(moved(s, [](hmd::FrameInput& in) { in.desktop.keysDown = {"DOWN"}; }),
               {0.0, 0.0, -15.0});
}

TEST(Gamepad, RightTriggerBoostsEveryMovementLinearly) {
    Settings s;  // boostFactor 4
    expectNear(moved(s,
                     [](hmd::FrameInput& in) {
                         in.desktop.leftStick = {0.0f, 1.0f};
                         in.desktop.rightStick = {0.0f, 1.0f};
                         in.desktop.rightTrigger = 1.0f;
                     }),
               {0.0, 80.0, 60.0});
    expectNear(moved(s,
                     [](hmd::FrameInput& in) {
                         in.desktop.leftStick = {0.0f, 1.0f};
                         in.desktop.rightTrigger = 0.5f;
                     }),
               {0.0, 50.0, 0.0});
    expectNear(moved(s,
                     [](hmd::FrameInput& in) {
                         in.desktop.keysDown = {"W", "LEFT_SHIFT"};
                     }),
               {0.0, 80.0, 0.0});
}

TEST(Gamepad, DeadzoneRescalesTiltLinearly) {
    Settings s;
    s.stickDeadzone = 0.2;
    EXPECT_EQ(moved(s,
                    [](hmd::FrameInput& in) {
                        in.desktop.leftStick = {0.0f, 0.15f};
                    }),
              glm::dvec3(0.0));
    expectNear(moved(s,
                     [](hmd::FrameInput& in) {
                         in.desktop.leftStick = {0.0f, 0.6f};
                     }),
               {0.0, 10.0, 0.0}, 1e-5);
}

TEST(Gamepad, SmoothTurningAtTheTurnRate) {
    Rig rig = startRig();
    Locomotion loco(Settings{}, Technique::Gamepad);  // 60 deg/s
    run(loco, rig, kTenSeconds, 90.0, [](std::int64_t, hmd::FrameInput& in) {
        in.desktop.rightStick = {1.0f, 0.0f};
    });
    EXPECT_NEAR(headingDiff(rig.headingDeg, -600.0), 0.0, 1e-9);
    EXPECT_GE(rig.headingDeg, 0.0);
    EXPECT_LT(rig.headingDeg, 360.0);
    // The head sits on the tracking origin's vertical: turning does not move the rig.
    EXPECT_NEAR(glm::length(rig.positionWorld - startRig().positionWorld), 0.0, 1e-9);

    Rig keys = startRig();
    Locomotion loco2(Settings{}, Technique::Gamepad);
    run(loco2, keys, 91, 90.0,
        [](std::int64_t, hmd::FrameInput& in) { in.desktop.keysDown = {"LEFT"}; });
    EXPECT_NEAR(headingDiff(keys.headingDeg, 60.0), 0.0, 1e-9);
}

TEST(Gamepad, SnapTurningFiresOncePerPush) {
    for (const double angle : {30.0, 45.0}) {
        Settings s;
        s.turnMode = TurnMode::Snap;
        s.snapAngleDeg = angle;
        Rig rig = startRig();
        Locomotion loco(s, Technique::Gamepad);
        // Three pushes to the right of 20 frames each, held; released in between.
        run(loco, rig, 120, 90.0, [](std::int64_t i, hmd::FrameInput& in) {
            if ((i / 20) % 2 == 0) in.desktop.rightStick = {1.0f, 0.0f};
        });
        EXPECT_NEAR(headingDiff(rig.headingDeg, -3.0 * angle), 0.0, 1e-9) << angle;
        // An arrow key tapped twice turns left twice.
        run(loco, rig, 4, 90.0, [](std::int64_t i, hmd::FrameInput& in) {
            if (i % 2 == 0) in.desktop.keysDown = {"LEFT"};
        });
        EXPECT_NEAR(headingDiff(rig.headingDeg, -1.0 * angle), 0.0, 1e-9) << angle;
        EXPECT_EQ(loco.vignette(), 0.0);
    }
}

TEST(Gamepad, TurningPivotsAboutTheHead) {
    Settings s;
    s.turnMode = TurnMode::Snap;
    s.snapAngleDeg = 45.0;
    Rig rig = startRig();
    rig.scale = 3.0;
    Locomotion loco(s, Technique::Gamepad);
    hmd::FrameInput in = frameAt(0);
    in.head.pose.position = {0.5, 1.7, -0.4};
    loco.update(in, rig);
    const glm::dvec3 before = rig.worldPoint(in.head.pose.position);
    in.displayTimeNs = test::frameTime(1);
    in.desktop.rightStick = {-1.0f, 0.0f};
    loco.update(in, rig);
    EXPECT_NEAR(rig.headingDeg, 45.0, 1e-12);
    const glm::dvec3 after = rig.worldPoint(in.head.pose.position);
    EXPECT_NEAR(glm::length(after - before), 0.0, 1e-12);
}

TEST(Gamepad, ControllersDoNotDriveTheGamepadTechnique) {
    Rig rig = startRig();
    Locomotion loco(Settings{}, Technique::Gamepad);
    run(loco, rig, 200, 90.0, [](std::int64_t i, hmd::FrameInput& in) {
        in.buttons[hmd::kRightHand].trigger = (i % 10 < 5) ? 1.0f : 0.0f;
        in.buttons[hmd::kRightHand].axis = {1.0f, 1.0f};
    });
    EXPECT_TRUE(test::bitIdentical(rig, startRig()));
}

}  // namespace
}  // namespace pcvr::locomotion
