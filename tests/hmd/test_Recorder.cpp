#include "hmd/SimulatedHmd.h"
#include "hmd/TraceRecorder.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

namespace pcvr::hmd {
namespace {

HmdProfile vive() {
    auto p = profileByName("vive");
    EXPECT_TRUE(p.ok());
    return *p;
}

Trace bundled(const std::string& name) {
    auto t = loadTrace(test::sourcePath("scenes/traces/" + name));
    EXPECT_TRUE(t.ok()) << t.error().message();
    return *t;
}

std::vector<FrameInput> run(Hmd& hmd) {
    std::vector<FrameInput> frames;
    FrameInput f;
    while (hmd.waitFrame(f)) frames.push_back(f);
    return frames;
}

void expectSamePoses(const std::vector<FrameInput>& a, const std::vector<FrameInput>& b) {
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        SCOPED_TRACE("frame " + std::to_string(i));
        EXPECT_EQ(a[i].displayTimeNs, b[i].displayTimeNs);
        EXPECT_EQ(a[i].head.valid, b[i].head.valid);
        EXPECT_EQ(a[i].head.pose.position, b[i].head.pose.position);
        EXPECT_EQ(a[i].head.pose.orientation, b[i].head.pose.orientation);
        for (int h = 0; h < 2; ++h) {
            EXPECT_EQ(a[i].controllers[h].valid, b[i].controllers[h].valid);
            if (a[i].controllers[h].valid) {
                EXPECT_EQ(a[i].controllers[h].pose.position, b[i].controllers[h].pose.position);
                EXPECT_EQ(a[i].controllers[h].pose.orientation,
                          b[i].controllers[h].pose.orientation);
            }
            EXPECT_EQ(a[i].buttons[h], b[i].buttons[h]);
        }
        EXPECT_EQ(a[i].desktop, b[i].desktop);
    }
}

TEST(Recorder, ReplayingARecordingGivesTheRecordedPoses) {
    // A noisy session (jitter, latency, a loss, late frames) recorded, then replayed by an ideal
    // headset: the recording holds the effects, frame for frame.
    const Trace trace = bundled("noisy_walk.json");
    auto fx = parseEffects(trace.effects, "noisy_walk.json");
    ASSERT_TRUE(fx.ok()) << fx.error().message();
    SimulatedHmd live(vive(), trace, 0, *fx);
    const auto file = test::scratchDir("recorder") / "session.json";
    auto rec = TraceRecorder::create(file, "vive");
    ASSERT_TRUE(rec.ok()) << rec.error().message();
    std::vector<FrameInput> recorded;
    FrameInput f;
    while (live.waitFrame(f)) {
        auto kept = (*rec)->add(f);
        ASSERT_TRUE(kept.ok());
        EXPECT_TRUE(*kept);
        recorded.push_back(f);
    }
    EXPECT_FALSE(std::filesystem::exists(file));
    ASSERT_TRUE((*rec)->finish().ok());
    EXPECT_TRUE(std::filesystem::exists(file));
    EXPECT_FALSE(std::filesystem::exists((*rec)->partialPath()));

    auto back = loadTrace(file);
    ASSERT_TRUE(back.ok()) << back.error().message();
    EXPECT_EQ(back->timing, TraceTiming::Samples);
    EXPECT_EQ(back->profile, "vive");
    ASSERT_EQ(back->samples.size(), recorded.size());
    SimulatedHmd replay(vive(), *back);
    EXPECT_EQ(replay.frameCount(), static_cast<std::int64_t>(recorded.size()));
    expectSamePoses(recorded, run(replay));
    // The late frames are in the recording as the display times they had.
    EXPECT_EQ(back->samples[99].tNs, live.frameTimeNs(99));
    EXPECT_EQ(back->samples[100].tNs, live.frameTimeNs(101));
}

TEST(Recorder, BundledTraceReplaysIdenticallyTwice) {
    const Trace trace = bundled("fly_trigger.json");
    SimulatedHmd first(vive(), trace);
    SimulatedHmd second(vive(), trace);
    const auto a = run(first);
    const auto b = run(second);
    expectSamePoses(a, b);
    const Rig rig{{5e6, 4e6, 100.0}, 30.0, 2.0};
    for (std::size_t i = 0; i < a.size(); i += 7) {
        const auto va = eyeViews(first, rig, a[i].head.pose);
        const auto vb = eyeViews(second, rig, b[i].head.pose);
        for (int e = 0; e < 2; ++e) {
            EXPECT_EQ(va[e].eyeInWorld.position, vb[e].eyeInWorld.position);
            EXPECT_EQ(va[e].eyeInWorld.orientation, vb[e].eyeInWorld.orientation);
        }
    }
}

TEST(Recorder, AnInterruptedRecordingLeavesTheOldFileAlone) {
    const auto dir = test::scratchDir("recorder_crash");
    const auto file = dir / "session.json";
    test::writeFile(file, "old");
    {
        auto rec = TraceRecorder::create(file, "vive");
        ASSERT_TRUE(rec.ok());
        SimulatedHmd hmd(vive(), bundled("walk_forward.json"), 200);
        FrameInput f;
        while (hmd.waitFrame(f)) ASSERT_TRUE((*rec)->add(f).ok());
        // Destroyed without finish(): what a crash leaves.
    }
    EXPECT_EQ(test::readFile(file), "old");
    // Everything flushed so far is in the partial file, a trace short of its closing brackets.
    const std::string partial = test::readFile(file.string() + ".partial");
    auto doc = nlohmann::json::parse(partial + "]}", nullptr, false);
    ASSERT_FALSE(doc.is_discarded());
    auto t = parseTrace(doc, "partial");
    ASSERT_TRUE(t.ok()) << t.error().message();
    EXPECT_GE(t->samples.size(), 90u);
}

TEST(Recorder, SkipsFramesThatDoNotAdvanceAndRejectsEmptyRecordings) {
    const auto dir = test::scratchDir("recorder_edges");
    auto rec = TraceRecorder::create(dir / "t.json", "");
    ASSERT_TRUE(rec.ok());
    EXPECT_FALSE((*rec)->finish().ok());
    EXPECT_FALSE(std::filesystem::exists(dir / "t.json"));

    auto again = TraceRecorder::create(dir / "u.json", "");
    ASSERT_TRUE(again.ok());
    FrameInput f;
    f.displayTimeNs = 100;
    f.head.valid = true;
    f.head.pose.position = {0, std::nan(""), 0};
    EXPECT_TRUE(*(*again)->add(f));
    EXPECT_FALSE(*(*again)->add(f));
    f.displayTimeNs = 200;
    f.head.pose.position = {1, 2, 3};
    EXPECT_TRUE(*(*again)->add(f));
    ASSERT_TRUE((*again)->finish().ok());
    auto t = loadTrace(dir / "u.json");
    ASSERT_TRUE(t.ok()) << t.error().message();
    ASSERT_EQ(t->samples.size(), 2u);
    EXPECT_FALSE(t->samples[0].head.valid);  // NaN became "no pose"
    EXPECT_EQ(t->samples[1].head.pose.position, glm::dvec3(1, 2, 3));
    EXPECT_FALSE(TraceRecorder::create(dir / "missing" / "x.json", "").ok());
}

}  // namespace
}  // namespace pcvr::hmd
