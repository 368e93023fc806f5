#include "hmd/SimulatedHmd.h"
#include "hmd/Trace.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

namespace pcvr::hmd {
namespace {

using nlohmann::json;

json sample(TimeNs t, glm::dvec3 p, glm::dvec4 q = {1, 0, 0, 0}) {
    return {{"t_ns", t},
            {"head", {{"position", {p.x, p.y, p.z}}, {"orientation", {q[0], q[1], q[2], q[3]}}}}};
}

json traceDoc(json samples) {
    return {{"format", "pcvr-trace"}, {"version", 1}, {"samples", std::move(samples)}};
}

std::string errorOf(const json& doc) {
    auto t = parseTrace(doc, "t.json");
    return t.ok() ? std::string("ok") : t.error().message();
}

TEST(Trace, ParsesAndRoundTripsThroughJson) {
    json doc = traceDoc({sample(0, {0, 1.7, 0}), sample(1'000'000'000, {1, 1.7, -2})});
    doc["samples"][1]["right"] = {{"position", {0.2, 1.2, -0.3}},
                                  {"orientation", {1, 0, 0, 0}},
                                  {"trigger", 0.6},
                                  {"a", true}};
    doc["samples"][1]["desktop"] = {{"keys", {"W"}}, {"left_stick", {0.0, 0.5}}};
    auto t = parseTrace(doc, "t.json");
    ASSERT_TRUE(t.ok()) << t.error().message();
    ASSERT_EQ(t->samples.size(), 2u);
    EXPECT_TRUE(t->samples[1].controllers[kRightHand].valid);
    EXPECT_FALSE(t->samples[1].controllers[kLeftHand].valid);
    EXPECT_FLOAT_EQ(t->samples[1].buttons[kRightHand].trigger, 0.6f);
    EXPECT_TRUE(t->samples[1].buttons[kRightHand].a);
    EXPECT_EQ(t->samples[1].desktop.keysDown, std::vector<std::string>{"W"});

    auto again = parseTrace(traceToJson(*t), "t2.json");
    ASSERT_TRUE(again.ok()) << again.error().message();
    EXPECT_EQ(traceToJson(*again), traceToJson(*t));
}

TEST(Trace, MalformedTracesNameTheSample) {
    EXPECT_EQ(errorOf(json::array()), "t.json: a trace must be a JSON object");
    json v = traceDoc({sample(0, {0, 0, 0})});
    v["version"] = 7;
    EXPECT_NE(errorOf(v).find("unknown trace version 7"), std::string::npos);
    EXPECT_NE(
        errorOf(traceDoc({sample(5, {0, 0, 0}), sample(5, {0, 0, 0})})).find("sample 1: t_ns 5"),
        std::string::npos);
    json missing = traceDoc({sample(0, {0, 0, 0}), {{"t_ns", 10}}});
    EXPECT_EQ(errorOf(missing), "t.json: sample 1: missing head");
    json nan = traceDoc({sample(0, {0, 0, 0})});
    nan["samples"][0]["head"]["position"][1] = nullptr;
    EXPECT_EQ(errorOf(nan), "t.json: sample 0: position is NaN or null");
    EXPECT_NE(errorOf(traceDoc({sample(0, {0, 0, 0}, {2, 0, 0, 0})})).find("sample 0: orientation"),
              std::string::npos);
    EXPECT_EQ(errorOf(traceDoc(json::array())), "t.json: samples must be a non-empty array");
}

TEST(Trace, MalformedHeaderFieldsAreNamed) {
    json t = traceDoc({sample(0, {0, 0, 0})});
    t["timing"] = "vsync";
    EXPECT_EQ(errorOf(t), "t.json: timing must be \"refresh\" or \"samples\"");
    t["timing"] = "samples";
    EXPECT_EQ(errorOf(t), "ok");
    json e = traceDoc({sample(0, {0, 0, 0})});
    e["effects"] = json::array();
    EXPECT_EQ(errorOf(e), "t.json: effects must be an object");
    json p = traceDoc({sample(0, {0, 0, 0})});
    p["profile"] = 3;
    EXPECT_EQ(errorOf(p), "t.json: profile must be a string");
    json r = {
        {"format", "pcvr-trace"}, {"version", 1}, {"script", {"hold 1 s"}}, {"rate_hz", nullptr}};
    EXPECT_EQ(errorOf(r), "t.json: rate_hz must be a number");
    r["rate_hz"] = -5;
    EXPECT_EQ(errorOf(r), "t.json: sample rate must be positive");
}

TEST(Trace, RenormalisesQuaternionsWithinTolerance) {
    const double s = 1.0 + kQuaternionNormTolerance / 2;
    auto t = parseTrace(traceDoc({sample(0, {0, 0, 0}, {s, 0, 0, 0})}), "t.json");
    ASSERT_TRUE(t.ok());
    EXPECT_DOUBLE_EQ(glm::length(t->samples[0].head.pose.orientation), 1.0);
}

TEST(Trace, SampleAtInterpolatesAndClamps) {
    auto t = parseTrace(traceDoc({sample(0, {0, 0, 0}), sample(100, {10, 0, 0})}), "t.json");
    ASSERT_TRUE(t.ok());
    EXPECT_DOUBLE_EQ(sampleAt(*t, 25).head.pose.position.x, 2.5);
    EXPECT_DOUBLE_EQ(sampleAt(*t, -5).head.pose.position.x, 0.0);
    EXPECT_DOUBLE_EQ(sampleAt(*t, 500).head.pose.position.x, 10.0);
}

TEST(Trace, SaveAndLoadFile) {
    auto t = parseTrace(traceDoc({sample(0, {5e6, 1.7, 1e-9}), sample(7, {1, 2, 3})}), "t.json");
    ASSERT_TRUE(t.ok());
    const auto file = test::scratchDir("trace_save") / "t.json";
    ASSERT_TRUE(saveTrace(file, *t).ok());
    auto back = loadTrace(file);
    ASSERT_TRUE(back.ok()) << back.error().message();
    EXPECT_EQ(back->samples[0].head.pose.position, t->samples[0].head.pose.position);
    EXPECT_FALSE(loadTrace(file.string() + ".missing").ok());
}

TEST(SimulatedHmd, FramesAtRefreshRateWithoutDrift) {
    auto t = parseTrace(
        traceDoc({sample(1000, {0, 0, 0}), sample(1000 + 3'600'000'000'000, {0, 0, 0})}), "t.json");
    ASSERT_TRUE(t.ok());
    auto profile = profileByName("vive");
    ASSERT_TRUE(profile.ok());
    SimulatedHmd hmd(*profile, *t);
    EXPECT_EQ(hmd.frameCount(), 3600 * 90 + 1);
    EXPECT_EQ(hmd.frameTimeNs(90 * 3600), 1000 + 3'600'000'000'000);
    EXPECT_EQ(hmd.frameTimeNs(1), 1000 + 11'111'111);
    FrameInput f;
    ASSERT_TRUE(hmd.waitFrame(f));
    EXPECT_EQ(f.frameIndex, 0);
    EXPECT_EQ(f.displayTimeNs, 1000);
}

TEST(SimulatedHmd, EyeViewsAreIpdApart) {
    auto profile = profileByName("vive");
    ASSERT_TRUE(profile.ok());
    auto t = parseTrace(traceDoc({sample(0, {0, 1.7, 0})}), "t.json");
    SimulatedHmd hmd(*profile, *t);
    const Rig rig{{5e6, 0, 0}, 90.0, 1.0};
    const auto views = eyeViews(hmd, rig, t->samples[0].head.pose);
    EXPECT_NEAR(glm::distance(views[0].eyeInWorld.position, views[1].eyeInWorld.position), 0.064,
                1e-9);
    // Facing west (heading 90): the right eye sits to the north of the left one, 1.7 m up.
    EXPECT_GT(views[1].eyeInWorld.position.y, views[0].eyeInWorld.position.y);
    EXPECT_NEAR(views[0].eyeInWorld.position.z, 1.7, 1e-9);
    const Rig giant{{0, 0, 0}, 0.0, 10.0};
    const auto big = eyeViews(hmd, giant, t->samples[0].head.pose);
    EXPECT_NEAR(glm::distance(big[0].eyeInWorld.position, big[1].eyeInWorld.position), 0.64, 1e-9);
    EXPECT_EQ(views[0].width, 1080);
    EXPECT_FALSE(profileByName("nonsense").ok());
}

}  // namespace
}  // namespace pcvr::hmd
