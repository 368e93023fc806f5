// Idling, irregular frame times, rig scale and large coordinates.

#include "tests/locomotion/Frames.h"

#include <gtest/gtest.h>

#include <random>

namespace pcvr::locomotion {
namespace {

using test::frameAt;
using test::frameTime;
using test::run;

void expectNear(const glm::dvec3& a, const glm::dvec3& b, double eps) {
    EXPECT_NEAR(a.x, b.x, eps);
    EXPECT_NEAR(a.y, b.y, eps);
    EXPECT_NEAR(a.z, b.z, eps);
}

TEST(Idle, AnHourAt90HzLeavesTheRigBitIdentical) {
    Rig start;
    start.positionWorld = {5e6 + 0.123456789, 5e6 - 0.987654321, 312.5};
    start.headingDeg = 33.3;
    start.scale = 3.0;
    for (const Technique tech : allTechniques()) {
        for (const TurnMode mode : {TurnMode::Smooth, TurnMode::Snap}) {
            Settings s;
            s.turnMode = mode;
            Rig rig = start;
            Locomotion loco(s, tech);
            run(loco, rig, 3600 * 90 + 1, 90.0, nullptr);
            EXPECT_TRUE(test::bitIdentical(rig, start)) << techniqueName(tech);
            EXPECT_EQ(loco.vignette(), 0.0);
        }
    }
}

/** Frame times from 0 to exactly endNs in random steps of 2..30 ms. */
std::vector<TimeNs> irregularTimes(TimeNs endNs, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<TimeNs> step(2'000'000, 30'000'000);
    std::vector<TimeNs> t{0};
    while (t.back() < endNs) t.push_back(std::min(endNs, t.back() + step(rng)));
    return t;
}

Rig runTimes(Technique tech, const Rig& start, const std::vector<TimeNs>& times,
             const std::function<void(hmd::FrameInput&)>& edit) {
    Rig rig = start;
    Locomotion loco(Settings{}, tech);
    for (const TimeNs t : times) {
        hmd::FrameInput in = frameAt(t);
        edit(in);
        loco.update(in, rig);
    }
    return rig;
}

std::vector<TimeNs> regularTimes(TimeNs endNs, double hz) {
    std::vector<TimeNs> t;
    for (std::int64_t i = 0; frameTime(i, hz) <= endNs; ++i) t.push_back(frameTime(i, hz));
    return t;
}

TEST(FrameTimes, IrregularSamplesGiveTheSameConstantVelocityMotion) {
    const auto gamepad = [](hmd::FrameInput& in) {
        in.head.pose.orientation = test::yaw(20.0) * test::pitch(-10.0);
        in.desktop.leftStick = {0.3f, 0.8f};
        in.desktop.rightStick = {0.0f, 0.4f};
    };
    const auto flying = [](hmd::FrameInput& in) {
        in.controllers[hmd::kRightHand].pose.orientation = test::yaw(-35.0) * test::pitch(25.0);
        in.buttons[hmd::kRightHand].trigger = 0.7f;
        in.buttons[hmd::kRightHand].axis = {0.2f, -0.1f};
    };
    Rig start;
    start.positionWorld = {5e6, 5e6, 250.0};
    start.headingDeg = 71.0;
    const TimeNs end = 10'000'000'000;
    for (const auto& [tech, edit] :
         {std::pair{Technique::Gamepad, std::function<void(hmd::FrameInput&)>(gamepad)},
          std::pair{Technique::JoystickFlying, std::function<void(hmd::FrameInput&)>(flying)}}) {
        const Rig at90 = runTimes(tech, start, regularTimes(end, 90.0), edit);
        const Rig at120 = runTimes(tech, start, regularTimes(end, 120.0), edit);
        EXPECT_GT(glm::length(at90.positionWorld - start.positionWorld), 10.0);
        for (unsigned seed = 1; seed <= 3; ++seed) {
            const Rig odd = runTimes(tech, start, irregularTimes(end, seed), edit);
            expectNear(odd.positionWorld, at90.positionWorld, 1e-6);
            EXPECT_EQ(odd.headingDeg, at90.headingDeg);
        }
        expectNear(at120.positionWorld, at90.positionWorld, 1e-6);
    }
    // The dash, timed from its start, arrives at the same place on any frame times.
    const auto dash = [](hmd::FrameInput& in) {
        in.buttons[hmd::kRightHand].trigger = in.displayTimeNs > 0 ? 1.0f : 0.0f;
    };
    const Rig dash90 = runTimes(Technique::Dash, start, regularTimes(end, 90.0), dash);
    const Rig dashOdd = runTimes(Technique::Dash, start, irregularTimes(end, 9), dash);
    EXPECT_EQ(dash90.positionWorld, dashOdd.positionWorld);
}

TEST(FrameTimes, RepeatedAndBackwardTimesMoveNothingAndStallsAreCapped) {
    Rig rig;
    Locomotion loco(Settings{}, Technique::Gamepad);  // 2 m/s, maxStepS 0.25
    const auto at = [&](TimeNs t) {
        hmd::FrameInput in = frameAt(t);
        in.desktop.leftStick = {0.0f, 1.0f};
        loco.update(in, rig);
        return rig.positionWorld.y;
    };
    EXPECT_EQ(at(0), 0.0);
    EXPECT_NEAR(at(100'000'000), 0.2, 1e-12);
    EXPECT_NEAR(at(100'000'000), 0.2, 1e-12);
    EXPECT_NEAR(at(50'000'000), 0.2, 1e-12);
    EXPECT_NEAR(at(200'000'000), 0.4, 1e-12);    // from the latest time, 0.1 s
    EXPECT_NEAR(at(5'200'000'000), 0.9, 1e-12);  // a 5 s stall counts 0.25 s
}

/** Motion in tracking metres for a technique and an edit, at a given rig. */
glm::dvec3 trackingDisplacement(Technique tech, const Rig& start,
                                const std::function<void(std::int64_t, hmd::FrameInput&)>& edit) {
    Rig rig = start;
    Locomotion loco(Settings{}, tech);
    run(loco, rig, 901, 90.0, edit);
    EXPECT_EQ(rig.headingDeg, start.headingDeg);
    const glm::dquat unturn =
        glm::angleAxis(glm::radians(-start.headingDeg), glm::dvec3(0.0, 0.0, 1.0));
    return unturn * (rig.positionWorld - start.positionWorld) / start.scale;
}

TEST(RigScale, SpeedsAreTrackingMetresSoAGiantCoversScaleTimesTheWorld) {
    const std::vector<std::pair<Technique, std::function<void(std::int64_t, hmd::FrameInput&)>>>
        cases{
            {Technique::Gamepad,
             [](std::int64_t, hmd::FrameInput& in) {
                 in.desktop.leftStick = {0.5f, 1.0f};
             }},
            {Technique::JoystickFlying,
             [](std::int64_t, hmd::FrameInput& in) {
                 in.controllers[hmd::kRightHand].pose.orientation = test::pitch(20.0);
                 in.buttons[hmd::kRightHand].trigger = 1.0f;
             }},
            {Technique::PointTeleport,
             [](std::int64_t i, hmd::FrameInput& in) {
                 in.buttons[hmd::kRightHand].trigger = (i % 90 == 45) ? 1.0f : 0.0f;
             }},
            {Technique::Dash,
             [](std::int64_t i, hmd::FrameInput& in) {
                 in.buttons[hmd::kRightHand].trigger = (i % 90 == 45) ? 1.0f : 0.0f;
             }},
        };
    Rig unit;
    for (const auto& [tech, edit] : cases) {
        const glm::dvec3 reference = trackingDisplacement(tech, unit, edit);
        EXPECT_GT(glm::length(reference), 10.0) << techniqueName(tech);
        for (const double scale : {0.01, 10.0, 1000.0}) {
            for (const glm::dvec3 origin :
                 {glm::dvec3(0.0), glm::dvec3(5e6, 5e6, 400.0), glm::dvec3(-5e6, 5e6, -100.0)}) {
                Rig rig;
                rig.positionWorld = origin;
                rig.scale = scale;
                rig.headingDeg = 250.0;
                const glm::dvec3 d = trackingDisplacement(tech, rig, edit);
                // 1 mm in the world, expressed in tracking metres.
                expectNear(d, reference, 1e-3 / scale);
            }
        }
    }
}

}  // namespace
}  // namespace pcvr::locomotion
