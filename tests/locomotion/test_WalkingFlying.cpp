// Real walking (the rig stays, the head moves the viewer) and joystick flying.

#include "tests/locomotion/Frames.h"

#include <gtest/gtest.h>

namespace pcvr::locomotion {
namespace {

using test::frameAt;
using test::kMm;
using test::run;

constexpr std::int64_t kTenSeconds = 901;

void expectNear(const glm::dvec3& a, const glm::dvec3& b, double eps = 1e-9) {
    EXPECT_NEAR(a.x, b.x, eps);
    EXPECT_NEAR(a.y, b.y, eps);
    EXPECT_NEAR(a.z, b.z, eps);
}

TEST(RealWalking, RigStaysFixedAndTheHeadMovesTheViewerOneToOne) {
    Rig start;
    start.positionWorld = {637200.0, 851200.0, 420.0};
    start.headingDeg = 90.0;
    start.scale = 2.0;
    Rig rig = start;
    Locomotion loco(Settings{}, Technique::RealWalking);
    // Walk 3 m forward, bow, crouch and lie down, while every button and stick is busy.
    run(loco, rig, kTenSeconds, 90.0, [](std::int64_t i, hmd::FrameInput& in) {
        const double t = static_cast<double>(i) / 90.0;
        const double walked = std::min(t, 3.0);
        double height = 1.7;
        glm::dquat look{1.0, 0.0, 0.0, 0.0};
        if (t > 4.0) look = test::pitch(-60.0);  // bowing
        if (t > 6.0) height = 0.9;               // crouching
        if (t > 8.0) {                           // lying on the back, looking up
            height = 0.2;
            look = test::pitch(90.0);
        }
        in.head.pose = Pose{{0.0, height, -walked}, look};
        in.buttons[hmd::kRightHand].trigger = 1.0f;
        in.buttons[hmd::kRightHand].axis = {0.3f, -1.0f};
        in.desktop.leftStick = {0.0f, 1.0f};
        in.desktop.keysDown = {"W", "LEFT"};
    });
    EXPECT_TRUE(test::bitIdentical(rig, start));

    // Where the viewer is: the rig maps the last head pose (3 m forward, lying at 0.2 m) through
    // heading 90 (tracking forward is world -X) and scale 2.
    const Pose head = rig.worldPose(Pose{{0.0, 0.2, -3.0}, test::pitch(90.0)});
    expectNear(head.position - start.positionWorld, {-6.0, 0.0, 0.4});
    // Lying on the back: the face looks straight up, world +Z.
    expectNear(head.forward(), {0.0, 0.0, 1.0}, 1e-12);
}

glm::dvec3 flown(const Settings& s, const std::function<void(std::int64_t, hmd::FrameInput&)>& edit,
                 Rig rig = Rig{}, std::int64_t frames = kTenSeconds) {
    Locomotion loco(s, Technique::JoystickFlying);
    const glm::dvec3 start = rig.positionWorld;
    run(loco, rig, frames, 90.0, edit);
    return rig.positionWorld - start;
}

TEST(JoystickFlying, TriggerFliesAlongTheRay) {
    // Pointing 30 degrees up: tracking (0, sin 30, -cos 30) is world (0, cos 30, sin 30).
    const glm::dvec3 d = flown(Settings{}, [](std::int64_t, hmd::FrameInput& in) {
        in.controllers[hmd::kRightHand].pose.orientation = test::pitch(30.0);
        in.buttons[hmd::kRightHand].trigger = 1.0f;
    });
    expectNear(d, {0.0, 40.0 * std::cos(glm::radians(30.0)), 40.0 * std::sin(glm::radians(30.0))});
}

TEST(JoystickFlying, SpeedIsExactlyLinearInTheTriggerPull) {
    Settings s;
    s.flySpeedMps = 3.0;
    for (int k = 1; k <= 10; ++k) {
        const float pull = 0.1f * static_cast<float>(k);
        const glm::dvec3 d = flown(s, [pull](std::int64_t, hmd::FrameInput& in) {
            in.buttons[hmd::kRightHand].trigger = pull;
        });
        EXPECT_NEAR(d.y, 30.0 * static_cast<double>(pull), 1e-12) << pull;
        EXPECT_NEAR(d.x, 0.0, 1e-12);
        EXPECT_NEAR(d.z, 0.0, 1e-12);
    }
}

TEST(JoystickFlying, ChangesOfSpeedAndDirectionApplyAtOnce) {
    Rig rig;
    Locomotion loco(Settings{}, Technique::JoystickFlying);  // 4 m/s at full pull
    std::vector<glm::dvec3> at;
    for (std::int64_t i = 0; i <= 271; ++i) {
        hmd::FrameInput in = frameAt(test::frameTime(i));
        hmd::ControllerState& b = in.buttons[hmd::kRightHand];
        if (i < 90)
            b.trigger = 1.0f;
        else if (i < 180)
            b.trigger = 0.25f;
        else if (i < 270) {
            b.trigger = 1.0f;
            in.controllers[hmd::kRightHand].pose.orientation = test::yaw(90.0);
        }
        loco.update(in, rig);
        at.push_back(rig.positionWorld);
    }
    expectNear(at[90], {0.0, 4.0, 0.0});
    expectNear(at[180], {0.0, 5.0, 0.0});
    expectNear(at[270], {-4.0, 5.0, 0.0});
    expectNear(at[271], at[270]);  // released: stops at once
    // No ramp: the first frame after each change already moves at the new speed.
    const double frame = 1.0 / 90.0;
    const double dt91 = static_cast<double>(test::frameTime(91) - test::frameTime(90)) * 1e-9;
    EXPECT_NEAR(at[91].y - at[90].y, 1.0 * dt91, 1e-12);
    EXPECT_NEAR(glm::length(at[181] - at[180]), 4.0 * frame, 1e-9);
    EXPECT_NEAR(at[181].x - at[180].x, -4.0 * frame, 1e-9);
}

TEST(JoystickFlying, PadMovesBackwardAndSidewaysLinearInItsRadius) {
    Settings s;  // flyPadSpeedMps 2
    expectNear(flown(s,
                     [](std::int64_t, hmd::FrameInput& in) {
                         in.buttons[hmd::kRightHand].axis = {0.0f, -1.0f};
                     }),
               {0.0, -20.0, 0.0});
    expectNear(flown(s,
                     [](std::int64_t, hmd::FrameInput& in) {
                         in.buttons[hmd::kRightHand].axis = {0.5f, 0.0f};
                     }),
               {10.0, 0.0, 0.0});
    // Sideways stays horizontal while the ray points 60 degrees up.
    expectNear(flown(s,
                     [](std::int64_t, hmd::FrameInput& in) {
                         in.controllers[hmd::kRightHand].pose.orientation = test::pitch(60.0);
                         in.buttons[hmd::kRightHand].axis = {-1.0f, 0.0f};
                     }),
               {-20.0, 0.0, 0.0});
    // Straight up: sideways is the controller's own right (here turned to face tracking -X,
    // so its right is tracking -Z, world +Y).
    expectNear(flown(s,
                     [](std::int64_t, hmd::FrameInput& in) {
                         in.controllers[hmd::kRightHand].pose.orientation =
                             test::yaw(90.0) * test::pitch(90.0);
                         in.buttons[hmd::kRightHand].axis = {1.0f, 0.0f};
                     }),
               {0.0, 20.0, 0.0});
    // Trigger forward and pad backward at the same speed cancel.
    s.flySpeedMps = 2.0;
    EXPECT_NEAR(glm::length(flown(s,
                                  [](std::int64_t, hmd::FrameInput& in) {
                                      in.buttons[hmd::kRightHand].trigger = 1.0f;
                                      in.buttons[hmd::kRightHand].axis = {0.0f, -1.0f};
                                  })),
                0.0, 1e-12);
}

TEST(JoystickFlying, LeftHandAndLostTracking) {
    Settings s;
    s.rayHand = hmd::kLeftHand;
    expectNear(
        flown(
            s,
            [](std::int64_t, hmd::FrameInput& in) {
                in.controllers[hmd::kLeftHand] = {Pose{{-0.2, 1.2, -0.3}, test::yaw(-90.0)}, true};
                in.buttons[hmd::kLeftHand].trigger = 1.0f;
                in.buttons[hmd::kRightHand].trigger = 1.0f;  // the other hand does nothing
            }),
        {40.0, 0.0, 0.0});
    // An untracked controller moves nothing, whatever its buttons say.
    EXPECT_EQ(flown(Settings{},
                    [](std::int64_t, hmd::FrameInput& in) {
                        in.controllers[hmd::kRightHand].valid = false;
                        in.buttons[hmd::kRightHand].trigger = 1.0f;
                    }),
              glm::dvec3(0.0));
}

}  // namespace
}  // namespace pcvr::locomotion
