// Commands and options end to end that no other test runs: pcvr gen, pcvr demo, build's memory,
// thread and temporary-folder options, replay's --image-every, view's --locomotion and window
// size, and the scene keys start.scale, hmd.ipd_m, hmd.effects and render.background.

#include "render/Image.h"
#include "tests/app/RunPcvr.h"
#include "tests/support/TestData.h"
#include "tests/support/XServer.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

namespace pcvr::test {
namespace {

using nlohmann::json;

json infoOf(const std::filesystem::path& file) {
    const RunResult r = runPcvr({"info", "--json", file.string()});
    EXPECT_EQ(r.exitCode, 0) << r.err;
    return r.exitCode == 0 ? json::parse(r.out) : json();
}

std::vector<std::vector<std::string>> csv(const std::filesystem::path& file) {
    std::ifstream in(file);
    std::vector<std::vector<std::string>> rows;
    for (std::string line; std::getline(in, line);) {
        std::vector<std::string> cols;
        std::stringstream row(line);
        for (std::string c; std::getline(row, c, ',');) cols.push_back(c);
        rows.push_back(cols);
    }
    EXPECT_GT(rows.size(), 1u) << file << " has no rows";
    return rows;
}

TEST(CliGen, SameSeedGivesTheSameFileWithAnyThreadCount) {
    const auto dir = scratchDir("cli_gen");
    const auto gen = [&](const char* name, const char* seed, const char* threads) {
        const RunResult r =
            runPcvr({"gen", "indoor", "--points", "5000", "--seed", seed, "--origin",
                     "1000,2000,30", "--threads", threads, "-o", (dir / name).string()});
        EXPECT_EQ(r.exitCode, 0) << r.err;
        return readOutput(dir / name);
    };
    const std::string a = gen("a.las", "4", "1");
    EXPECT_EQ(a, gen("b.las", "4", "2"));
    EXPECT_NE(a, gen("c.las", "5", "1"));
    const json info = infoOf(dir / "a.las");
    EXPECT_EQ(info["format"], "LAS");
    EXPECT_EQ(info["points"], 5000);
    // An indoor scan is a room or a few, around its origin.
    const json& min = info["bounds"]["min"];
    const json& max = info["bounds"]["max"];
    for (int a = 0; a < 3; ++a) {
        const double origin = std::array<double, 3>{1000, 2000, 30}[a];
        EXPECT_GT(min[a].get<double>(), origin - 200) << a;
        EXPECT_LT(max[a].get<double>(), origin + 200) << a;
    }
    EXPECT_EQ(runPcvr({"gen", "lunar", "--points", "10", "-o", (dir / "x.las").string()}).exitCode,
              2);
    EXPECT_FALSE(std::filesystem::exists(dir / "x.las"));
}

TEST(CliBuild, MemoryThreadsAndTempDirOptions) {
    const auto dir = scratchDir("cli_build_options");
    const std::string las = sharedData("las/autzen_trim.las").string();
    ASSERT_EQ(runPcvr({"build", las, "-o", (dir / "a.pcvr").string()}).exitCode, 0);
    std::filesystem::create_directories(dir / "tmp");
    const RunResult r =
        runPcvr({"build", las, "-o", (dir / "b.pcvr").string(), "--max-memory", "1M", "--threads",
                 "1", "--temp-dir", (dir / "tmp").string(), "--node-points", "4096"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find("out of core"), std::string::npos) << r.err;
    EXPECT_TRUE(std::filesystem::is_empty(dir / "tmp")) << "temporary files removed";
    const json a = infoOf(dir / "a.pcvr");
    const json b = infoOf(dir / "b.pcvr");
    EXPECT_EQ(a["points"], 110000);
    EXPECT_EQ(b["points"], 110000);
    EXPECT_EQ(a["bounds"], b["bounds"]);
    EXPECT_EQ(b["node_points"], 4096);

    const RunResult bad =
        runPcvr({"build", las, "-o", (dir / "c.pcvr").string(), "--max-memory", "lots"});
    EXPECT_EQ(bad.exitCode, 2) << bad.err;
    EXPECT_NE(bad.err.find("lots"), std::string::npos) << bad.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "c.pcvr"));
}

TEST(CliDemo, GeneratesBuildsAndReplaysTheBundledCity) {
    const auto dir = scratchDir("cli_demo");
    const RunResult r = runPcvr({"demo", "--out", dir.string(), "--frames", "2"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.out.find("pcvr demo: replayed"), std::string::npos) << r.out;
    EXPECT_EQ(infoOf(dir / "demo_aerial.las")["points"], 300000);
    EXPECT_EQ(infoOf(dir / "demo_aerial.pcvr")["points"], 300000);
    const auto frames = csv(dir / "replay/frames.csv");
    ASSERT_EQ(frames.size(), 3u) << "a header and the 2 frames asked for";
    EXPECT_GT(std::stoull(frames[1][4]), 1000u) << "the first frame draws the city";
    auto img = render::readImage(dir / "replay/frames/000000_left.png");
    ASSERT_TRUE(img.ok()) << img.error().message();
}

/** Writes dir/NAME: the Autzen test scene with patch merged into it. */
std::filesystem::path sceneWith(const std::filesystem::path& dir, const std::string& name,
                                const json& patch) {
    const auto file = writeAutzenScene(dir, name, sharedData("las/1.2-with-color.las"));
    std::ifstream in(file);
    json scene = json::parse(in);
    scene.merge_patch(patch);
    std::ofstream(file) << scene.dump(1);
    return file;
}

RunResult replay(const std::filesystem::path& scene, const std::filesystem::path& trace,
                 const std::filesystem::path& out, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"replay",       scene.string(), "--trace",
                                     trace.string(), "--out",        out.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const RunResult r = runPcvr(args);
    EXPECT_EQ(r.exitCode, 0) << r.err;
    return r;
}

TEST(CliReplay, ImageEveryWritesEveryNthFramesImages) {
    const auto dir = scratchDir("cli_image_every");
    replay(sceneWith(dir, "s.json", json::object()), writeShortTrace(dir), dir / "out",
           {"--image-every", "2"});
    EXPECT_EQ(csv(dir / "out/frames.csv").size(), 4u);
    for (const char* eye : {"left", "right"}) {
        EXPECT_TRUE(
            std::filesystem::exists(dir / "out/frames" / ("000000_" + std::string(eye) + ".png")));
        EXPECT_FALSE(
            std::filesystem::exists(dir / "out/frames" / ("000001_" + std::string(eye) + ".png")));
        EXPECT_TRUE(
            std::filesystem::exists(dir / "out/frames" / ("000002_" + std::string(eye) + ".png")));
    }
}

TEST(CliReplay, SceneKeysStartScaleIpdEffectsAndBackground) {
    const auto dir = scratchDir("cli_scene_keys");
    const auto trace = writeShortTrace(dir);
    replay(sceneWith(dir, "base.json", json::object()), trace, dir / "base");
    const auto base = csv(dir / "base/poses.csv");
    ASSERT_EQ(base[0][13], "rig_scale");
    EXPECT_EQ(std::stod(base[1][13]), 1.0);

    replay(sceneWith(dir, "scale.json", {{"start", {{"scale", 100.0}}}}), trace, dir / "scale");
    EXPECT_EQ(std::stod(csv(dir / "scale/poses.csv")[1][13]), 100.0);

    // The background fills every pixel no point covers; the base scene's is black.
    replay(sceneWith(dir, "bg.json", {{"render", {{"background", {0.0, 0.0, 1.0}}}}}), trace,
           dir / "bg");
    auto blue = render::readImage(dir / "bg/frames/000000_left.png");
    auto black = render::readImage(dir / "base/frames/000000_left.png");
    ASSERT_TRUE(blue.ok() && black.ok());
    for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(blue->at(0, 0, c), c == 2 ? 255 : 0) << c;
        EXPECT_EQ(black->at(0, 0, c), 0) << c;
    }

    // A wider IPD moves both eyes: each eye's image changes (at scale 100, where the eyes of
    // IPD 0.1 m sit 1.8 m further out than those of the default 0.064 m).
    replay(sceneWith(dir, "ipd.json", {{"start", {{"scale", 100.0}}}, {"hmd", {{"ipd_m", 0.1}}}}),
           trace, dir / "ipd");
    for (const char* eye : {"left", "right"}) {
        const std::string f = std::string("frames/000000_") + eye + ".png";
        auto wide = render::readImage(dir / "ipd" / f);
        auto normal = render::readImage(dir / "scale" / f);
        ASSERT_TRUE(wide.ok() && normal.ok());
        EXPECT_NE(wide->pixels, normal->pixels) << eye;
    }

    // Head jitter from the scene's effects: the poses leave the trace's, the same on every run.
    const json jitter = {
        {"hmd", {{"effects", {{"jitter", {{"head", {{"position_std_m", 0.01}}}}}}}}}};
    const auto noisy = sceneWith(dir, "noisy.json", jitter);
    replay(noisy, trace, dir / "noisy1");
    replay(noisy, trace, dir / "noisy2");
    const auto n1 = csv(dir / "noisy1/poses.csv");
    ASSERT_EQ(n1[0][2], "head_x");
    EXPECT_NE(std::stod(n1[1][2]), std::stod(base[1][2]));
    EXPECT_EQ(n1, csv(dir / "noisy2/poses.csv"));
}

TEST(CliView, LocomotionOptionAndWindowSize) {
    const auto dir = scratchDir("cli_view_options");
    const auto scene = sceneWith(dir, "s.json", json::object());
    const std::string sim = "sim:" + sourcePath("scenes/traces/teleport.json").string();
    const RunResult ok =
        runPcvr({"view", scene.string(), "--hmd", sim, "--frames", "3", "--locomotion", "dash"});
    EXPECT_EQ(ok.exitCode, 0) << ok.err;
    const RunResult bad =
        runPcvr({"view", scene.string(), "--hmd", sim, "--frames", "3", "--locomotion", "hover"});
    EXPECT_EQ(bad.exitCode, 2);
    EXPECT_NE(bad.err.find("--locomotion: unknown technique 'hover'"), std::string::npos)
        << bad.err;
    const RunResult tiny = runPcvr({"view", scene.string(), "--width", "10"});
    EXPECT_EQ(tiny.exitCode, 2) << tiny.err;

    std::string why;
    ASSERT_TRUE(ensureXDisplay(why)) << why;
    const RunResult window = runPcvr({"view", scene.string(), "--hmd", "desktop", "--frames", "2",
                                      "--width", "320", "--height", "200"});
    EXPECT_EQ(window.exitCode, 0) << window.err;
    const RunResult stereo =
        runPcvr({"view", scene.string(), "--hmd", "desktop", "--mirror", "stereo", "--frames", "2",
                 "--width", "320", "--height", "200"});
    EXPECT_EQ(stereo.exitCode, 0) << stereo.err;
    const RunResult badMirror =
        runPcvr({"view", scene.string(), "--hmd", sim, "--frames", "3", "--mirror", "both"});
    EXPECT_EQ(badMirror.exitCode, 2);
    EXPECT_NE(badMirror.err.find("--mirror: 'both' is not mono or stereo"), std::string::npos)
        << badMirror.err;
}

}  // namespace
}  // namespace pcvr::test
