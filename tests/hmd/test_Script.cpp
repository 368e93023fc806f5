#include "hmd/Script.h"
#include "hmd/SimulatedHmd.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace pcvr::hmd {
namespace {

Trace expand(const std::string& text, double rate = 100.0) {
    auto t = parseScriptText(text, "s.pcvrscript", rate);
    EXPECT_TRUE(t.ok()) << t.error().message();
    return t.ok() ? *t : Trace{};
}

std::string errorOf(const std::string& text) {
    auto t = parseScriptText(text, "s.pcvrscript", 90.0);
    return t.ok() ? std::string("ok") : t.error().message();
}

constexpr TimeNs kS = 1'000'000'000;

TEST(Script, WalkExpandsToSamplesAtTheRate) {
    const Trace t = expand("start 1 1.7 0\nwalk to 1 1.7 -4 in 2 s\nhold 1 s\n");
    ASSERT_EQ(t.samples.size(), 301u);
    EXPECT_EQ(t.samples[1].tNs, 10'000'000);
    EXPECT_EQ(t.endNs(), 3 * kS);
    EXPECT_NEAR(sampleAt(t, kS).head.pose.position.z, -2.0, 1e-12);
    EXPECT_NEAR(sampleAt(t, 2 * kS).head.pose.position.z, -4.0, 1e-12);
    EXPECT_EQ(t.samples.back().head.pose.position, glm::dvec3(1, 1.7, -4));
    EXPECT_TRUE(t.samples[0].head.valid);
    // Hands are tracked from the start and follow the body.
    EXPECT_TRUE(t.samples[0].controllers[kRightHand].valid);
    EXPECT_NEAR(t.samples.back().controllers[kRightHand].pose.position.z, -4.3, 1e-12);
}

TEST(Script, TurnLookAndWalkForwardFollowTheFacing) {
    const Trace t = expand("turn to 90 in 1 s\nwalk forward 2 in 1 s\nlook 0 30\n");
    const TraceSample end = t.samples.back();
    // Facing +90 degrees about +Y is facing -X.
    EXPECT_NEAR(end.head.pose.position.x, -2.0, 1e-9);
    EXPECT_NEAR(end.head.pose.position.z, 0.0, 1e-9);
    const glm::dvec3 f = end.head.pose.forward();
    EXPECT_NEAR(f.x, -std::cos(glm::radians(30.0)), 1e-9);
    EXPECT_NEAR(f.y, std::sin(glm::radians(30.0)), 1e-9);
    EXPECT_NEAR(glm::length(end.head.pose.orientation), 1.0, 1e-12);
    const glm::dvec3 mid = sampleAt(t, kS / 2).head.pose.forward();
    EXPECT_NEAR(mid.x, -std::sin(glm::radians(45.0)), 1e-9);
}

TEST(Script, ButtonsAreHeldForTheirDuration) {
    const Trace t = expand(
        "hold 1 s\npress right trigger 0.6 for 2 s\npress left grip for 500 ms\n"
        "touch right axis 0 -1 for 1 s\nclick left axis 1 0 for 1 s\nkey W LEFT_SHIFT for 1 s\n");
    EXPECT_FLOAT_EQ(sampleAt(t, kS - 10'000'000).buttons[kRightHand].trigger, 0.0f);
    EXPECT_FLOAT_EQ(sampleAt(t, kS).buttons[kRightHand].trigger, 0.6f);
    EXPECT_FLOAT_EQ(sampleAt(t, 3 * kS - 10'000'000).buttons[kRightHand].trigger, 0.6f);
    EXPECT_FLOAT_EQ(sampleAt(t, 3 * kS).buttons[kRightHand].trigger, 0.0f);
    EXPECT_TRUE(sampleAt(t, 3 * kS + 1).buttons[kLeftHand].grip);
    EXPECT_FALSE(sampleAt(t, 3 * kS + kS / 2).buttons[kLeftHand].grip);
    const ControllerState pad = sampleAt(t, 4 * kS).buttons[kRightHand];
    EXPECT_EQ(pad.axis, glm::vec2(0, -1));
    EXPECT_TRUE(pad.axisTouched);
    EXPECT_FALSE(pad.axisClicked);
    EXPECT_TRUE(sampleAt(t, 5 * kS).buttons[kLeftHand].axisClicked);
    EXPECT_EQ(sampleAt(t, 6 * kS).desktop.keysDown, (std::vector<std::string>{"LEFT_SHIFT", "W"}));
    EXPECT_TRUE(t.samples.back().desktop.keysDown.empty());
}

TEST(Script, PointAimsTheControllerRayAtTheTarget) {
    const Trace t = expand("turn to 45\npoint right at 3 0 -4 in 0.5 s\n");
    const Pose hand = t.samples.back().controllers[kRightHand].pose;
    const glm::dvec3 want = glm::normalize(glm::dvec3(3, 0, -4) - hand.position);
    EXPECT_NEAR(glm::dot(hand.forward(), want), 1.0, 1e-9);
    // No roll: the controller's x axis stays horizontal.
    EXPECT_NEAR((hand.orientation * glm::dvec3(1, 0, 0)).y, 0.0, 1e-9);
}

TEST(Script, AndRunsAlongsideThePreviousCommand) {
    const Trace t =
        expand("press right trigger 1 for 2 s\nand walk forward 2 in 1 s\nand lose left for 1 s\n");
    EXPECT_EQ(t.endNs(), 2 * kS);
    EXPECT_NEAR(sampleAt(t, kS).head.pose.position.z, -2.0, 1e-12);
    EXPECT_FLOAT_EQ(sampleAt(t, kS).buttons[kRightHand].trigger, 1.0f);
    EXPECT_FALSE(sampleAt(t, kS / 2).controllers[kLeftHand].valid);
    EXPECT_TRUE(sampleAt(t, kS).controllers[kLeftHand].valid);
}

TEST(Script, RateAndProfileLines) {
    EXPECT_EQ(expand("rate 50\nhold 1 s\n").samples.size(), 51u);
    const Trace index = expand("profile index\nhold 1 s\n");
    EXPECT_EQ(index.samples.size(), 121u);
    EXPECT_EQ(index.profile, "index");
    // A duration that is not a whole number of periods still ends with a sample at its end.
    const Trace odd = expand("hold 25 ms\n");
    EXPECT_EQ(odd.endNs(), 25'000'000);
    EXPECT_EQ(odd.samples.size(), 4u);
}

TEST(Script, ErrorsNameTheLine) {
    EXPECT_EQ(errorOf("hold 1 s\n\nwlak to 0 0 0 in 1 s"),
              "s.pcvrscript: line 3: unknown command 'wlak'");
    EXPECT_EQ(errorOf("hold 1"), "s.pcvrscript: line 1: a duration needs a unit, s or ms");
    EXPECT_EQ(errorOf("walk to 0 x 0 in 1 s"), "s.pcvrscript: line 1: expected x y z, found 'x'");
    EXPECT_EQ(errorOf("walk to 0 0 0 in 2 s\nand walk to 1 1 1 in 1 s"),
              "s.pcvrscript: line 2: overlaps the previous motion of the head");
    EXPECT_EQ(errorOf("press right trigger 1.5 for 1 s"),
              "s.pcvrscript: line 1: trigger value must be within 0..1");
    EXPECT_EQ(errorOf("press middle trigger for 1 s"),
              "s.pcvrscript: line 1: expected left or right, found 'middle'");
    EXPECT_EQ(errorOf("hold 1 s extra"), "s.pcvrscript: line 1: unexpected 'extra'");
    EXPECT_EQ(errorOf("hold -1 s"), "s.pcvrscript: line 1: duration out of range");
    EXPECT_EQ(errorOf("hold nan s"), "s.pcvrscript: line 1: expected a duration, found 'nan'");
    EXPECT_EQ(errorOf("profile htc_vive2000"),
              "s.pcvrscript: line 1: unknown headset profile 'htc_vive2000' (known: vive, "
              "rift_cv1, index)");
    EXPECT_NE(errorOf("rate 10000\nhold 23 h").find("a duration needs a unit"), std::string::npos);
    EXPECT_NE(errorOf("rate 10000\nhold 80000 s").find("samples (at most"), std::string::npos);
    EXPECT_EQ(errorOf("point right at 0.2 1.2 -0.3"),
              "s.pcvrscript: line 1: the target is where the hand is");
}

TEST(Script, JsonTracesMayCarryAScript) {
    nlohmann::json doc = {{"format", "pcvr-trace"},
                          {"version", 1},
                          {"profile", "index"},
                          {"effects", {{"latency", {{"ms", 10}}}}},
                          {"script", {"walk forward 1 in 1 s"}}};
    auto t = parseTrace(doc, "t.json");
    ASSERT_TRUE(t.ok()) << t.error().message();
    EXPECT_EQ(t->samples.size(), 121u);
    EXPECT_EQ(t->profile, "index");
    EXPECT_EQ(t->effects["latency"]["ms"], 10);
    doc["rate_hz"] = 10;
    EXPECT_EQ(parseTrace(doc, "t.json")->samples.size(), 11u);
    doc["script"] = {"hold 1 s", "jump"};
    EXPECT_EQ(parseTrace(doc, "t.json").error().message(),
              "t.json: line 2: unknown command 'jump'");
    doc["script"] = "hold 1 s";
    EXPECT_EQ(parseTrace(doc, "t.json").error().message(),
              "t.json: script must be a non-empty array of lines");
    doc["script"] = {"hold 1 s"};
    doc["samples"] = nlohmann::json::array();
    EXPECT_EQ(parseTrace(doc, "t.json").error().message(),
              "t.json: a trace has samples or a script, not both");
}

// A change without "in T" happens at once: at its own time it shows the new value, whether or not
// a later command moves the same thing (the later motion used to bring back the old value there).
TEST(Script, ChangesAtOnceShowTheirValueAtTheirTimeWhateverFollows) {
    const auto yawAt = [](const Trace& t, TimeNs time) {
        const glm::dvec3 f = sampleAt(t, time).head.pose.orientation * glm::dvec3(0, 0, -1);
        return glm::degrees(std::atan2(-f.x, -f.z));
    };
    for (const char* later : {"", "look 0 0 in 1 s\n"}) {
        const Trace t = expand(std::string("hold 1 s\nlook 90 0\nhold 0.5 s\n") + later);
        EXPECT_NEAR(yawAt(t, kS), 90.0, 1e-9) << later;
        EXPECT_NEAR(yawAt(t, kS + kS / 4), 90.0, 1e-9) << later;
    }
    const Trace turn = expand("hold 1 s\nturn to 90\nhold 0.5 s\nturn to 0 in 1 s\n");
    EXPECT_NEAR(yawAt(turn, kS), 90.0, 1e-9);
    EXPECT_NEAR(yawAt(turn, 2 * kS), 45.0, 1e-9);
    const Trace hand =
        expand("hold 1 s\nhand right at 0.5 0 0\nhold 0.5 s\nhand right at 0 0 0 in 1 s\n");
    EXPECT_NEAR(sampleAt(hand, kS).controllers[kRightHand].pose.position.x, 0.5, 1e-12);
    const Trace point = expand(
        "hold 1 s\npoint right at 5 1.2 -0.3\nhold 0.5 s\npoint right at 0.2 1.2 -5 in 1 s\n");
    const glm::dvec3 ray =
        sampleAt(point, kS).controllers[kRightHand].pose.orientation * glm::dvec3(0, 0, -1);
    EXPECT_NEAR(ray.x, 1.0, 1e-9);
    EXPECT_NEAR(ray.z, 0.0, 1e-9);
}

// "start" places the head on the first sample, which frame 0 shows (it used to show the default
// start and jump on frame 1).
TEST(Script, StartPlacesTheFirstSample) {
    const Trace t = expand("start 1 1.7 2\nwalk forward 1 in 1 s\n");
    EXPECT_EQ(t.samples[0].head.pose.position, glm::dvec3(1, 1.7, 2));
    EXPECT_NEAR(t.samples[1].head.pose.position.z, 1.99, 1e-12);
    EXPECT_EQ(sampleAt(t, 0).head.pose.position, glm::dvec3(1, 1.7, 2));
}

// Keys a trace does not use are named, never dropped; "timing" is honoured for scripts too.
TEST(Script, JsonTraceKeysAreHonouredOrRejectedByName) {
    nlohmann::json doc = {{"format", "pcvr-trace"},
                          {"version", 1},
                          {"timing", "samples"},
                          {"script", {"walk forward 1 in 1 s"}}};
    auto t = parseTrace(doc, "t.json");
    ASSERT_TRUE(t.ok()) << t.error().message();
    EXPECT_EQ(t->timing, TraceTiming::Samples);
    doc["timing"] = "refresh";
    EXPECT_EQ(parseTrace(doc, "t.json")->timing, TraceTiming::Refresh);
    doc["budgett"] = 1;
    EXPECT_EQ(parseTrace(doc, "t.json").error().message(),
              "t.json: budgett: unknown key (a trace has format, version, profile, timing, "
              "effects, description, and samples or script with rate_hz)");
    doc.erase("budgett");
    doc.erase("script");
    doc["samples"] = {
        {{"t_ns", 0}, {"head", {{"position", {0, 1.7, 0}}, {"orientation", {1, 0, 0, 0}}}}}};
    ASSERT_TRUE(parseTrace(doc, "t.json").ok());
    doc["rate_hz"] = 10;
    EXPECT_EQ(parseTrace(doc, "t.json").error().message(),
              "t.json: rate_hz: used only with a script (samples carry their own times)");
}

TEST(Script, PcvrscriptFilesLoadAsTraces) {
    const auto file = test::scratchDir("script_file") / "walk.pcvrscript";
    test::writeFile(file, "# a walk\nprofile rift_cv1\nwalk forward 1 in 1 s  # slowly\n");
    auto t = loadTrace(file);
    ASSERT_TRUE(t.ok()) << t.error().message();
    EXPECT_EQ(t->samples.size(), 91u);
    EXPECT_EQ(t->profile, "rift_cv1");
    EXPECT_FALSE(loadTrace(file.string() + "x").ok());
}

/** What each bundled trace must show, so that the locomotion and tool tests built on them keep
 *  meaning what their names say. */
TEST(Script, BundledTracesExpandAndDoWhatTheirNamesSay) {
    const std::filesystem::path dir = test::sourcePath("scenes/traces");
    std::map<std::string, Trace> traces;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        auto t = loadTrace(entry.path());
        ASSERT_TRUE(t.ok()) << t.error().message();
        ASSERT_GT(t->samples.size(), 1u);
        traces[entry.path().filename().string()] = *t;
    }
    for (const char* name :
         {"walk_forward.json", "look_around.json", "fly_trigger.json", "fly_pad.json",
          "teleport.json", "dash.json", "left_trigger_grip.json", "measure_two_points.json",
          "gesture_scale.json", "desktop_keys.json", "noisy_walk.json", "demo_look.json"})
        ASSERT_TRUE(traces.count(name)) << name;

