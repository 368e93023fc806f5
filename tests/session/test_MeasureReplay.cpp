// The bundled measurement session (scenes/traces/measure_session.json in scenes/measure_room.json)
// replayed headlessly: the same measurements.json every time, with the values its description
// states; and the overlays the session draws from the tools.

#include "app/session/Replay.h"
#include "app/session/Scene.h"
#include "app/session/Session.h"
#include "app/session/SessionOverlay.h"
#include "hmd/Profiles.h"
#include "hmd/Script.h"
#include "hmd/SimulatedHmd.h"
#include "hmd/Trace.h"
#include "render/GlContext.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

namespace pcvr::session {
namespace {

std::string replayMeasurements(const std::string& name) {
    auto scene = loadScene(pcvr::test::sourcePath("scenes/measure_room.json"));
    EXPECT_TRUE(scene.ok()) << (scene.ok() ? "" : scene.error().message());
    if (!scene.ok()) return {};
    auto trace = hmd::loadTrace(pcvr::test::sourcePath("scenes/traces/measure_session.json"));
    EXPECT_TRUE(trace.ok()) << (trace.ok() ? "" : trace.error().message());
    if (!trace.ok()) return {};
    auto profile = hmd::profileByName(scene->hmdProfile);
    EXPECT_TRUE(profile.ok());
    hmd::SimulatedHmd hmd(*profile, *trace);
    ReplayOptions options;
    options.outDir = pcvr::test::scratchDir(name);
    options.writeImages = false;
    auto summary = runReplay(*scene, hmd, options);
    EXPECT_TRUE(summary.ok()) << (summary.ok() ? "" : summary.error().message());
    std::ifstream in(options.outDir / "measurements.json");
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

TEST(MeasureReplay, TheBundledSessionMeasuresWhatItsDescriptionSays) {
    const std::string first = replayMeasurements("measure_replay_a");
    const std::string second = replayMeasurements("measure_replay_b");
    ASSERT_FALSE(first.empty());
    EXPECT_EQ(first, second);  // byte for byte

    const nlohmann::json doc = nlohmann::json::parse(first);
    const auto& ms = doc["measurements"];
    ASSERT_EQ(ms.size(), 3u) << first;
    // Distance: floor spots (-1, 0, -1.5) and (1, 0, -1.5) in tracking space, 2 m apart.
    EXPECT_EQ(ms[0]["kind"], "distance");
    EXPECT_NEAR(ms[0]["length_m"].get<double>(), 2.0, 1e-3);
    ASSERT_EQ(ms[0]["points"].size(), 2u);
    EXPECT_NEAR(ms[0]["points"][0][0].get<double>(), 5e6 - 1.0, 1e-3);
    EXPECT_NEAR(ms[0]["points"][0][1].get<double>(), 5e6 + 1.5, 1e-3);
    EXPECT_NEAR(ms[0]["points"][0][2].get<double>(), 100.0, 1e-3);
    // Area: a 1 m square on the wall (y = 5e6 + 4), a vertical plane.
    EXPECT_EQ(ms[1]["kind"], "area");
    EXPECT_NEAR(ms[1]["area_m2"].get<double>(), 1.0, 1e-3);
    ASSERT_EQ(ms[1]["edges_m"].size(), 4u);
    for (const auto& e : ms[1]["edges_m"]) EXPECT_NEAR(e.get<double>(), 1.0, 1e-3);
    EXPECT_EQ(ms[1]["points"].size(), 4u);  // the sky pick missed, the deleted distance is gone
    for (const auto& p : ms[1]["points"]) EXPECT_NEAR(p[1].get<double>(), 5e6 + 4.0, 1e-3);
    // Tape: hands 0.6 m apart.
    EXPECT_EQ(ms[2]["kind"], "tape");
    EXPECT_NEAR(ms[2]["length_m"].get<double>(), 0.6, 1e-6);
}

}  // namespace
}  // namespace pcvr::session

namespace pcvr::session {
namespace {

TEST(SessionOverlay, TheTapeShowsItsMarkingsAndLength) {
    interaction::ToolSettings s;
    s.tool = interaction::Tool::Tape;
    interaction::Tools tools(s);
    locomotion::Locomotion loco;
    Rig rig;
    rig.positionWorld = {5e6, 5e6, 100.0};
    hmd::FrameInput in;
    in.head = {Pose{{0, 1.7, 0}}, true};
    in.controllers[0] = {Pose{{-0.3, 1.2, -0.4}}, true};
    in.controllers[1] = {Pose{{0.3, 1.2, -0.4}}, true};
    in.buttons[0].grip = in.buttons[1].grip = true;
    tools.update(in, rig, nullptr);
    loco.update(in, rig);
    const render::OverlayScene o = overlayFor(tools, loco, rig, rig.worldPose(in.head.pose));
    ASSERT_EQ(o.labels.size(), 1u);
    EXPECT_EQ(o.labels[0].text, "0.600 m");
    // The tape and a tick every 0.05 m (12 intervals): 1 + 13 lines.
    EXPECT_EQ(o.lines.size(), 14u);
    EXPECT_EQ(lengthLabel(12.3456), "12.346 m");
    EXPECT_EQ(areaLabel(1.0), "1.000 m2");
}

TEST(SessionOverlay, NothingToShowIsAnEmptyScene) {
    interaction::ToolSettings s;
    s.tool = interaction::Tool::None;
    interaction::Tools tools(s);
    locomotion::Locomotion loco;
    Rig rig;
    hmd::FrameInput in;
    in.head = {Pose{{0, 1.7, 0}}, true};
    tools.update(in, rig, nullptr);
    loco.update(in, rig);
    EXPECT_TRUE(overlayFor(tools, loco, rig, rig.worldPose(in.head.pose)).empty());
}

/** Runs scene on trace in a session of its own; whether the overlay renderer was made. */
bool overlayMade(Scene scene, const std::string& trace) {
    auto context = render::GlContext::createHeadless();
    EXPECT_TRUE(context.ok());
    if (!context.ok()) return false;
    auto t = hmd::loadTrace(pcvr::test::sourcePath("scenes/traces/" + trace));
    EXPECT_TRUE(t.ok());
    auto profile = hmd::profileByName(scene.hmdProfile);
    hmd::SimulatedHmd hmd(*profile, *t, 30);
    auto session = Session::create(scene, hmd, SessionOptions{});
    EXPECT_TRUE(session.ok()) << (session.ok() ? "" : session.error().message());
    if (!session.ok()) return false;
    EXPECT_TRUE((*session)->run().ok());
    return (*session)->overlayAllocated();
}

TEST(SessionOverlay, MadeOnlyWhenAFrameHasSomethingToShow) {
    auto scene = loadScene(pcvr::test::sourcePath("scenes/measure_room.json"));
    ASSERT_TRUE(scene.ok());
    // The measurement session: the tool hand's ray from the first frame.
    EXPECT_TRUE(overlayMade(*scene, "measure_session.json"));
    // No tool, standing still: nothing to overlay, nothing allocated.
    scene->interaction.tool = interaction::Tool::None;
    EXPECT_FALSE(overlayMade(*scene, "measure_session.json"));
}

}  // namespace
}  // namespace pcvr::session

namespace pcvr::session {
namespace {

TEST(SessionMenu, DeskKeyF5CyclesTheLocomotionTechnique) {
    auto scene = loadScene(pcvr::test::sourcePath("scenes/measure_room.json"));
    ASSERT_TRUE(scene.ok());
    auto context = render::GlContext::createHeadless();
    ASSERT_TRUE(context.ok());
    // Walking (the scene's), F5 twice: flying, then teleport; F5 held counts once.
    auto trace = hmd::parseScriptText(
        "key F5 for 0.2 s\nhold 0.1 s\nkey F5 for 0.1 s\nhold 0.1 s\n", "menu.pcvrscript", 90.0);
    ASSERT_TRUE(trace.ok()) << trace.error().message();
    auto profile = hmd::profileByName(scene->hmdProfile);
    hmd::SimulatedHmd hmd(*profile, *trace);
    auto session = Session::create(*scene, hmd, SessionOptions{});
    ASSERT_TRUE(session.ok()) << session.error().message();
    ASSERT_EQ((*session)->clouds().locomotion->technique(), locomotion::Technique::RealWalking);
    ASSERT_TRUE((*session)->run().ok());
    EXPECT_EQ((*session)->clouds().locomotion->technique(), locomotion::Technique::PointTeleport);
}

}  // namespace
}  // namespace pcvr::session
