// pcvr view end to end: a live session on a simulated headset recorded with --record, the
// recording replayed, a live session streaming a LOD store, and the missing-runtime path of
// --hmd openxr.

#include "hmd/Trace.h"
#include "tests/app/RunPcvr.h"
#include "tests/support/ScopedEnv.h"
#include "tests/support/TestData.h"
#include "tests/support/XServer.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>

namespace pcvr::test {
namespace {

std::filesystem::path writeScene(const std::filesystem::path& dir) {
    const auto scene = dir / "scene.json";
    writeFile(scene, R"({"format": "pcvr-scene", "version": 1, "clouds": [{"path": ")" +
                         sharedData("las/1.2-with-color.las").string() +
                         R"("}], "hmd": {"profile": "vive"}})");
    return scene;
}

TEST(CliView, RecordingASessionReplaysToTheSamePoses) {
    const auto dir = scratchDir("cli_view_record");
    const std::string scene = writeScene(dir).string();
    const std::string trace = sourcePath("scenes/traces/noisy_walk.json").string();
    const std::string rec = (dir / "rec.json").string();
    RunResult r =
        runPcvr({"view", scene, "--hmd", "sim:" + trace, "--frames", "60", "--record", rec});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    auto recorded = hmd::loadTrace(rec);
    ASSERT_TRUE(recorded.ok()) << recorded.error().message();
    EXPECT_EQ(recorded->samples.size(), 60u);
    EXPECT_EQ(recorded->timing, hmd::TraceTiming::Samples);
    EXPECT_FALSE(std::filesystem::exists(rec + ".partial"));

    // Viewing the recording and recording that gives the same file, byte for byte.
    const std::string rec2 = (dir / "rec2.json").string();
    r = runPcvr({"view", scene, "--hmd", "sim:" + rec, "--record", rec2});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(readFile(rec), readFile(rec2));

    // Two replays of the recording write the same poses.
    for (const char* out : {"a", "b"}) {
        r = runPcvr(
            {"replay", scene, "--trace", rec, "--out", (dir / out).string(), "--no-images"});
        ASSERT_EQ(r.exitCode, 0) << r.err;
    }
    const std::string poses = readFile(dir / "a" / "poses.csv");
    EXPECT_EQ(poses, readFile(dir / "b" / "poses.csv"));
    EXPECT_EQ(std::count(poses.begin(), poses.end(), '\n'), 61);
}

