// The frame step that replay, view, demo and profile drive, on a real scan and a real store.

#include "app/session/Replay.h"
#include "app/session/Session.h"

#include "cloud/store/StoreBuilder.h"
#include "tests/render/GlTest.h"
#include "tests/session/SessionSupport.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <limits>

namespace pcvr::session {
namespace {

using render::test::GlTest;

/** autzen_trim.las (or a store of it) seen from the south edge, 60 m up, looking north. */
Scene autzenScene(const std::filesystem::path& cloud) {
    return test::autzenFromSouth(cloud);
}

/** A simulated Vive at a small eye size (the step draws at whatever size the headset asks) on
 *  a script: walk 2 m forward in 0.1 s, then turn. */
std::unique_ptr<hmd::Hmd> simulated(std::int64_t frameLimit = 0) {
    return test::scriptedHmd("start 0 1.7 0\nwalk forward 2 in 0.1 s\nturn by 90 in 0.05 s\n",
                             frameLimit);
}

class SessionTest : public GlTest {};

TEST_F(SessionTest, StepMovesTheRigFormsBothEyesAndDraws) {
    auto hmd = simulated();
    ASSERT_TRUE(hmd);
    SessionOptions options;
    options.locomotion = locomotion::Config{};
    options.locomotion->technique = locomotion::Technique::RealWalking;
    auto session =
        Session::create(autzenScene(test::sharedData("las/autzen_trim.las")), *hmd, options);
    ASSERT_TRUE(session.ok()) << session.error().message();
    EXPECT_EQ((*session)->clouds().pointsLoaded, 110'000u);
    EXPECT_EQ((*session)->firstFrameMs(), 0.0);

    std::vector<FrameResult> results;
    std::vector<hmd::FrameInput> inputs;
    auto frames = (*session)->run([&](const hmd::FrameInput& in, const FrameResult& r) {
        inputs.push_back(in);
        results.push_back(r);
        return Status(Ok{});
    });
    ASSERT_TRUE(frames.ok()) << frames.error().message();
    // 0.15 s of script at 90 Hz: frames at 0, 1/90 s ... 0.15 s.
    EXPECT_EQ(*frames, 14);
    ASSERT_EQ(results.size(), 14u);
    EXPECT_GT((*session)->firstFrameMs(), 0.0);
    for (std::size_t i = 0; i < results.size(); ++i) {
        const FrameResult& r = results[i];
        EXPECT_EQ(r.frameIndex, inputs[i].frameIndex);
        EXPECT_EQ(r.displayTimeNs, inputs[i].displayTimeNs);
        // Real walking leaves the rig at the start: the head moves through the tracking space.
        EXPECT_EQ(r.rig.positionWorld, glm::dvec3(636600.0, 848900.0, 460.0));
        const Pose head = r.rig.worldPose(inputs[i].head.pose);
        EXPECT_EQ(r.headWorld.position, head.position);
        const std::array<View, 2> eyes = hmd::eyeViews(*hmd, r.rig, inputs[i].head.pose);
        for (int e = 0; e < 2; ++e) {
            EXPECT_EQ(r.views[e].eyeInWorld.position, eyes[e].eyeInWorld.position);
            EXPECT_EQ(r.views[e].width, 1080);
        }
        EXPECT_EQ(r.times.pointsDrawn, 2 * 110'000u) << "both eyes draw the whole plain file";
        EXPECT_TRUE(r.times.gpuValid) << "replays report each frame's own GPU time";
        EXPECT_EQ(r.times.gpuFrame, r.times.frame);
        EXPECT_FALSE(r.storeTimes);
        EXPECT_GT(r.cpuMs, 0.0);
    }
    // The head walked 2 m north (the rig faces north: heading 0 looks along +Y): 2 m of the
    // data, whose unit is the international foot, so the rig scales a tracking metre to 1/0.3048.
    EXPECT_DOUBLE_EQ(results.front().rig.scale, 1.0 / 0.3048);
    const glm::dvec3 walked =
        results.back().headWorld.position - results.front().headWorld.position;
    EXPECT_NEAR(walked.y, 2.0 / 0.3048, 1e-9);
    EXPECT_NEAR(walked.x, 0.0, 1e-9);
    expectNoGlErrors();
}

TEST_F(SessionTest, SameSceneAndTraceGiveTheSameFramesAndImages) {
    const Scene scene = autzenScene(test::sharedData("las/autzen_trim.las"));
    std::vector<std::vector<std::uint8_t>> images[2];
    std::vector<glm::dvec3> heads[2];
    for (int run = 0; run < 2; ++run) {
        auto hmd = simulated(6);
        ASSERT_TRUE(hmd);
        auto session = Session::create(scene, *hmd, SessionOptions{});
        ASSERT_TRUE(session.ok()) << session.error().message();
        render::StereoRenderer& renderer = (*session)->renderer();
        auto frames = (*session)->run([&](const hmd::FrameInput&, const FrameResult& r) {
            heads[run].push_back(r.headWorld.position);
            for (int e = 0; e < 2; ++e) images[run].push_back(renderer.readColor(e).pixels);
            return Status(Ok{});
        });
        ASSERT_TRUE(frames.ok());
        EXPECT_EQ(*frames, 6) << "the headset's frame limit ends the session";
    }
    ASSERT_EQ(images[0].size(), 12u);
    EXPECT_EQ(heads[0], heads[1]);
    std::size_t lit = 0;
    for (std::size_t i = 0; i < images[0].size(); ++i) {
        ASSERT_FALSE(images[0][i].empty());
        EXPECT_EQ(images[0][i], images[1][i]) << "image " << i;
        for (std::size_t p = 0; p < images[0][i].size(); p += 4) lit += images[0][i][p + 1] > 0;
    }
    EXPECT_GT(lit, 12u * 1000u);
}

TEST_F(SessionTest, ASinkErrorEndsTheSessionWithIt) {
    auto hmd = simulated();
    ASSERT_TRUE(hmd);
    auto session = Session::create(autzenScene(test::sharedData("las/autzen_trim.las")), *hmd,
                                   SessionOptions{});
    ASSERT_TRUE(session.ok());
    int calls = 0;
    auto frames = (*session)->run([&](const hmd::FrameInput&, const FrameResult&) {
        return ++calls == 3 ? Status(badInput("sink", "", "full")) : Status(Ok{});
    });
    ASSERT_FALSE(frames.ok());
    EXPECT_EQ(frames.error().message(), "sink: full");
    EXPECT_EQ(calls, 3);
}

TEST_F(SessionTest, RenderSettingsComeFromTheScene) {
    Scene scene;
    scene.render.pointSize.px = 5.0f;
    scene.render.background = {0.1f, 0.2f, 0.3f};
    scene.render.primitive = render::Primitive::Paraboloid;
    SessionOptions live;
    live.replay = false;
    const render::RenderSettings a = renderSettingsFor(scene, SessionOptions{});
    const render::RenderSettings b = renderSettingsFor(scene, live);
    EXPECT_EQ(a.pointSize.px, 5.0f);
    EXPECT_EQ(a.primitive, render::Primitive::Paraboloid);
    EXPECT_EQ(a.background, glm::vec3(0.1f, 0.2f, 0.3f));
    EXPECT_TRUE(a.syncGpuTimes);
    EXPECT_FALSE(b.syncGpuTimes);
}

TEST_F(SessionTest, StoreScenesStreamThroughTheStoreAndReportItsTimes) {
    const auto dir = test::scratchDir("session_store");
    const auto store = dir / "autzen.pcvr";
    const std::filesystem::path inputs[1] = {test::sharedData("las/autzen_trim.las")};
    cloud::BuildOptions build;
    build.nodePoints = 4096;
    ASSERT_TRUE(cloud::buildStore(inputs, store, build).ok());
    Scene scene = autzenScene(store);
    scene.budgetPoints = 30'000;
    auto hmd = simulated(3);
    ASSERT_TRUE(hmd);
    auto session = Session::create(scene, *hmd, SessionOptions{});
    ASSERT_TRUE(session.ok()) << session.error().message();
    ASSERT_TRUE((*session)->clouds().stores);
    std::vector<FrameResult> results;
    ASSERT_TRUE((*session)
                    ->run([&](const hmd::FrameInput&, const FrameResult& r) {
                        results.push_back(r);
                        return Status(Ok{});
                    })
                    .ok());
    ASSERT_EQ(results.size(), 3u);
    const cloud::Selection& s = (*session)->clouds().stores->selection();
    ASSERT_FALSE(s.nodes.empty());
    EXPECT_LE(s.points, 30'000u);
    ASSERT_TRUE(results[0].storeTimes);
    EXPECT_GT(results[0].storeTimes->uploads, 0u) << "synchronous: the first frame uploads";
    EXPECT_EQ(results.back().times.pointsDrawn, 2 * s.points) << "the selection, in both eyes";
}

/** autzen_trim.las as a store of 4096-point nodes, built once per test binary. */
std::filesystem::path autzenStore() {
    static const std::filesystem::path store = [] {
        const auto path = test::scratchDir("session_autzen") / "autzen.pcvr";
        const std::filesystem::path inputs[1] = {test::sharedData("las/autzen_trim.las")};
        cloud::BuildOptions build;
        build.nodePoints = 4096;
        EXPECT_TRUE(cloud::buildStore(inputs, path, build).ok());
        return path;
    }();
    return store;
}

std::vector<FrameResult> runAll(Session& session) {
    std::vector<FrameResult> results;
    const auto frames = session.run([&](const hmd::FrameInput&, const FrameResult& r) {
        results.push_back(r);
        return Status(Ok{});
    });
    EXPECT_TRUE(frames.ok()) << frames.error().message();
    return results;
}

TEST_F(SessionTest, ADynamicBudgetFollowsTheMeasuredFrameTime) {
    Scene scene = autzenScene(autzenStore());
    scene.budgetPoints = 20'000;
    scene.budgetMode = BudgetMode::Dynamic;
    // A target far below what llvmpipe can do: the budget falls to its floor...
    scene.budgetTargetMs = 0.1;
    scene.budget.minPoints = 5'000;
    scene.budget.maxPoints = 100'000;
    auto hmd = simulated(6);
    auto session = Session::create(scene, *hmd, SessionOptions{});
    ASSERT_TRUE(session.ok()) << session.error().message();
    EXPECT_EQ((*session)->budgetMode(), BudgetMode::Dynamic);
    auto results = runAll(**session);
    ASSERT_EQ(results.size(), 6u);
    EXPECT_EQ(results[0].budget, 20'000u);
    EXPECT_EQ(results.back().budget, 5'000u);
    EXPECT_TRUE(results.back().missed);
    EXPECT_DOUBLE_EQ(results.back().targetMs, 0.1);
    // ... and with one far above, it grows (by at most 1.5 per frame) up to its ceiling.
    scene.budgetTargetMs = 1e4;
    hmd = simulated(6);
    session = Session::create(scene, *hmd, SessionOptions{});
    ASSERT_TRUE(session.ok());
    results = runAll(**session);
    EXPECT_EQ(results[1].budget, 30'000u);
    EXPECT_EQ(results[2].budget, 45'000u);
    EXPECT_FALSE(results.back().missed);
    // A replay's default is fixed, a live session's dynamic.
    Scene plain = autzenScene(autzenStore());
    SessionOptions live;
    live.replay = false;
    EXPECT_EQ(budgetModeFor(plain, SessionOptions{}), BudgetMode::Fixed);
    EXPECT_EQ(budgetModeFor(plain, live), BudgetMode::Dynamic);
}

TEST_F(SessionTest, ResolutionScaleAndTheProfilesHiddenArea) {
    Scene scene = autzenScene(test::sharedData("las/autzen_trim.las"));
    scene.resolutionScale = 0.1;
    scene.render.hiddenArea = true;
    auto hmd = simulated(1);
    auto session = Session::create(scene, *hmd, SessionOptions{});
    ASSERT_TRUE(session.ok()) << session.error().message();
    const auto results = runAll(**session);
    ASSERT_EQ(results.size(), 1u);
    // The Vive's 1080 x 1200 eyes at a tenth of their size.
    EXPECT_EQ(results[0].views[0].width, 108);
    EXPECT_EQ(results[0].views[0].height, 120);
    const render::Image left = (*session)->renderer().readColor(0);
    EXPECT_EQ(left.width, 108);
    // No hidden_area effect asked: the profile's lens masks the corners.
    EXPECT_EQ((*session)->renderer().passNames()[1], "hidden_area");
    for (const auto& [x, y] : {std::pair{0, 0}, {107, 0}, {0, 119}, {107, 119}})
        for (int c = 0; c < 3; ++c) EXPECT_EQ(left.at(x, y, c), 0) << x << "," << y;
}

TEST_F(SessionTest, GeneratedCloudsAreMadeOnceInTheCache) {
    const auto dir = test::scratchDir("session_generated");
    setenv("XDG_CACHE_HOME", dir.c_str(), 1);
    auto doc = nlohmann::json::parse(R"({"format": "pcvr-scene", "version": 1,
        "clouds": [{"generate": {"kind": "indoor", "points": 20000, "seed": 4}}],
        "start": {"bounds_fraction": [0.25, 0.25, 0.0]}})");
    auto scene = parseScene(doc, "gen.json", dir);
    ASSERT_TRUE(scene.ok()) << scene.error().message();
    ASSERT_EQ(scene->clouds.size(), 1u);
    EXPECT_EQ(scene->clouds[0].parent_path(), dir / "pcvr" / "generated");
    auto hmd = simulated(1);
    auto session = Session::create(*scene, *hmd, SessionOptions{});
    ASSERT_TRUE(session.ok()) << session.error().message();
    ASSERT_TRUE(std::filesystem::exists(scene->clouds[0]));
    EXPECT_EQ((*session)->clouds().pointsLoaded, 20'000u);
    const auto made = std::filesystem::last_write_time(scene->clouds[0]);
    // The start is a fraction of the generated bounds.
    const Box3d b = (*session)->clouds().bounds;
    EXPECT_NEAR((*session)->rig().positionWorld.x, b.min.x + 0.25 * b.size().x, 1e-9);
    session->reset();
    hmd = simulated(1);
    session = Session::create(*scene, *hmd, SessionOptions{});
    ASSERT_TRUE(session.ok());
    EXPECT_EQ(std::filesystem::last_write_time(scene->clouds[0]), made) << "reused, not rebuilt";
    unsetenv("XDG_CACHE_HOME");
}

TEST_F(SessionTest, ReplayFilesAppearOnlyWhenCommitted) {
    const auto dir = test::scratchDir("session_replay_files");
    ReplayOptions options;
    options.outDir = dir;
    options.imageEvery = 2;
    auto hmd = simulated(3);
    ASSERT_TRUE(hmd);
    auto session = Session::create(autzenScene(test::sharedData("las/autzen_trim.las")), *hmd,
                                   SessionOptions{});
    ASSERT_TRUE(session.ok());
    auto files = ReplayFiles::create(options);
    ASSERT_TRUE(files.ok()) << files.error().message();
    ASSERT_TRUE((*session)
                    ->run([&](const hmd::FrameInput& in, const FrameResult& r) {
                        return (*files)->add(in, r, (*session)->renderer());
                    })
                    .ok());
    EXPECT_FALSE(std::filesystem::exists(dir / "frames.csv"));
    EXPECT_FALSE(std::filesystem::exists(dir / "poses.csv"));
    ASSERT_TRUE((*files)->commit().ok());
    const std::string poses = test::readFile(dir / "poses.csv");
    EXPECT_EQ(std::count(poses.begin(), poses.end(), '\n'), 4) << poses;
    EXPECT_EQ(poses.rfind("frame,t_ns,head_x,", 0), 0u);
    const std::string frames = test::readFile(dir / "frames.csv");
    EXPECT_EQ(std::count(frames.begin(), frames.end(), '\n'), 4) << frames;
    // Images of frames 0 and 2 (every second frame), both eyes.
    EXPECT_TRUE(std::filesystem::exists(dir / "frames" / "000000_left.png"));
    EXPECT_TRUE(std::filesystem::exists(dir / "frames" / "000000_right.png"));
    EXPECT_FALSE(std::filesystem::exists(dir / "frames" / "000001_left.png"));
    EXPECT_TRUE(std::filesystem::exists(dir / "frames" / "000002_right.png"));
}

// frames.csv's rows wait on disk for the header, not in RAM (an hour's replay is 324,000 frames):
// a pass that first runs late gets its column for every frame (0 before), a pass that runs twice
// in a frame is summed, and accuracy figures (an infinite PSNR too) come through as written.
TEST_F(SessionTest, ReplayFilesKeepEveryRowOfALongReplay) {
    const auto dir = test::scratchDir("session_replay_rows");
    ReplayOptions options;
    options.outDir = dir;
    options.writeImages = false;
    auto hmd = simulated(1);
    ASSERT_TRUE(hmd);
    auto session = Session::create(autzenScene(test::sharedData("las/autzen_trim.las")), *hmd,
                                   SessionOptions{});
    ASSERT_TRUE(session.ok());
    auto files = ReplayFiles::create(options, {"points"}, true);
    ASSERT_TRUE(files.ok()) << files.error().message();
    constexpr int kFrames = 20000;
    for (int i = 0; i < kFrames; ++i) {
        hmd::FrameInput in;
        in.frameIndex = i;
        in.displayTimeNs = i * std::int64_t{11'111'111};
        FrameResult r;
        r.times.pointsDrawn = static_cast<std::uint64_t>(i);
        r.times.passes = {{"points", 1.5}};
        if (i == kFrames - 1) {
            r.times.passes.push_back({"fill", 0.5});
            r.times.passes.push_back({"fill", 0.25});
            r.overlayTimes = {{"vignette", 0.125}};
        }
        render::Accuracy a;
        a.holes = 0.25;
        a.psnrDb = i == 0 ? std::numeric_limits<double>::infinity() : 30.5;
        a.ssim = 0.75;
        r.accuracy = a;
        ASSERT_TRUE((*files)->add(in, r, (*session)->renderer()).ok());
    }
    ASSERT_TRUE((*files)->commit().ok());
    const std::string frames = test::readFile(dir / "frames.csv");
    EXPECT_EQ(std::count(frames.begin(), frames.end(), '\n'), kFrames + 1);
    EXPECT_EQ(frames.rfind("frame,t_ns,cpu_ms,gpu_ms,points,budget,nodes,target_ms,missed,"
                           "gpu_ms_points,gpu_ms_fill,gpu_ms_vignette,holes,psnr_db,ssim\n",
                           0),
              0u)
        << frames.substr(0, 200);
    EXPECT_NE(frames.find("\n0,0,0,0,0,0,0,0,0,1.5,0,0,0.25,inf,0.75\n"), std::string::npos);
    EXPECT_NE(frames.find("\n1,11111111,0,0,1,0,0,0,0,1.5,0,0,0.25,30.5,0.75\n"),
              std::string::npos);
    EXPECT_NE(frames.find("\n19999,222211108889,0,0,19999,0,0,0,0,1.5,0.75,0.125,0.25,30.5,0.75\n"),
              std::string::npos)
        << frames.substr(frames.size() - 200);
}

}  // namespace
}  // namespace pcvr::session