    const auto any = [](const Trace& t, auto pred) {
        return std::any_of(t.samples.begin(), t.samples.end(), pred);
    };
    const auto presses = [](const Trace& t, int hand) {
        int n = 0;
        for (std::size_t i = 1; i < t.samples.size(); ++i)
            n += t.samples[i].buttons[hand].trigger >= 0.5f &&
                 t.samples[i - 1].buttons[hand].trigger < 0.5f;
        return n;
    };
    EXPECT_NEAR(traces["walk_forward.json"].samples[400].head.pose.position.z, -3.0, 1e-9);
    EXPECT_TRUE(any(traces["look_around.json"],
                    [](const TraceSample& s) { return s.head.pose.forward().y > 0.4; }));
    EXPECT_TRUE(any(traces["fly_trigger.json"],
                    [](const TraceSample& s) { return s.buttons[kRightHand].trigger == 0.6f; }));
    EXPECT_TRUE(any(traces["fly_pad.json"], [](const TraceSample& s) {
        return s.buttons[kRightHand].axis.y == -1.0f && s.buttons[kRightHand].axisTouched;
    }));
    EXPECT_EQ(presses(traces["teleport.json"], kRightHand), 2);
    EXPECT_EQ(presses(traces["measure_two_points.json"], kRightHand), 2);
    EXPECT_EQ(presses(traces["dash.json"], kRightHand), 2);
    // 0.3 is below a press; 0.6 presses; 1.0 follows without a release.
    EXPECT_EQ(presses(traces["left_trigger_grip.json"], kLeftHand), 1);
    EXPECT_TRUE(any(traces["left_trigger_grip.json"],
                    [](const TraceSample& s) { return s.buttons[kLeftHand].trigger == 0.3f; }));
    EXPECT_TRUE(any(traces["left_trigger_grip.json"],
                    [](const TraceSample& s) { return s.buttons[kLeftHand].axisClicked; }));
    EXPECT_TRUE(any(traces["gesture_scale.json"], [](const TraceSample& s) {
        return s.buttons[0].grip && s.buttons[1].grip &&
               glm::distance(s.controllers[0].pose.position, s.controllers[1].pose.position) > 0.9;
    }));
    EXPECT_TRUE(any(traces["desktop_keys.json"], [](const TraceSample& s) {
        return s.desktop.keysDown == std::vector<std::string>{"W"};
    }));
    EXPECT_TRUE(any(traces["desktop_keys.json"],
                    [](const TraceSample& s) { return s.desktop.leftStick.y == 1.0f; }));
    EXPECT_FALSE(traces["noisy_walk.json"].effects.is_null());
    EXPECT_TRUE(parseEffects(traces["noisy_walk.json"].effects, "noisy_walk.json").ok());
}

}  // namespace
}  // namespace pcvr::hmd
