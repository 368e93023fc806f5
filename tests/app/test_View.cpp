// pcvr view end to end: a live session on a simulated headset recorded with --record, the
// recording replayed, a live session streaming a LOD store, and the missing-runtime path of
// --hmd openxr.

#include "hmd/Trace.h"
#include "tests/app/RunPcvr.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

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
    ::setenv("XR_RUNTIME_JSON", (dir / "no_runtime.json").c_str(), 1);
    const RunResult r =
        runPcvr({"view", writeScene(dir).string(), "--hmd", "openxr", "--frames", "3"});
    ::unsetenv("XR_RUNTIME_JSON");
    EXPECT_EQ(r.exitCode, 3) << r.err;
    EXPECT_NE(r.err.find("no OpenXR runtime"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("XR_RUNTIME_JSON"), std::string::npos) << r.err;
}

TEST(CliView, UnknownHeadsetIsBadInput) {
    const auto dir = scratchDir("cli_view_bad");
    const RunResult r = runPcvr({"view", writeScene(dir).string(), "--hmd", "oculus"});
    EXPECT_EQ(r.exitCode, 2);
    EXPECT_NE(r.err.find("--hmd: 'oculus' is not a headset"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace pcvr::test
