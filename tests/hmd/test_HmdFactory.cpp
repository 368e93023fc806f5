#include "hmd/HmdFactory.h"
#include "tests/support/ScopedEnv.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

namespace pcvr::hmd {
namespace {

TEST(HmdFactory, ParsesTheThreeKinds) {
    auto sim = parseHmdSpec("sim:scenes/traces/walk_forward.json");
    ASSERT_TRUE(sim.ok());
    EXPECT_EQ(sim->kind, HmdKind::Simulated);
    EXPECT_EQ(sim->trace, "scenes/traces/walk_forward.json");
    EXPECT_FALSE(needsWindow(*sim));
    EXPECT_EQ(parseHmdSpec("desktop")->kind, HmdKind::Desktop);
    EXPECT_TRUE(needsWindow(*parseHmdSpec("desktop")));
    EXPECT_EQ(parseHmdSpec("vive").error().message(),
              "--hmd: 'vive' is not a headset (desktop, openxr or sim:TRACE)");
    EXPECT_FALSE(parseHmdSpec("sim:").ok());
}

TEST(HmdFactory, OpenXrGetsAWindowOnlyWhereADisplayIs) {
    const HmdSpec openxr = *parseHmdSpec("openxr");
    test::ScopedEnv x("DISPLAY", nullptr);
    test::ScopedEnv wayland("WAYLAND_DISPLAY", nullptr);
    EXPECT_FALSE(needsWindow(openxr));  // headless: the session binds an EGL context
    {
        test::ScopedEnv empty("DISPLAY", "");
        EXPECT_FALSE(needsWindow(openxr));
    }
    {
        test::ScopedEnv set("DISPLAY", ":7");
        EXPECT_TRUE(needsWindow(openxr));
    }
    test::ScopedEnv set("WAYLAND_DISPLAY", "wayland-0");
    EXPECT_TRUE(needsWindow(openxr));
}

TEST(HmdFactory, SimulatedHeadsetAppliesTraceAndSceneEffects) {
    HmdRequest r;
    r.spec = *parseHmdSpec("sim:" + test::sourcePath("scenes/traces/noisy_walk.json").string());
    r.profile = "index";
    r.frameLimit = 30;
    // The scene switches the trace's frame-timing effect off and adds a hidden area.
    r.sceneEffects = {{"frame_timing", nullptr}, {"hidden_area", true}};
    r.sceneFile = "scene.json";
    auto hmd = createHmd(r);
    ASSERT_TRUE(hmd.ok()) << hmd.error().message();
    EXPECT_EQ((*hmd)->name(), "sim:index");
    EXPECT_EQ((*hmd)->refreshHz(), 120.0);
    EXPECT_FALSE((*hmd)->eye(Eye::Left).hiddenArea.vertices.empty());
    FrameInput f;
    int frames = 0;
    bool noisy = false;
    while ((*hmd)->waitFrame(f)) {
        EXPECT_EQ(f.latePeriods, 0);
        noisy = noisy || f.head.pose.position.x != 0.0;
        ++frames;
    }
    EXPECT_EQ(frames, 30);
    EXPECT_TRUE(noisy);  // the trace's jitter is still on

    r.sceneEffects = {{"latency", {{"ms", -4}}}};
    EXPECT_EQ(createHmd(r).error().message(),
              "scene.json: effects.latency.ms: must be within 0.000000..1000.000000");
    r.sceneEffects = nullptr;
    r.profile = "pimax";
    EXPECT_EQ(createHmd(r).error().where, "hmd.profile");
    r.profile = "vive";
    r.spec.trace = "/nonexistent/trace.json";
    EXPECT_EQ(createHmd(r).error().kind, ErrorKind::BadInput);
}

TEST(HmdFactory, WindowedHeadsetsWithoutAWindowAreMissingRuntimes) {
    HmdRequest r;
    r.spec = *parseHmdSpec("desktop");
    auto desk = createHmd(r);
    ASSERT_FALSE(desk.ok());
    EXPECT_EQ(desk.error().exitCode(), 3);
}

}  // namespace
}  // namespace pcvr::hmd
