// The tools stepped frame by frame from controller input, with an analytic picker: which
// button does what, and measurements that do not depend on the rig's scale.

#include "interaction/Tools.h"

#include <gtest/gtest.h>

#include <glm/gtc/quaternion.hpp>

#include <cmath>

namespace pcvr::interaction {
namespace {

/** The plane z = heightM, seen from either side; hits beyond maxDistanceM miss. */
class PlanePicker final : public Picker {
  public:
    explicit PlanePicker(double heightM) : mHeightM(heightM) {}
    std::optional<glm::dvec3> pick(const PickRequest& r) override {
        requests.push_back(r);
        if (std::abs(r.rayWorld.direction.z) < 1e-12) return std::nullopt;
        const double t = (mHeightM - r.rayWorld.origin.z) / r.rayWorld.direction.z;
        if (t <= 0.0 || t > r.maxDistanceM) return std::nullopt;
        return r.rayWorld.origin + r.rayWorld.direction * t;
    }
    std::vector<PickRequest> requests;

  private:
    double mHeightM;
};

/** Drives Tools frame by frame. The tool hand is the left one. */
struct Driver {
    Tools tools;
    Rig rig;
    PlanePicker picker{0.0};
    hmd::FrameInput in;
    std::int64_t frame = 0;

    explicit Driver(ToolSettings s = {}, Rig r = {}) : tools(s), rig(r) {
        in.head = {Pose{{0, 1.7, 0}}, true};
        in.controllers[0] = {Pose{{-0.2, 1.2, -0.3}}, true};
        in.controllers[1] = {Pose{{0.2, 1.2, -0.3}}, true};
    }
    void step() {
        in.frameIndex = frame;
        in.displayTimeNs = frame * 11'111'111;
        ++frame;
        tools.update(in, rig, &picker);
    }
    /** Aims the left controller from where it is at a world point. */
    void aim(const glm::dvec3& world) {
        const Pose w = rig.worldFromTracking();
        const glm::dvec3 target = glm::inverse(w.orientation) * (world - w.position) / rig.scale;
        const glm::dvec3 dir = glm::normalize(target - in.controllers[0].pose.position);
        in.controllers[0].pose.orientation = glm::quatLookAtRH(dir, glm::dvec3(0, 0, 1));
    }
    void pull() {
        in.buttons[0].trigger = 1.0f;
        step();
        in.buttons[0].trigger = 0.0f;
        step();
    }
    void pick(const glm::dvec3& world) {
        aim(world);
        pull();
    }
    void press(bool hmd::ControllerState::*button, int hand) {
        in.buttons[hand].*button = true;
        step();
        in.buttons[hand].*button = false;
        step();
    }
};

const glm::dvec3 kBase(5e6, 5e6, 0.0);

TEST(Tools, NamesRoundTrip) {
    for (Tool t : {Tool::None, Tool::Measure, Tool::Tape, Tool::Transform, Tool::Lens})
        EXPECT_EQ(toolFromName(toolName(t)), t);
    for (LensShape l : {LensShape::Sphere, LensShape::Box, LensShape::Cone})
        EXPECT_EQ(lensShapeFromName(lensShapeName(l)), l);
    EXPECT_FALSE(lensShapeFromName("cylinder"));
    EXPECT_FALSE(toolFromName("ruler"));
    for (MeasureMode m : {MeasureMode::Distance, MeasureMode::Area})
        EXPECT_EQ(measureModeFromName(measureModeName(m)), m);
}

TEST(Tools, DistanceModeMakesASegmentOfEveryTwoPicks) {
    Rig rig;
    rig.positionWorld = kBase + glm::dvec3(0, 0, 0);
    Driver d({}, rig);
    d.pick(kBase + glm::dvec3(1, 2, 0));
    ASSERT_TRUE(d.tools.current());
    EXPECT_TRUE(d.tools.measurements().empty());  // one point measures nothing yet
    d.pick(kBase + glm::dvec3(4, 6, 0));
    ASSERT_EQ(d.tools.ended().size(), 1u);
    EXPECT_NEAR(d.tools.ended()[0].lengthM, 5.0, 5e-9);
    d.pick(kBase + glm::dvec3(0, 3, 0));  // a third starts a new segment
    ASSERT_TRUE(d.tools.current());
    EXPECT_EQ(d.tools.current()->points.size(), 1u);
    d.pick(kBase + glm::dvec3(0, 1, 0));
    ASSERT_EQ(d.tools.ended().size(), 2u);
    EXPECT_NEAR(d.tools.ended()[1].lengthM, 2.0, 2e-9);
    EXPECT_EQ(d.tools.picks(), 4);
    EXPECT_EQ(d.picker.requests.size(), 4u);
}

TEST(Tools, HoldingTheTriggerPicksOnce) {
    Driver d;
    d.aim({1, 2, 0});
    d.in.buttons[0].trigger = 0.9f;
    for (int i = 0; i < 10; ++i) d.step();
    d.in.buttons[0].trigger = 0.4f;  // between release and press level: still held
    d.step();
    d.in.buttons[0].trigger = 0.9f;
    d.step();
    EXPECT_EQ(d.tools.picks(), 1);
}

TEST(Tools, NothingHitAddsNothing) {
    Driver d;
    d.in.controllers[0].pose.orientation = glm::quatLookAtRH(glm::dvec3(0, 1, 0), {0, 0, 1});
    d.pull();  // along the horizon: the plane is never met
    EXPECT_EQ(d.tools.picks(), 1);
    EXPECT_EQ(d.tools.misses(), 1);
    EXPECT_FALSE(d.tools.current());
    EXPECT_FALSE(d.tools.lastPick());
    // The other hand's trigger is locomotion's, never the tool's.
    d.in.buttons[1].trigger = 1.0f;
    d.step();
    EXPECT_EQ(d.tools.picks(), 1);
}

TEST(Tools, AreaModeGripsEndAndDelete) {
    ToolSettings s;
    s.measureMode = MeasureMode::Area;
    Rig rig;
    rig.positionWorld = kBase;
    Driver d(s, rig);
    const glm::dvec3 square[4] = {{-2, 2, 0}, {2, 2, 0}, {2, 6, 0}, {-2, 6, 0}};
    for (int i = 0; i < 3; ++i) d.pick(kBase + square[i]);
    ASSERT_TRUE(d.tools.current());
    EXPECT_NEAR(d.tools.current()->areaM2, 8.0, 8e-9);  // re-triangulated after each pick
    d.pick(kBase + square[3]);
    EXPECT_NEAR(d.tools.current()->areaM2, 16.0, 16e-9);
    EXPECT_EQ(d.tools.measurements().size(), 1u);
    d.press(&hmd::ControllerState::grip, hmd::kLeftHand);  // ends it, keeps it
    EXPECT_FALSE(d.tools.current());
    ASSERT_EQ(d.tools.ended().size(), 1u);
    for (int i = 0; i < 3; ++i) d.pick(kBase + square[i] + glm::dvec3(10, 0, 0));
    EXPECT_EQ(d.tools.measurements().size(), 2u);
    d.press(&hmd::ControllerState::grip, hmd::kRightHand);  // deletes the one under way
    EXPECT_FALSE(d.tools.current());
    EXPECT_EQ(d.tools.measurements().size(), 1u);
    d.press(&hmd::ControllerState::grip, hmd::kRightHand);  // then the ended ones, last first
    EXPECT_TRUE(d.tools.measurements().empty());
    d.press(&hmd::ControllerState::grip, hmd::kRightHand);  // nothing left: nothing happens
    EXPECT_TRUE(d.tools.measurements().empty());
}

TEST(Tools, ButtonsSwitchToolModeAndTriangulation) {
    Driver d;
    d.press(&hmd::ControllerState::a, hmd::kLeftHand);
    EXPECT_EQ(d.tools.settings().measureMode, MeasureMode::Area);
    d.press(&hmd::ControllerState::b, hmd::kLeftHand);
    EXPECT_EQ(d.tools.settings().triangulation, Triangulation::BowyerWatson);
    d.press(&hmd::ControllerState::menu, hmd::kLeftHand);
    EXPECT_EQ(d.tools.settings().tool, Tool::Tape);
    d.press(&hmd::ControllerState::menu, hmd::kLeftHand);
    EXPECT_EQ(d.tools.settings().tool, Tool::Transform);
    d.press(&hmd::ControllerState::menu, hmd::kLeftHand);
    EXPECT_EQ(d.tools.settings().tool, Tool::Lens);
    d.press(&hmd::ControllerState::menu, hmd::kLeftHand);
    EXPECT_EQ(d.tools.settings().tool, Tool::None);
    d.press(&hmd::ControllerState::menu, hmd::kRightHand);  // the other hand switches nothing
    EXPECT_EQ(d.tools.settings().tool, Tool::None);
    d.press(&hmd::ControllerState::menu, hmd::kLeftHand);
    EXPECT_EQ(d.tools.settings().tool, Tool::Measure);
}

TEST(Tools, ReadNoDeskKeys) {
    // F2 to F4 are the session's commands (its table also gives them menu rows); the tools
    // themselves switch only from the tool hand's buttons.
    Driver d;
    for (const char* name : {"F2", "F3", "F4"}) {
        d.in.desktop.keysDown = {name};
        d.step();
        d.in.desktop.keysDown.clear();
        d.step();
    }
    EXPECT_EQ(d.tools.settings().tool, Tool::Measure);
    EXPECT_EQ(d.tools.settings().measureMode, MeasureMode::Distance);
    EXPECT_EQ(d.tools.settings().triangulation, Triangulation::AdvancingFront);
}

TEST(Tools, MeasurementsDoNotDependOnTheRigsScale) {
    // The same world points picked by a tiny person, an ordinary one and a giant.
    const glm::dvec3 pts[4] = {{3, 4, 0}, {9, 4, 0}, {9, 11, 0}, {3, 11, 0}};
    std::vector<double> lengths, areas;
    for (double scale : {0.001, 1.0, 1000.0}) {
        for (MeasureMode mode : {MeasureMode::Distance, MeasureMode::Area}) {
            ToolSettings s;
            s.measureMode = mode;
            s.maxPickDistanceM = 1e7;  // the tiny person reaches 6 m, 6000 of its metres
            Rig rig;
            rig.positionWorld = kBase + glm::dvec3(0, 0, 2.0 * scale);  // floor above the plane
            rig.scale = scale;
            rig.headingDeg = 20.0;
            Driver d(s, rig);
            for (const glm::dvec3& p : pts) d.pick(kBase + p);
            const auto all = d.tools.measurements();
            if (mode == MeasureMode::Distance) {
                ASSERT_EQ(all.size(), 2u);
                EXPECT_NEAR(all[0].lengthM, 6.0, 6e-9) << scale;
                EXPECT_NEAR(all[1].lengthM, 6.0, 6e-9) << scale;
                lengths.push_back(all[0].lengthM);
            } else {
                ASSERT_EQ(all.size(), 1u);
                EXPECT_NEAR(all[0].areaM2, 42.0, 42e-9) << scale;
                areas.push_back(all[0].areaM2);
            }
            // The pick window scales with the rig.
            EXPECT_DOUBLE_EQ(d.picker.requests[0].radiusM, 0.01 * scale);
        }
    }
    for (double l : lengths) EXPECT_NEAR(l, lengths[1], 1e-9 * lengths[1]);
    for (double a : areas) EXPECT_NEAR(a, areas[1], 1e-9 * areas[1]);
}

TEST(Tools, TapeSpansTheControllersWhileBothGripsAreHeld) {
    ToolSettings s;
    s.tool = Tool::Tape;
    Rig rig;
    rig.positionWorld = kBase;
    rig.scale = 100.0;  // a giant measures a tower at arm's length
    Driver d(s, rig);
    d.in.controllers[0].pose.position = {-0.3, 1.2, -0.4};
    d.in.controllers[1].pose.position = {0.3, 1.2, -0.4};
    d.in.buttons[0].grip = true;
    d.step();
    EXPECT_FALSE(d.tools.tape());  // one grip is no tape
    d.in.buttons[1].grip = true;
    d.step();
    ASSERT_TRUE(d.tools.tape());
    EXPECT_NEAR(d.tools.tape()->lengthM, 60.0, 1e-9);
    d.in.controllers[1].pose.position = {0.5, 1.2, -0.4};
    d.step();
    EXPECT_NEAR(d.tools.tape()->lengthM, 80.0, 1e-9);
    d.in.buttons[1].grip = false;
    d.step();
    EXPECT_FALSE(d.tools.tape());
    ASSERT_EQ(d.tools.ended().size(), 1u);
    EXPECT_EQ(d.tools.ended()[0].kind, MeasureKind::Tape);
    EXPECT_NEAR(d.tools.ended()[0].lengthM, 80.0, 1e-9);
    EXPECT_EQ(d.rig.scale, 100.0);  // the tape moves nothing
}

TEST(Tools, TransformGrabsFromTheStartOfEachGrip) {
    ToolSettings s;
    s.tool = Tool::Transform;
    Rig rig;
    rig.positionWorld = kBase;
    Driver d(s, rig);
    const glm::dvec3 grabbed = d.rig.worldPoint(d.in.controllers[1].pose.position);
    d.in.buttons[1].grip = true;
    d.step();
    EXPECT_TRUE(d.tools.grabbing());
    for (int i = 1; i <= 50; ++i) {
        d.in.controllers[1].pose.position =
            glm::dvec3(0.2, 1.2, -0.3) + 0.01 * i * glm::dvec3(1, 0.5, 0);
        d.step();
        const glm::dvec3 under = d.rig.worldPoint(d.in.controllers[1].pose.position);
        EXPECT_NEAR(glm::length(under - grabbed), 0.0, 1e-9);
    }
    // The second grip starts a two-handed grab from the rig as it is.
    const Rig before = d.rig;
    d.in.buttons[0].grip = true;
    d.step();
    EXPECT_EQ(d.rig.positionWorld, before.positionWorld);
    d.in.controllers[0].pose.position.x -= 0.5;  // hands apart
    d.step();
    EXPECT_LT(d.rig.scale, 1.0);
    d.in.buttons[0].grip = d.in.buttons[1].grip = false;
    d.step();
    EXPECT_FALSE(d.tools.grabbing());
    const Rig after = d.rig;
    d.in.controllers[1].pose.position.x += 1.0;
    d.step();
    EXPECT_EQ(d.rig.positionWorld, after.positionWorld);  // no grip: nothing moves
}

TEST(Tools, TheLensLiesAheadOfTheToolHandAndTheAxisSizesItByDisplayTime) {
    ToolSettings s;
    s.tool = Tool::Lens;
    Rig rig;
    rig.scale = 2.0;
    Driver d(s, rig);
    d.step();
    ASSERT_TRUE(d.tools.lens());
    const LensState first = *d.tools.lens();
    EXPECT_EQ(first.shape, LensShape::Sphere);
    // Half a metre ahead of the hand along its ray (-z), both times the rig's scale.
    const Pose hand = d.rig.worldPose(d.in.controllers[0].pose);
    EXPECT_NEAR(glm::distance(first.centre, hand.position + hand.forward()), 0.0, 1e-9);
    EXPECT_DOUBLE_EQ(first.radiusM, 2.0 * s.lens.radiusM);
    EXPECT_FALSE(d.tools.ray());  // the lens picks nothing
    // Full deflection up for 90 frames (one second of display time, 11.1 ms a frame).
    d.in.buttons[0].axis = {0.0f, 1.0f};
    for (int i = 0; i < 90; ++i) d.step();
    d.in.buttons[0].axis = {0.0f, 0.0f};
    d.step();
    EXPECT_NEAR(d.tools.lensRadiusM(),
                s.lens.radiusM * std::exp(s.lens.resizeRatePerS * 90 * 0.011111111), 1e-6);
    const double grown = d.tools.lensRadiusM();
    // Within the dead zone nothing changes; down shrinks it, never below the minimum.
    d.in.buttons[0].axis = {0.0f, 0.1f};
    for (int i = 0; i < 10; ++i) d.step();
    EXPECT_DOUBLE_EQ(d.tools.lensRadiusM(), grown);
    d.in.buttons[0].axis = {0.0f, -1.0f};
    for (int i = 0; i < 2000; ++i) d.step();
    EXPECT_DOUBLE_EQ(d.tools.lensRadiusM(), s.lens.minRadiusM);
}

TEST(Tools, TheLensButtonCyclesItsShapeAndTheConeRunsThroughTheHand) {
    ToolSettings s;
    s.tool = Tool::Lens;
    Driver d(s);
    d.press(&hmd::ControllerState::a, hmd::kLeftHand);
    EXPECT_EQ(d.tools.lensShape(), LensShape::Box);
    EXPECT_EQ(d.tools.settings().measureMode, MeasureMode::Distance);  // not the measure mode
    ASSERT_TRUE(d.tools.lens());
    EXPECT_EQ(d.tools.lens()->shape, LensShape::Box);
    d.press(&hmd::ControllerState::a, hmd::kLeftHand);
    ASSERT_TRUE(d.tools.lens());
    EXPECT_EQ(d.tools.lens()->shape, LensShape::Cone);
    EXPECT_NEAR(
        glm::distance(d.tools.lens()->centre, d.rig.worldPoint(d.in.controllers[0].pose.position)),
        0.0, 1e-12);
    d.press(&hmd::ControllerState::a, hmd::kLeftHand);
    EXPECT_EQ(d.tools.lensShape(), LensShape::Sphere);
    // An untracked hand holds no lens; another tool none either.
    d.in.controllers[0].valid = false;
    d.step();
    EXPECT_FALSE(d.tools.lens());
    d.in.controllers[0].valid = true;
    d.tools.setTool(Tool::Measure);
    d.step();
    EXPECT_FALSE(d.tools.lens());
}

}  // namespace
}  // namespace pcvr::interaction