TEST(CliView, SavesTheMeasurementsToOutAtTheEnd) {
    // A 2 m distance on the bundled room's floor viewed on a simulated headset: saved at the
    // end into --out (made); without --out nothing is written and the end says so. (Replays
    // write the same file: MeasureReplay in test_session.)
    const auto dir = scratchDir("cli_view_measure");
    const std::string scene = sourcePath("scenes/measure_room.json").string();
    const auto trace = dir / "distance.pcvrscript";
    writeFile(trace,
              "point left at -1 0 -1.5 in 0.1 s\npress left trigger 1 for 0.1 s\nhold 0.1 s\n"
              "point left at 1 0 -1.5 in 0.1 s\npress left trigger 1 for 0.1 s\nhold 0.1 s\n");
    RunResult r = runPcvr(
        {"view", scene, "--hmd", "sim:" + trace.string(), "--out", (dir / "out/new").string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find("saved 1 measurements"), std::string::npos) << r.err;
    const std::string viewed = readFile(dir / "out/new/measurements.json");
    // The picks are the room's scan points on the floor, 2 m apart.
    const nlohmann::json saved = nlohmann::json::parse(viewed);
    ASSERT_EQ(saved["measurements"].size(), 1u) << viewed;
    EXPECT_EQ(saved["measurements"][0]["kind"], "distance") << viewed;
    EXPECT_NEAR(saved["measurements"][0]["length_m"].get<double>(), 2.0, 1e-9) << viewed;
    r = runPcvr({"view", scene, "--hmd", "sim:" + trace.string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find("1 measurements were not saved"), std::string::npos) << r.err;
}

TEST(CliView, StreamsALodStoreWithoutBlocking) {
    const auto dir = scratchDir("cli_view_store");
    const auto store = dir / "autzen.pcvr";
    RunResult r = runPcvr({"build", sharedData("las/autzen_trim.las").string(), "-o",
                           store.string(), "--node-points", "1024", "--quiet"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    // Teleports snap to the surface: the pick is built from the store's top levels.
    const auto scene = dir / "scene.json";
    writeFile(scene, R"({"format": "pcvr-scene", "version": 1, "clouds": [{"path": ")" +
                         store.string() +
                         R"("}], "budget": {"points": 20000},
                         "locomotion": {"technique": "teleport", "snap_to_surface": true}})");
    const std::string trace = sourcePath("scenes/traces/teleport.json").string();
    const std::string rec = (dir / "rec.json").string();
    r = runPcvr(
        {"view", scene.string(), "--hmd", "sim:" + trace, "--frames", "40", "--record", rec});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    // A live session opens its stores for streaming (nodes arrive over frames).
    EXPECT_NE(r.err.find("stores open (streaming)"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("showed 40 frames"), std::string::npos) << r.err;
    auto recorded = hmd::loadTrace(rec);
    ASSERT_TRUE(recorded.ok()) << recorded.error().message();
    EXPECT_EQ(recorded->samples.size(), 40u);
}

TEST(CliView, OpenXrWithoutARuntimeExitsWithThree) {
    const auto dir = scratchDir("cli_view_openxr");
    const ScopedEnv missing("XR_RUNTIME_JSON", (dir / "no_runtime.json").c_str());
    const RunResult r =
        runPcvr({"view", writeScene(dir).string(), "--hmd", "openxr", "--frames", "3"});
    EXPECT_EQ(r.exitCode, 3) << r.err;
    EXPECT_NE(r.err.find("no OpenXR runtime"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("XR_RUNTIME_JSON"), std::string::npos) << r.err;
}

#ifdef PCVR_TEST_XR_RUNTIME_JSON

/** pcvr view --hmd openxr on the test runtime (tests/hmd/xr_runtime) for 10 frames, recorded;
 *  checks what the runtime reports and that the recording holds the poses it served. */
void viewOnTheTestRuntime(const std::string& name, const std::string& binding,
                          bool stdinClosed = false) {
    const auto dir = scratchDir(name);
    const auto scene = writeAutzenScene(dir, "scene.json", sharedData("las/autzen_trim.las"));
    const std::string report = (dir / "report.json").string();
    const std::string rec = (dir / "rec.json").string();
    ScopedEnv runtime("XR_RUNTIME_JSON", PCVR_TEST_XR_RUNTIME_JSON);
    ScopedEnv reportTo("PCVR_TEST_XR_REPORT", report.c_str());
    const RunResult r =
        runPcvr({"view", scene.string(), "--hmd", "openxr", "--frames", "10", "--record", rec},
                stdinClosed);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find(binding + " binding"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("showed 10 frames"), std::string::npos) << r.err;

    const nlohmann::json rep = nlohmann::json::parse(readFile(report));
    EXPECT_EQ(rep["violations"], nlohmann::json::array()) << rep["violations"].dump(1);
    EXPECT_TRUE(rep["session_ended"].get<bool>());
    EXPECT_EQ(rep["state_at_destroy"], "XR_SESSION_STATE_EXITING");
    EXPECT_EQ(rep["swapchains_destroyed"], 2);  // the runtime closed stdin: pcvr did not care
    EXPECT_EQ(rep["frames_with_layers"], 9);
    // The compositor got the city: both eyes' images show points, and not the same ones.
    const nlohmann::json& last = rep["frames"][9]["shown"];
    ASSERT_EQ(last.size(), 2u);
    for (int e = 0; e < 2; ++e) {
        EXPECT_EQ(last[e]["rect"], nlohmann::json({0, 0, 320, 240}));
        // About 10 % and 8 % of the pixels on an idle machine; the head the runtime serves moves
        // with wall time, so a slow run (ASan, two sessions at once) looks partly past the
        // scan: points must be there, not a fixed share of them.
        EXPECT_GT(last[e]["differing_fraction"].get<double>(), 0.02) << last[e].dump();
    }
    EXPECT_NE(last[0]["mean_rgb"], last[1]["mean_rgb"]);

    // The recording holds the head the runtime served, at its display times.
    auto recorded = hmd::loadTrace(rec);
    ASSERT_TRUE(recorded.ok()) << recorded.error().message();
    ASSERT_EQ(recorded->samples.size(), 10u);
    for (std::size_t i = 0; i < 10; ++i) {
        const nlohmann::json& t = rep["frames"][i];
        const hmd::TraceSample& s = recorded->samples[i];
        EXPECT_EQ(s.tNs, t["display_ns"].get<std::int64_t>());
        const glm::dvec3 head(t["head"][0].get<double>(), t["head"][1].get<double>(),
                              t["head"][2].get<double>());
        EXPECT_LT(glm::length(s.head.pose.position - head), 1e-5) << "frame " << i;
    }
}

TEST(CliView, OpenXrHeadlessBindsEglAndEndsCleanly) {
    ScopedEnv noX("DISPLAY", nullptr);
    ScopedEnv noWayland("WAYLAND_DISPLAY", nullptr);
    viewOnTheTestRuntime("cli_view_openxr_egl", "EGL (XR_MNDX_egl_enable)");
}

TEST(CliView, OpenXrOnAnXDisplayBindsGlxAndEndsCleanly) {
    std::string why;
    if (!ensureXDisplay(why)) GTEST_SKIP() << why;
    viewOnTheTestRuntime("cli_view_openxr_glx", "Xlib/GLX");
}

// Started without standard input, the first descriptor pcvr opened would be 0, which the runtime
// (like Monado) closes when a swapchain goes: pcvr keeps /dev/null there.
TEST(CliView, OpenXrWithStdinClosedLosesNothing) {
    std::string why;
    if (!ensureXDisplay(why)) GTEST_SKIP() << why;
    viewOnTheTestRuntime("cli_view_openxr_no_stdin", "Xlib/GLX", /*stdinClosed=*/true);
}

#endif

TEST(CliView, UnknownHeadsetIsBadInput) {
    const auto dir = scratchDir("cli_view_bad");
    const RunResult r = runPcvr({"view", writeScene(dir).string(), "--hmd", "oculus"});
    EXPECT_EQ(r.exitCode, 2);
    EXPECT_NE(r.err.find("--hmd: 'oculus' is not a headset"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace pcvr::test
