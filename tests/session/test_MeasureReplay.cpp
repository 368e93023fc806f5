// The bundled measurement session (scenes/traces/measure_session.json in scenes/measure_room.json)
// replayed headlessly: the same measurements.json every time, with the values its description
// states; and the overlays the session draws from the tools.

#include "app/session/CloudUnits.h"
#include "app/session/Replay.h"
#include "app/session/Scene.h"
#include "app/session/Session.h"
#include "app/session/SessionOverlay.h"
#include "cloud/io/Reader.h"
#include "hmd/Profiles.h"
#include "hmd/Script.h"
#include "hmd/SimulatedHmd.h"
#include "hmd/Trace.h"
#include "render/GlContext.h"
#include "tests/render/GlTest.h"
#include "tests/session/PlaneFile.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <sstream>

namespace pcvr::session {
namespace {

/** measurements.json of scene replayed on trace (no images) into scratch folder `name`. */
std::string replayedMeasurements(const Scene& scene, const hmd::Trace& trace,
                                 const std::string& name) {
    auto profile = hmd::profileByName(scene.hmdProfile);
    EXPECT_TRUE(profile.ok());
    hmd::SimulatedHmd hmd(*profile, trace);
    ReplayOptions options;
    options.outDir = pcvr::test::scratchDir(name);
    options.writeImages = false;
    auto summary = runReplay(scene, hmd, options);
    EXPECT_TRUE(summary.ok()) << (summary.ok() ? "" : summary.error().message());
    return pcvr::test::readFile(options.outDir / "measurements.json");
}

std::string replayMeasurements(const std::string& name) {
    auto scene = loadScene(pcvr::test::sourcePath("scenes/measure_room.json"));
    EXPECT_TRUE(scene.ok()) << (scene.ok() ? "" : scene.error().message());
    if (!scene.ok()) return {};
    auto trace = hmd::loadTrace(pcvr::test::sourcePath("scenes/traces/measure_session.json"));
    EXPECT_TRUE(trace.ok()) << (trace.ok() ? "" : trace.error().message());
    if (!trace.ok()) return {};
    return replayedMeasurements(*scene, *trace, name);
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
    const render::OverlayScene o = overlayFor(tools, loco, rig, in);
    ASSERT_EQ(o.labels.size(), 1u);
    EXPECT_EQ(o.labels[0].text, "0.600 m");
    // The band (two triangles) ruled with a mark every 0.05 m (12 intervals) and a half mark
    // between: 25 marks of two triangles; both controllers' models (three boxes each).
    EXPECT_EQ(o.triangles.size(), 2u + 2u * 25u);
    EXPECT_TRUE(o.lines.empty());
    EXPECT_EQ(o.solids.size(), 2u * 3u * 12u);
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
    EXPECT_TRUE(overlayFor(tools, loco, rig, in).empty());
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
    // No tool, no controller models, standing still: nothing to overlay, nothing allocated.
    scene->interaction.tool = interaction::Tool::None;
    scene->interaction.controllerModels = false;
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

namespace pcvr::session {
namespace {

/** Each frame's result and frames.csv of scene replayed on a script, and the session after. */
struct MenuRun {
    std::vector<FrameResult> frames;
    std::vector<hmd::FrameInput> inputs;
    std::vector<render::Primitive> primitives;  ///< the renderer's, each frame
    std::vector<render::Image> lefts;           ///< each frame's left eye
    std::vector<interaction::Measurement> measurements;
    std::string csv;
    std::vector<Rig> rigs;
    locomotion::Technique technique{};
    render::Primitive primitive{};
    std::vector<render::EffectSettings> effects;
};

MenuRun runMenuScript(const Scene& scene, const std::string& script, const std::string& name,
                      const std::filesystem::path& measurementsFile = {}) {
    MenuRun out;
    auto context = render::GlContext::createHeadless();
    EXPECT_TRUE(context.ok());
    if (!context.ok()) return out;
    auto trace = hmd::parseScriptText(script, name + ".pcvrscript", 90.0);
    EXPECT_TRUE(trace.ok()) << trace.error().message();
    if (!trace.ok()) return out;
    auto profile = hmd::profileByName(scene.hmdProfile);
    hmd::SimulatedHmd hmd(*profile, *trace);
    SessionOptions sessionOptions;
    sessionOptions.measurementsFile = measurementsFile;
    auto session = Session::create(scene, hmd, sessionOptions);
    EXPECT_TRUE(session.ok()) << (session.ok() ? "" : session.error().message());
    if (!session.ok()) return out;
    ReplayOptions options;
    options.outDir = pcvr::test::scratchDir(name);
    options.writeImages = false;
    auto files = ReplayFiles::create(options, (*session)->renderer().passNames());
    EXPECT_TRUE(files.ok());
    EXPECT_TRUE((*session)
                    ->run([&](const hmd::FrameInput& in, const FrameResult& r) {
                        out.frames.push_back(r);
                        out.inputs.push_back(in);
                        out.primitives.push_back((*session)->renderer().settings().primitive);
                        out.lefts.push_back((*session)->renderer().readColor(0));
                        out.rigs.push_back((*session)->rig());
                        return (*files)->add(in, r, (*session)->renderer());
                    })
                    .ok());
    EXPECT_TRUE((*files)->commit().ok());
    out.csv = pcvr::test::readFile(options.outDir / "frames.csv");
    out.technique = (*session)->clouds().locomotion->technique();
    out.primitive = (*session)->renderer().settings().primitive;
    out.effects = (*session)->scene().render.effects;
    out.measurements = (*session)->tools().measurements();
    return out;
}

bool ran(const FrameResult& r, const std::string& pass) {
    return std::any_of(r.overlayTimes.begin(), r.overlayTimes.end(),
                       [&](const render::PassTime& t) { return t.name == pass; });
}

/** The values of frames.csv's column `name`, one per frame. */
std::vector<double> column(const std::string& csv, const std::string& name) {
    std::istringstream in(csv);
    std::string line;
    std::getline(in, line);
    std::vector<std::string> header;
    for (std::istringstream h(line); std::getline(h, line, ',');) header.push_back(line);
    const auto at = std::find(header.begin(), header.end(), name);
    if (at == header.end()) return {};
    const auto index = static_cast<std::size_t>(at - header.begin());
    std::vector<double> values;
    while (std::getline(in, line)) {
        std::istringstream row(line);
        std::string cell;
        for (std::size_t i = 0; i <= index && std::getline(row, cell, ','); ++i) {
        }
        values.push_back(std::stod(cell));
    }
    return values;
}

TEST(SessionMenu, ThePanelSwitchesLocomotionPointsAndEffectsFromTheOtherHand) {
    auto scene = loadScene(pcvr::test::sourcePath("scenes/measure_room.json"));
    ASSERT_TRUE(scene.ok());
    // The tool is the left hand's (locomotion casts with the right), so the menu is the right
    // hand's. Rows: tool, measure, triangulation, locomotion, points, size, fill, edl, ...
    const std::string down = "touch right axis 0 -0.9 for 0.1 s\nhold 0.1 s\n";
    const std::string script = "press right menu for 0.1 s\nhold 0.1 s\n" + down + down + down +
                               "press right trigger 1 for 0.1 s\nhold 0.1 s\n" +         // flying
                               down + "press right trigger 1 for 0.1 s\nhold 0.1 s\n" +  // points
                               down + down + down +
                               "touch right axis 0.9 0 for 0.1 s\nhold 0.1 s\n" +
                               "press right menu for 0.1 s\nhold 0.3 s\n";
    const MenuRun run = runMenuScript(*scene, script, "session_menu");
    ASSERT_FALSE(run.frames.empty());
    // Walking -> flying; round (the scene's) -> paraboloid; edl switched on.
    EXPECT_EQ(run.technique, locomotion::Technique::JoystickFlying);
    EXPECT_EQ(run.primitive, render::Primitive::Paraboloid);
    ASSERT_EQ(run.effects.size(), 1u);
    EXPECT_EQ(run.effects[0].kind, render::EffectKind::Edl);
    // The second trigger pull happened while flying: the menu kept it from flying the rig.
    for (const Rig& rig : run.rigs) {
        EXPECT_EQ(rig.positionWorld, run.rigs.front().positionWorld);
        EXPECT_EQ(rig.headingDeg, run.rigs.front().headingDeg);
    }
    // The panel's pass ran while the menu was open only: from the first frame (the press) to
    // the close, not after.
    EXPECT_TRUE(ran(run.frames[1], "menu"));
    EXPECT_TRUE(ran(run.frames[run.frames.size() / 2], "menu"));
    EXPECT_FALSE(ran(run.frames.back(), "menu"));
    // frames.csv: a column for the menu, the tool's ray ("overlay") and the effect switched on
    // at run time, each with the GPU time of the frames it ran in and 0 in the others.
    const std::vector<double> menu = column(run.csv, "gpu_ms_menu");
    const std::vector<double> edl = column(run.csv, "gpu_ms_edl");
    ASSERT_EQ(menu.size(), run.frames.size()) << run.csv.substr(0, 300);
    ASSERT_EQ(edl.size(), run.frames.size());
    EXPECT_EQ(column(run.csv, "gpu_ms_controllers").size(), run.frames.size());
    EXPECT_GT(menu[1], 0.0);
    EXPECT_EQ(menu.back(), 0.0);
    EXPECT_EQ(edl.front(), 0.0);
    EXPECT_GT(edl.back(), 0.0);
}

/** The open menu's panel for a frame: the session's rows (kCommands), the right hand's. */
render::OverlayScene::Panel panelAt(const hmd::FrameInput& in, const Rig& rig) {
    interaction::Menu menu;
    menu.setRows(std::vector<interaction::MenuRow>(kCommands.size(), {"row", {"value"}, 0}));
    hmd::FrameInput open;
    open.buttons[hmd::kRightHand].menu = true;
    menu.update(open);
    return *menuPanel(menu, in, rig);
}

/** The middle of row `row` of panel, in tracking space (a script points there). */
glm::dvec3 rowInTracking(const render::OverlayScene::Panel& p, int row, const Rig& rig) {
    const glm::dvec3 world =
        p.topLeft + p.right * (0.5 * p.widthM) + p.down * (p.rowHeightM * (0.25 + row + 0.5));
    return rig.worldFromTracking().inverse().transformPoint(world);
}

std::string pointAt(const glm::dvec3& t) {
    char text[160];
    std::snprintf(text, sizeof text, "point left at %.6f %.6f %.6f in 0.1 s\nhold 0.05 s\n", t.x,
                  t.y, t.z);
    return text;
}

TEST(SessionMenu, TheToolRayClicksRowsAndTheToolsMeasureWithThem) {
    auto scene = loadScene(pcvr::test::sourcePath("scenes/measure_room.json"));
    ASSERT_TRUE(scene.ok());
    scene->render.primitive = render::Primitive::Square;
    // Where the panel floats: over the right hand held ahead (0.5 m; the left hand points from
    // 0.3 m), the head at 1.7 m looking ahead; the rig as the session starts it.
    hmd::FrameInput pose;
    pose.head = {Pose{{0.0, 1.7, 0.0}}, true};
    pose.controllers[hmd::kRightHand] = {Pose{{0.15, 1.35, -0.5}}, true};
    const Rig rig = startRig(*scene, Box3d{}, 1.0);
    const render::OverlayScene::Panel panel = panelAt(pose, rig);
    const auto row = [](Command c) { return static_cast<int>(c); };
    const std::string click = "press left trigger 1 for 0.1 s\nhold 0.1 s\n";
    const std::string script =
        "hand right at 0.15 -0.35 -0.5\nhold 0.1 s\npress right menu for 0.1 s\nhold 0.1 s\n" +
        pointAt(rowInTracking(panel, row(Command::MeasureMode), rig)) + click +  // area
        pointAt(rowInTracking(panel, row(Command::Points), rig)) + click +       // round
        "press right menu for 0.1 s\nhold 0.1 s\n" +
        "point left at -1 0 -1.5 in 0.1 s\nhold 0.05 s\n" + click +
        "point left at 1 0 -1.5 in 0.1 s\nhold 0.05 s\n" + click +
        "point left at 1 0 -3 in 0.1 s\nhold 0.05 s\n" + click;
    const MenuRun run = runMenuScript(*scene, script, "session_menu_pointer");
    ASSERT_FALSE(run.frames.empty());
    // The measurement is an area, on the room's floor points, and the primitive went from
    // square to round while the menu was open.
    ASSERT_EQ(run.measurements.size(), 1u);
    EXPECT_EQ(run.measurements[0].kind, interaction::MeasureKind::Area);
    EXPECT_EQ(run.measurements[0].points.size(), 3u);
    EXPECT_NEAR(run.measurements[0].areaM2, 1.5, 1e-9);
    EXPECT_EQ(run.primitives.front(), render::Primitive::Square);
    EXPECT_EQ(run.primitives.back(), render::Primitive::Round);
    // No pick while the menu was clicked: one area of three points, nothing else.
    // The panel's pixels: where its middle lands, the open menu's frame differs from the
    // first frame's, and the panel covers most of the box its corners project to.
    const std::size_t openFrame = 20;
    ASSERT_GT(run.frames.size(), openFrame);
    ASSERT_TRUE(std::any_of(run.frames[openFrame].overlayTimes.begin(),
                            run.frames[openFrame].overlayTimes.end(),
                            [](const render::PassTime& t) { return t.name == "menu"; }));
    const View& view = run.frames[openFrame].views[0];
    const glm::dvec3 far = panel.topLeft + panel.right * panel.widthM +
                           panel.down * (panel.rowHeightM * (kCommands.size() + 0.5));
    const glm::dvec2 a = render::test::projectToPixel(view, panel.topLeft);
    const glm::dvec2 b = render::test::projectToPixel(view, far);
    int inside = 0, differ = 0;
    const render::Image& before = run.lefts.front();
    const render::Image& open = run.lefts[openFrame];
    for (int y = static_cast<int>(std::min(a.y, b.y)) + 1; y < static_cast<int>(std::max(a.y, b.y));
         ++y)
        for (int x = static_cast<int>(std::min(a.x, b.x)) + 1;
             x < static_cast<int>(std::max(a.x, b.x)); ++x) {
            if (x < 0 || y < 0 || x >= open.width || y >= open.height) continue;
            ++inside;
            for (int c = 0; c < 3; ++c)
                if (std::abs(open.at(x, y, c) - before.at(x, y, c)) > 8) {
                    ++differ;
                    break;
                }
        }
    ASSERT_GT(inside, 30);
    EXPECT_GT(differ, inside * 8 / 10);
}

TEST(SessionMenu, DeskKeyPSwitchesTheSizeModeAndStoresSpaceAdaptively) {
    // The room as a store (built on first use): P twice, fixed -> attenuated -> adaptive; the
    // store's nodes carry their spacing from then on. F2 and F4 together, the tools' switches
    // (their commands, no longer read by the tools): tape, Bowyer-Watson.
    auto scene = loadScene(pcvr::test::sourcePath("scenes/measure_room.json"));
    ASSERT_TRUE(scene.ok());
    scene->storeAbovePoints = 1000;
    scene->storeDir = pcvr::test::scratchDir("session_size_mode") / "stores";
    auto context = render::GlContext::createHeadless();
    ASSERT_TRUE(context.ok());
    auto trace = hmd::parseScriptText(
        "hold 0.05 s\nkey P for 0.1 s\nhold 0.1 s\nkey P for 0.1 s\n"
        "hold 0.1 s\nkey F2 F4 for 0.1 s\nhold 0.1 s\n",
        "size.pcvrscript", 90.0);
    ASSERT_TRUE(trace.ok()) << trace.error().message();
    hmd::SimulatedHmd hmd(*hmd::profileByName(scene->hmdProfile), *trace);
    auto session = Session::create(*scene, hmd, SessionOptions{});
    ASSERT_TRUE(session.ok()) << session.error().message();
    ASSERT_TRUE((*session)->clouds().stores);
    std::vector<render::SizeMode> modes;
    std::vector<double> spacing;
    ASSERT_TRUE((*session)
                    ->run([&](const hmd::FrameInput&, const FrameResult&) {
                        modes.push_back((*session)->renderer().settings().pointSize.mode);
                        double most = 0.0;
                        for (const render::DrawNode& n : (*session)->clouds().stores->drawList())
                            most = std::max(most, n.spacingM);
                        spacing.push_back(most);
                        return Status(Ok{});
                    })
                    .ok());
    ASSERT_FALSE(modes.empty());
    EXPECT_EQ(modes.front(), render::SizeMode::Fixed);
    EXPECT_NE(std::find(modes.begin(), modes.end(), render::SizeMode::Attenuated), modes.end());
    EXPECT_EQ(modes.back(), render::SizeMode::Adaptive);
    EXPECT_EQ((*session)->commandState(Command::Size).current, 2);
    EXPECT_EQ(spacing.front(), 0.0);
    EXPECT_GT(spacing.back(), 0.0);
    EXPECT_EQ((*session)->tools().settings().tool, interaction::Tool::Tape);
    EXPECT_EQ((*session)->tools().settings().triangulation,
              interaction::Triangulation::BowyerWatson);
}

TEST(SessionMenu, ASaveIsShownForThreeSecondsAndLateOverlaysGetTheirColumns) {
    // Nothing is overlaid at first (no models, no ray); then the tool's ray (its trigger
    // touched), flying with the comfort vignette, and F12 with its notice. frames.csv has a
    // column for each of those passes, 0 in the frames it did not run.
    auto scene = loadScene(pcvr::test::sourcePath("scenes/measure_room.json"));
    ASSERT_TRUE(scene.ok());
    scene->interaction.controllerModels = false;
    scene->locomotion.technique = locomotion::Technique::JoystickFlying;
    const std::filesystem::path file =
        pcvr::test::scratchDir("session_notice") / "measurements.json";
    const std::string script =
        "hold 0.2 s\npress left trigger 0.2 for 0.1 s\nhold 0.1 s\n"
        "press right trigger 1 for 0.3 s\nhold 0.2 s\nkey F12 for 0.1 s\nhold 3.5 s\n";
    const MenuRun run = runMenuScript(*scene, script, "session_notice", file);
    ASSERT_GT(run.frames.size(), 400u);
    EXPECT_TRUE(std::filesystem::exists(file));
    for (const char* pass : {"gpu_ms_overlay", "gpu_ms_vignette", "gpu_ms_labels"}) {
        const std::vector<double> ms = column(run.csv, pass);
        ASSERT_EQ(ms.size(), run.frames.size()) << pass << "\n" << run.csv.substr(0, 300);
        EXPECT_EQ(ms.front(), 0.0) << pass;
        EXPECT_GT(*std::max_element(ms.begin(), ms.end()), 0.0) << pass;
    }
    // The notice: from the frame F12 was read for 3 s of display time, then gone.
    std::size_t first = run.frames.size(), last = 0;
    for (std::size_t i = 0; i < run.frames.size(); ++i)
        if (ran(run.frames[i], "labels")) {
            first = std::min(first, i);
            last = i;
        }
    ASSERT_LT(first, run.frames.size());
    const double shownS = (run.frames[last].displayTimeNs - run.frames[first].displayTimeNs) * 1e-9;
    EXPECT_NEAR(shownS, 3.0, 0.02);
    EXPECT_LT(last + 1, run.frames.size());
    EXPECT_TRUE(run.inputs[first].desktop.keysDown == std::vector<std::string>{"F12"});
}

TEST(SessionMenu, DeskKeysSwitchThePrimitiveAndSaveTheMeasurements) {
    auto scene = loadScene(pcvr::test::sourcePath("scenes/measure_room.json"));
    ASSERT_TRUE(scene.ok());
    // F6 twice: round -> paraboloid -> square. Then a distance on the floor (2 m), F12 saves it;
    // a second distance is measured after the save.
    const std::filesystem::path file =
        pcvr::test::scratchDir("session_menu_save") / "measurements.json";
    std::filesystem::remove(file);
    const std::string script =
        "key F6 for 0.1 s\nhold 0.1 s\nkey F6 for 0.1 s\nhold 0.1 s\n"
        "point left at -1 0 -1.5 in 0.2 s\npress left trigger 1 for 0.1 s\nhold 0.1 s\n"
        "point left at 1 0 -1.5 in 0.2 s\npress left trigger 1 for 0.1 s\nhold 0.1 s\n"
        "key F12 for 0.1 s\nhold 0.1 s\n"
        "point left at 0 0 -2 in 0.2 s\npress left trigger 1 for 0.1 s\nhold 0.1 s\n"
        "point left at 0 0 -3 in 0.2 s\npress left trigger 1 for 0.1 s\nhold 0.1 s\n";
    const MenuRun run = runMenuScript(*scene, script, "session_menu_keys", file);
    EXPECT_EQ(run.primitive, render::Primitive::Square);
    ASSERT_TRUE(std::filesystem::exists(file));
    const nlohmann::json saved = nlohmann::json::parse(pcvr::test::readFile(file));
    ASSERT_EQ(saved["measurements"].size(), 1u);
    EXPECT_NEAR(saved["measurements"][0]["length_m"].get<double>(), 2.0, 1e-3);
}

}  // namespace
}  // namespace pcvr::session

namespace pcvr::session {
namespace {

TEST(MeasureReplay, AGeographicCloudMeasuresInMetresAndWritesItsDegrees) {
    // las/epsg_4326.las: longitude and latitude (degrees), z metres; viewed in a local frame
    // about its header box's centre. From 100 m above that centre (the ground is at 39..78 m)
    // the tool hand picks straight down and 45 degrees aside.
    const nlohmann::json doc = {
        {"format", "pcvr-scene"},
        {"version", 1},
        {"clouds", {{{"path", pcvr::test::sharedData("las/epsg_4326.las").string()}}}},
        {"start", {{"position", {0.0, 0.0, 100.0}}, {"heading_deg", 0.0}, {"scale", 1.0}}},
        {"hmd", {{"profile", "vive"}, {"resolution_scale", 0.05}}},
        {"interaction", {{"tool", "measure"}, {"measure_mode", "distance"}}}};
    auto scene = parseScene(doc, "geo.json", "/");
    ASSERT_TRUE(scene.ok()) << scene.error().message();
    auto trace = hmd::parseScriptText(
        "point left at -0.2 -100 -0.3 in 0.1 s\npress left trigger 1 for 0.1 s\nhold 0.1 s\n"
        "point left at -100.2 -100 -0.3 in 0.1 s\npress left trigger 1 for 0.1 s\nhold 0.1 s\n",
        "geo.pcvrscript", 90.0);
    ASSERT_TRUE(trace.ok()) << trace.error().message();
    auto profile = hmd::profileByName("vive");
    hmd::SimulatedHmd hmd(*profile, *trace);
    ReplayOptions options;
    options.outDir = pcvr::test::scratchDir("measure_geographic");
    options.writeImages = false;
    auto summary = runReplay(*scene, hmd, options);
    ASSERT_TRUE(summary.ok()) << summary.error().message();
    const nlohmann::json out =
        nlohmann::json::parse(pcvr::test::readFile(options.outDir / "measurements.json"));
    const auto& ms = out["measurements"];
    ASSERT_EQ(ms.size(), 1u) << out.dump();
    ASSERT_EQ(ms[0]["points"].size(), 2u);
    // The file's header box, degrees and metres.
    const Box3d file{{-94.6834654, 31.0367341, 39.0810002}, {-94.6606311, 31.0473291, 78.1190002}};
    std::array<glm::dvec3, 2> deg;
    for (int i = 0; i < 2; ++i) {
        const auto& p = ms[0]["points"][i];
        deg[i] = {p[0].get<double>(), p[1].get<double>(), p[2].get<double>()};
        EXPECT_GE(deg[i].x, file.min.x);
        EXPECT_LE(deg[i].x, file.max.x);
        EXPECT_GE(deg[i].y, file.min.y);
        EXPECT_LE(deg[i].y, file.max.y);
        EXPECT_GE(deg[i].z, file.min.z - 1.0);
        EXPECT_LE(deg[i].z, file.max.z + 1.0);
    }
    // The length is metres: the local frame's distance between the degrees written (to 1e-9
    // relative: the points round-trip), and a sphere's great circle agrees within 0.5 %.
    auto wgs84 = geo::crsFromEpsg(4326);
    ASSERT_TRUE(wgs84);
    auto local = geo::LocalFrame::about(*wgs84, file.center());
    ASSERT_TRUE(local) << local.error().message();
    const geo::LocalFrame& frame = *local;
    const double length = ms[0]["length_m"].get<double>();
    EXPECT_NEAR(length, glm::length(frame.toLocal(deg[1]) - frame.toLocal(deg[0])), 1e-9 * length);
    // 45 degrees aside, the ground 23..62 m below the hand.
    EXPECT_GT(length, 15.0);
    EXPECT_LT(length, 150.0);
    const double rad = std::numbers::pi / 180.0;
    const double dLat = (deg[1].y - deg[0].y) * rad, dLon = (deg[1].x - deg[0].x) * rad;
    const double h = std::sin(dLat / 2) * std::sin(dLat / 2) +
                     std::cos(deg[0].y * rad) * std::cos(deg[1].y * rad) * std::sin(dLon / 2) *
                         std::sin(dLon / 2);
    const double ground = 2.0 * 6371008.8 * std::asin(std::sqrt(h));
    const double sphere = std::hypot(ground, deg[1].z - deg[0].z);
    EXPECT_NEAR(length, sphere, 0.005 * sphere);
}

}  // namespace
}  // namespace pcvr::session

namespace pcvr::session {
namespace {

/** The held-out check of issue 24: a 12 x 12 m plane of points on a 4 cm grid at
 *  (5e6, 5e6, 100), as a LAS file of 0.1 mm steps. */
const std::filesystem::path& heldOutPlane() {
    static const std::filesystem::path file =
        test::writePlaneLas(pcvr::test::scratchDir("held_out_plane") / "plane.las",
                            glm::dvec3(5e6, 5e6, 100.0), 150, 0.04);
    return file;
}

/** The check replayed: a standing user (eyes 1.7 m, the left hand's ray) picks the floor 2 m and
 *  5 m ahead (a distance of 3 m, grazing the plane at about 31 and 13 degrees), then the
 *  corners of a 2 x 3 m rectangle as an area. The measurements written, and the plane's points
 *  as the file holds them. */
nlohmann::json replayHeldOut(const std::string& name, const std::string& pick,
                             std::uint64_t storeAbovePoints) {
    const nlohmann::json doc = {
        {"format", "pcvr-scene"},
        {"version", 1},
        {"clouds", {{{"path", heldOutPlane().string()}}}},
        {"start", {{"position", {5e6, 5e6, 100.0}}, {"heading_deg", 0.0}, {"scale", 1.0}}},
        {"hmd", {{"profile", "vive"}, {"resolution_scale", 0.05}}},
        {"interaction", {{"tool", "measure"}, {"measure_mode", "distance"}, {"pick", pick}}},
        {"budget", {{"points", 100000}, {"mode", "fixed"}}}};
    auto scene = parseScene(doc, name + ".json", "/");
    EXPECT_TRUE(scene.ok()) << scene.error().message();
    if (!scene) return {};
    scene->storeAbovePoints = storeAbovePoints;
    scene->storeDir = pcvr::test::scratchDir(name) / "stores";
    std::string script;
    const auto pickAt = [&](const char* at) {
        script += std::string("point left at ") + at + " in 0.1 s\npress left trigger 1 for " +
                  "0.1 s\nhold 0.1 s\n";
    };
    pickAt("0 0 -2");
    pickAt("0 0 -5");
    script += "key F3 for 0.1 s\nhold 0.1 s\n";
    for (const char* corner : {"-1 0 -2", "1 0 -2", "1 0 -5", "-1 0 -5"}) pickAt(corner);
    auto trace = hmd::parseScriptText(script, name + ".pcvrscript", 90.0);
    EXPECT_TRUE(trace.ok()) << trace.error().message();
    if (!trace) return {};
    return nlohmann::json::parse(replayedMeasurements(*scene, *trace, name));
}

glm::dvec3 pointOf(const nlohmann::json& p) {
    return {p[0].get<double>(), p[1].get<double>(), p[2].get<double>()};
}

TEST(MeasureReplay, TheHeldOutPlaneMeasuresToItsScanPoints) {
    auto file = cloud::readAll(heldOutPlane(), 1'000'000);
    ASSERT_TRUE(file.ok()) << file.error().message();
    const std::vector<glm::dvec3>& plane = file->position;
    const auto isPlanePoint = [&](const glm::dvec3& p) {
        return std::find(plane.begin(), plane.end(), p) != plane.end();
    };
    // A plain file (drawn whole) and the same file as a store (built on first use).
    for (const std::uint64_t storeAbove : {std::uint64_t{4'000'000}, std::uint64_t{1'000}}) {
        const bool store = storeAbove < plane.size();
        const nlohmann::json out =
            replayHeldOut(store ? "held_out_store" : "held_out_plain", "point", storeAbove);
        const auto& ms = out["measurements"];
        ASSERT_EQ(ms.size(), 2u) << out.dump();
        EXPECT_EQ(ms[0]["kind"], "distance");
        EXPECT_EQ(ms[1]["kind"], "area");
        // Aimed at grid points, the picks are those points: the true 3 m and 6 m2, to the
        // file's 0.1 mm steps (plain) or the store's float offsets.
        const double tolerance = store ? 1e-5 : 1e-9;
        EXPECT_NEAR(ms[0]["length_m"].get<double>(), 3.0, tolerance) << store;
        EXPECT_NEAR(ms[1]["area_m2"].get<double>(), 6.0, 6.0 * tolerance) << store;
        for (const auto& m : ms)
            for (const auto& p : m["points"]) {
                const glm::dvec3 q = pointOf(p);
                EXPECT_NEAR(q.z, 100.0, 1e-5) << store;  // on the plane, not above it
                // A plain file's picks are its points exactly, as the file gives them.
                if (!store) EXPECT_TRUE(isPlanePoint(q)) << p.dump();
            }
    }
}

TEST(MeasureReplay, TheSurfacePickStaysAvailableAndStandsOffTheData) {
    // interaction.pick surface: the splat surface's point on the ray, as before (above the
    // plane on oblique rays, so the distance reads short).
    const nlohmann::json out = replayHeldOut("held_out_surface", "surface", 4'000'000);
    const auto& ms = out["measurements"];
    ASSERT_EQ(ms.size(), 2u) << out.dump();
    const double length = ms[0]["length_m"].get<double>();
    EXPECT_LT(length, 3.0 - 0.01);
    EXPECT_GT(length, 2.5);
    EXPECT_GT(pointOf(ms[0]["points"][1]).z, 100.0 + 0.001);
    std::cout << "surface picks: " << length << " m for 3 m, " << ms[1]["area_m2"].get<double>()
              << " m2 for 6 m2\n";
}

}  // namespace
}  // namespace pcvr::session
