// Comfort: vignette strength, height calibration; settings validation and technique names.

#include "tests/locomotion/Frames.h"

#include <gtest/gtest.h>

namespace pcvr::locomotion {
namespace {

using test::frameAt;
using test::frameTime;
using test::run;

double vignetteAfter(const Settings& s, Technique tech,
                     const std::function<void(hmd::FrameInput&)>& edit) {
    Rig rig;
    Locomotion loco(s, tech);
    run(loco, rig, 10, 90.0, [&](std::int64_t, hmd::FrameInput& in) { edit(in); });
    return loco.vignette();
}

TEST(Vignette, RampsWithSpeedAndTurnRate) {
    Settings s;  // 0.5..4 m/s, 10..90 deg/s
    EXPECT_EQ(vignetteAfter(s, Technique::Gamepad, [](hmd::FrameInput&) {}), 0.0);
    EXPECT_NEAR(vignetteAfter(s, Technique::Gamepad,
                              [](hmd::FrameInput& in) {
                                  in.desktop.leftStick = {0.0f, 1.0f};
                              }),
                (2.0 - 0.5) / 3.5, 1e-12);
    EXPECT_EQ(vignetteAfter(s, Technique::Gamepad,
                            [](hmd::FrameInput& in) {
                                in.desktop.leftStick = {0.0f, 0.2f};
                            }),
              0.0);
    EXPECT_EQ(vignetteAfter(s, Technique::Gamepad,
                            [](hmd::FrameInput& in) {
                                in.desktop.leftStick = {0.0f, 1.0f};
                                in.desktop.rightTrigger = 1.0f;
                            }),
              1.0);
    EXPECT_NEAR(vignetteAfter(s, Technique::Gamepad,
                              [](hmd::FrameInput& in) {
                                  in.desktop.rightStick = {0.75f, 0.0f};
                              }),
                (45.0 - 10.0) / 80.0, 1e-12);
    EXPECT_NEAR(
        vignetteAfter(s, Technique::JoystickFlying,
                      [](hmd::FrameInput& in) { in.buttons[hmd::kRightHand].trigger = 0.5f; }),
        (2.0 - 0.5) / 3.5, 1e-12);
    EXPECT_EQ(vignetteAfter(s, Technique::RealWalking,
                            [](hmd::FrameInput& in) {
                                in.desktop.leftStick = {0.0f, 1.0f};
                            }),
              0.0);
    s.vignetteEnabled = false;
    EXPECT_EQ(vignetteAfter(s, Technique::Gamepad,
                            [](hmd::FrameInput& in) {
                                in.desktop.leftStick = {0.0f, 1.0f};
                                in.desktop.rightTrigger = 1.0f;
                            }),
              0.0);
}

TEST(Vignette, SpeedIsInTrackingUnitsSoScaleDoesNotChangeIt) {
    Rig rig;
    rig.scale = 25.0;
    Locomotion loco(Settings{}, Technique::Gamepad);
    run(loco, rig, 10, 90.0, [](std::int64_t, hmd::FrameInput& in) {
        in.desktop.leftStick = {0.0f, 1.0f};
    });
    EXPECT_NEAR(loco.vignette(), (2.0 - 0.5) / 3.5, 1e-12);
}

TEST(HeightCalibration, SeatedAndStandingPutTheEyeAtTheSetHeight) {
    struct Case {
        HeightMode mode;
        double headY;
        double eye;
    };
    for (const Case c : {Case{HeightMode::Seated, 1.1, 1.2}, Case{HeightMode::Standing, 1.5, 1.7},
                         Case{HeightMode::Seated, 0.0, 1.2}}) {
        Settings s;
        s.heightMode = c.mode;
        Rig rig;
        rig.positionWorld = {10.0, 20.0, 100.0};
        rig.scale = 2.0;
        rig.headingDeg = 33.0;
        Locomotion loco(s, Technique::RealWalking);
        hmd::FrameInput in = frameAt(0);
        in.head.valid = false;  // calibration waits for a tracked head
        loco.update(in, rig);
        EXPECT_EQ(rig.positionWorld.z, 100.0);
        in.head.valid = true;
        in.head.pose.position.y = c.headY;
        in.displayTimeNs = frameTime(1);
        loco.update(in, rig);
        EXPECT_NEAR(loco.heightOffsetM(), c.eye - c.headY, 1e-12);
        // The virtual floor is where the rig stood; the eye is c.eye tracking metres above it.
        EXPECT_NEAR(rig.worldPoint(in.head.pose.position).z - 100.0, c.eye * 2.0, 1e-12);
        EXPECT_EQ(rig.positionWorld.x, 10.0);
        EXPECT_EQ(rig.positionWorld.y, 20.0);

        // Crouching afterwards lowers the eye: the offset stays.
        in.head.pose.position.y = c.headY - 0.5;
        in.displayTimeNs = frameTime(2);
        const Rig calibrated = rig;
        loco.update(in, rig);
        EXPECT_TRUE(test::bitIdentical(rig, calibrated));
        // Recalibrating takes the new head height.
        loco.recalibrateHeight();
        in.displayTimeNs = frameTime(3);
        loco.update(in, rig);
        EXPECT_NEAR(rig.worldPoint(in.head.pose.position).z - 100.0, c.eye * 2.0, 1e-12);
        // Back to the tracked floor: the offset goes away.
        Settings tracked = s;
        tracked.heightMode = HeightMode::Tracked;
        loco.setSettings(tracked);
        in.displayTimeNs = frameTime(4);
        loco.update(in, rig);
        EXPECT_EQ(loco.heightOffsetM(), 0.0);
        EXPECT_NEAR(rig.positionWorld.z, 100.0, 1e-12);
    }
}

TEST(HeightCalibration, TeleportPutsTheVirtualFloorOnTheCross) {
    Settings s;
    s.heightMode = HeightMode::Seated;  // eye 1.2
    Rig rig;
    Locomotion loco(s, Technique::PointTeleport);
    hmd::FrameInput in = frameAt(0);
    in.head.pose.position.y = 1.0;
    loco.update(in, rig);
    const glm::dvec3 cross = loco.target()->feetWorld;
    in.displayTimeNs = frameTime(1);
    in.buttons[hmd::kRightHand].trigger = 1.0f;
    loco.update(in, rig);
    EXPECT_NEAR(rig.worldPoint(in.head.pose.position).z, cross.z + 1.2, 1e-12);
}

TEST(Settings, DefaultsAreValidAndBadValuesNameTheKey) {
    EXPECT_TRUE(validateSettings(Settings{}, "s.json").ok());
    const auto message = [](auto change) {
        Settings s;
        change(s);
        const Status st = validateSettings(s, "s.json");
        return st.ok() ? std::string("ok") : st.error().message();
    };
    EXPECT_EQ(message([](Settings& s) { s.walkSpeedMps = -1.0; }),
              "s.json: locomotion.walk_speed_mps: must be a number >= 0");
    EXPECT_EQ(message([](Settings& s) { s.boostFactor = 0.5; }),
              "s.json: locomotion.boost_factor: must be a number >= 1");
    EXPECT_EQ(message([](Settings& s) { s.snapAngleDeg = 0.0; }),
              "s.json: locomotion.snap_angle_deg: must be within (0, 180]");
    EXPECT_EQ(message([](Settings& s) { s.dashSpeedMps = std::nan(""); }),
              "s.json: locomotion.dash_speed_mps: must be a positive number");
    EXPECT_EQ(message([](Settings& s) { s.targetDistanceM = 100.0; }),
              "s.json: locomotion.target_distance_m: must be within the min and max target "
              "distances");
    EXPECT_EQ(message([](Settings& s) { s.triggerReleaseLevel = 0.6; }),
              "s.json: locomotion.trigger_press_level: needs 0 <= trigger_release_level < "
              "trigger_press_level <= 1");
    EXPECT_EQ(message([](Settings& s) { s.rayHand = 2; }),
              "s.json: locomotion.ray_hand: must be left or right");
    EXPECT_EQ(message([](Settings& s) { s.vignetteFullMps = 0.1; }),
              "s.json: locomotion.vignette_full_mps: must be above vignette_start_mps");
    EXPECT_EQ(message([](Settings& s) { s.bounds.extend(glm::dvec3(0.0, 0.0, 1.0 / 0.0)); }),
              "s.json: locomotion.bounds: must be finite");
}

TEST(Techniques, NamesRoundTrip) {
    for (const Technique t : allTechniques()) EXPECT_EQ(techniqueFromName(techniqueName(t)), t);
    EXPECT_EQ(allTechniques().size(), 5u);
    EXPECT_EQ(techniqueFromName("teleport"), Technique::PointTeleport);
    EXPECT_FALSE(techniqueFromName("swim").has_value());
}

}  // namespace
}  // namespace pcvr::locomotion
