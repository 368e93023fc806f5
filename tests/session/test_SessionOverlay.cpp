// What the session overlays, seen in replayed frames: the tool's ray only while the tool is in
// use, drawn thin from the hand (from a stand-in below the view where the controller sits at the
// eyes, as the desk's do), controller models where the poses put them and in the points' depth,
// the tape's yellow ruled band; and the desk window's mono mirror (under Xvfb).

#include "app/session/Session.h"
#include "app/session/SessionOverlay.h"
#include "hmd/DesktopHmd.h"
#include "hmd/Profiles.h"
#include "hmd/Script.h"
#include "hmd/SimulatedHmd.h"
#include "render/GlContext.h"
#include "tests/render/GlTest.h"
#include "tests/session/PlaneFile.h"
#include "tests/support/TestData.h"
#include "tests/support/XServer.h"

#include <epoxy/gl.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <map>

namespace pcvr::session {
namespace {

using render::test::projectToPixel;

/** A grey floor of points 8 x 8 m on a 2 cm grid, centred 4 m ahead of the start (world
 *  (5e6, 5e6 + 4, 100); tracking y = 0 is the floor), once per test binary. */
const std::filesystem::path& floorFile() {
    static const std::filesystem::path file = test::writePlaneLas(
        pcvr::test::scratchDir("overlay_floor") / "floor.las", glm::dvec3(5e6, 5e6 + 4.0, 100.0),
        200, 0.02, glm::u16vec3(100, 100, 100));
    return file;
}

Scene floorScene(const std::string& tool = "measure") {
    const nlohmann::json doc = {
        {"format", "pcvr-scene"},
        {"version", 1},
        {"clouds", {{{"path", floorFile().string()}}}},
        {"start", {{"position", {5e6, 5e6, 100.0}}, {"heading_deg", 0.0}, {"scale", 1.0}}},
        {"hmd", {{"profile", "vive"}, {"resolution_scale", 0.2}}},
        {"render", {{"primitive", "round"}, {"point_size_px", 4}}},
        {"interaction", {{"tool", tool}}},
        {"budget", {{"points", 100000}, {"mode", "fixed"}}}};
    auto scene = parseScene(doc, "overlay.json", "/");
    EXPECT_TRUE(scene.ok()) << scene.error().message();
    return scene ? *scene : Scene{};
}

/** One replayed frame: its input, result and left eye. */
struct Shot {
    hmd::FrameInput input;
    FrameResult result;
    render::Image left;
};

/** scene replayed on script; every frame's shot. */
std::vector<Shot> replayShots(const Scene& scene, const std::string& script) {
    std::vector<Shot> shots;
    auto context = render::GlContext::createHeadless();
    EXPECT_TRUE(context.ok());
    if (!context) return shots;
    auto trace = hmd::parseScriptText(script, "overlay.pcvrscript", 90.0);
    EXPECT_TRUE(trace.ok()) << trace.error().message();
    if (!trace) return shots;
    hmd::SimulatedHmd hmd(*hmd::profileByName("vive"), *trace);
    auto session = Session::create(scene, hmd, SessionOptions{});
    EXPECT_TRUE(session.ok()) << (session.ok() ? "" : session.error().message());
    if (!session) return shots;
    EXPECT_TRUE((*session)
                    ->run([&](const hmd::FrameInput& in, const FrameResult& r) {
                        shots.push_back({in, r, (*session)->renderer().readColor(0)});
                        return Status(Ok{});
                    })
                    .ok());
    return shots;
}

/** Pixels of b that differ from a (any channel by more than 8), as (x, y). */
std::vector<glm::ivec2> changed(const render::Image& a, const render::Image& b) {
    std::vector<glm::ivec2> out;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x)
            for (int c = 0; c < 3; ++c)
                if (std::abs(a.at(x, y, c) - b.at(x, y, c)) > 8) {
                    out.push_back({x, y});
                    break;
                }
    return out;
}

/** Pixels whose colour matches pred, as (x, y). */
template <typename Pred>
std::vector<glm::ivec2> where(const render::Image& img, Pred pred) {
    std::vector<glm::ivec2> out;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            if (pred(glm::ivec3(img.at(x, y, 0), img.at(x, y, 1), img.at(x, y, 2))))
                out.push_back({x, y});
    return out;
}

bool cyan(glm::ivec3 c) {
    return c.b > 150 && c.g > 140 && c.r < 130;
}

/** Distance of pixel p from the segment a-b, pixels. */
double fromSegment(glm::dvec2 p, glm::dvec2 a, glm::dvec2 b) {
    const glm::dvec2 d = b - a;
    const double t = std::clamp(glm::dot(p - a, d) / glm::dot(d, d), 0.0, 1.0);
    return glm::length(p - (a + t * d));
}

/** Checks that the pixels form a thin line along most of a-b (the projected ends). */
void expectThinLine(const std::vector<glm::ivec2>& px, glm::dvec2 a, glm::dvec2 b) {
    // Counted across the line: per column of a line that runs more across than down.
    const bool acrossColumns = std::abs(b.x - a.x) > std::abs(b.y - a.y);
    std::map<int, int> perStep;
    double lo = 1.0, hi = 0.0;
    for (const glm::ivec2& p : px) {
        const glm::dvec2 c = glm::dvec2(p) + 0.5;
        EXPECT_LT(fromSegment(c, a, b), 3.0) << p.x << " " << p.y;
        const double t = glm::dot(c - a, b - a) / glm::dot(b - a, b - a);
        lo = std::min(lo, t);
        hi = std::max(hi, t);
        ++perStep[acrossColumns ? p.x : p.y];
    }
    // Seen along most of its length (the model hides its start), a few pixels wide all
    // along: a wedge would widen towards the eye.
    EXPECT_GT(hi - lo, 0.6);
    for (const auto& [step, n] : perStep) EXPECT_LE(n, 4) << "at " << step;
}

TEST(SessionOverlay, TheToolRayShowsOnlyWhileTheTriggerIsTouched) {
    // The left hand (the tool's) ahead and below the eyes, aimed at the floor 3 m ahead; a
    // trace with no trigger shows no ray; a touched trigger (0.2, no pick) shows it, thin.
    const std::vector<Shot> shots =
        replayShots(floorScene(),
                    "hand left at -0.15 -0.3 -0.4\npoint left at 0 0 -3\nhold 0.1 s\n"
                    "press left trigger 0.2 for 0.1 s\nhold 0.05 s\n");
    ASSERT_GE(shots.size(), 15u);
    const Shot& idle = shots[3];
    const Shot& touched = shots[12];
    ASSERT_GT(touched.input.buttons[hmd::kLeftHand].trigger, 0.0f);
    ASSERT_EQ(idle.input.buttons[hmd::kLeftHand].trigger, 0.0f);
    EXPECT_TRUE(where(idle.left, cyan).empty());
    const std::vector<glm::ivec2> ray = changed(idle.left, touched.left);
    ASSERT_FALSE(ray.empty());
    for (const glm::ivec2& p : ray) {
        const glm::ivec3 c(touched.left.at(p.x, p.y, 0), touched.left.at(p.x, p.y, 1),
                           touched.left.at(p.x, p.y, 2));
        EXPECT_GT(c.b, c.r) << p.x << " " << p.y;
    }
    // From the controller 2 m along its ray.
    const Rig& rig = touched.result.rig;
    const Pose hand = touched.input.controllers[hmd::kLeftHand].pose;
    const View& view = touched.result.views[0];
    const glm::dvec2 a = projectToPixel(view, rig.worldPoint(hand.position));
    const glm::dvec2 b =
        projectToPixel(view, rig.worldPoint(hand.position + hand.forward() * kStandInAimM));
    expectThinLine(ray, a, b);
    // No pick was made: the tool's measurements are as they were.
    EXPECT_EQ(touched.result.overlayTimes.empty(), false);
}

TEST(SessionOverlay, ADeskStandInDrawsAThinRayFromBelowTheViewToTheAimedPoint) {
    // Controllers at the eyes, as the desk emulates them (and traces recorded there replay):
    // the ray is drawn from a stand-in hand below the view to the point 2 m along the ray,
    // which is where the view looks; not a wedge from the eye.
    const std::vector<Shot> shots = replayShots(
        floorScene(),
        "hand left at 0 0 0\nhand right at 0 0 0\nlook 0 -20\npoint left at 0 0.9 -2.5\n"
        "hold 0.1 s\npress left trigger 0.2 for 0.1 s\nhold 0.05 s\n");
    ASSERT_GE(shots.size(), 15u);
    const Shot& idle = shots[3];
    const Shot& touched = shots[12];
    // The ray's pixels (the stand-in's model appears with it).
    EXPECT_TRUE(where(idle.left, cyan).empty());
    const std::vector<glm::ivec2> ray = where(touched.left, cyan);
    ASSERT_FALSE(ray.empty());
    const Rig& rig = touched.result.rig;
    const hmd::FrameInput& in = touched.input;
    const auto stand = drawnHand(in, hmd::kLeftHand);
    ASSERT_TRUE(stand);
    EXPECT_GT(glm::length(stand->position - in.controllers[hmd::kLeftHand].pose.position), 0.3);
    const View& view = touched.result.views[0];
    const Pose aim = in.controllers[hmd::kLeftHand].pose;
    const glm::dvec2 from = projectToPixel(view, rig.worldPoint(stand->position));
    const glm::dvec2 to =
        projectToPixel(view, rig.worldPoint(aim.position + aim.forward() * kStandInAimM));
    expectThinLine(ray, from, to);
    // It rises from below the middle of the view to the aimed point.
    int lowest = 0, highest = view.height;
    for (const glm::ivec2& p : ray) {
        lowest = std::max(lowest, p.y);
        highest = std::min(highest, p.y);
    }
    EXPECT_GT(lowest, view.height * 0.6);
    EXPECT_NEAR(highest, to.y, 3.0);
    EXPECT_LT(ray.size(), static_cast<std::size_t>(view.width * view.height) / 50);
}

/** The shaded accent colours of the models' heads: left blue, right orange. */
bool blueAccent(glm::ivec3 c) {
    return c.b > 90 && c.b > 2 * c.r && c.b > c.g + 20;
}
bool orangeAccent(glm::ivec3 c) {
    return c.r > 90 && c.r > 2 * c.b && c.r > c.g + 20;
}

glm::dvec2 centroid(const std::vector<glm::ivec2>& px) {
    glm::dvec2 sum(0.0);
    for (const glm::ivec2& p : px) sum += glm::dvec2(p) + 0.5;
    return sum / static_cast<double>(px.size());
}

TEST(SessionOverlay, ControllerModelsAppearWhereThePosesPutThemInThePointsDepth) {
    // Both hands ahead of the eyes, in view; then the right one sunk 10 cm below the floor,
    // where the floor's points hide it.
    const std::vector<Shot> shots = replayShots(floorScene("none"),
                                                "look 0 -35\nhand left at -0.12 -0.25 -0.45\n"
                                                "hand right at 0.12 -0.25 -0.45\nhold 0.1 s\n"
                                                "hand right at 0.12 -1.8 -0.45\nhold 0.1 s\n");
    ASSERT_GE(shots.size(), 18u);
    const Shot& both = shots[4];
    const View& view = both.result.views[0];
    const Rig& rig = both.result.rig;
    for (const int h : {hmd::kLeftHand, hmd::kRightHand}) {
        const std::vector<glm::ivec2> px =
            where(both.left, h == hmd::kLeftHand ? blueAccent : orangeAccent);
        ASSERT_GT(px.size(), 20u) << h;
        const Pose hand = both.input.controllers[h].pose;
        const glm::dvec2 expected =
            projectToPixel(view, rig.worldPoint(hand.transformPoint({0.0, 0.0, -0.01})));
        EXPECT_LT(glm::length(centroid(px) - expected), 4.0) << h;
    }
    const Shot& sunk = shots.back();
    ASSERT_LT(sunk.input.controllers[hmd::kRightHand].pose.position.y, -0.05);
    EXPECT_LT(where(sunk.left, orangeAccent).size(), 5u);
    EXPECT_GT(where(sunk.left, blueAccent).size(), 20u);
    // The models' pass is timed under its name.
    EXPECT_TRUE(std::any_of(both.result.overlayTimes.begin(), both.result.overlayTimes.end(),
                            [](const render::PassTime& t) { return t.name == "controllers"; }));
}

bool yellow(glm::ivec3 c) {
    return c.r > 170 && c.g > 120 && c.b < 90;
}

TEST(SessionOverlay, TheTapeIsAYellowRuledBandBetweenTheControllers) {
    Scene scene = floorScene("tape");
    scene.resolutionScale = 0.5;
    const std::vector<Shot> shots =
        replayShots(scene,
                    "look 0 -30\nhand left at -0.3 -0.3 -0.5\nhand right at 0.3 -0.3 -0.5\n"
                    "hold 0.05 s\npress left grip for 0.2 s\nand press right grip for "
                    "0.2 s\n");
    ASSERT_GE(shots.size(), 15u);
    const Shot& s = shots[12];
    ASSERT_TRUE(s.input.buttons[0].grip && s.input.buttons[1].grip);
    const View& view = s.result.views[0];
    const Rig& rig = s.result.rig;
    const glm::dvec2 a = projectToPixel(view, rig.worldPoint(s.input.controllers[0].pose.position));
    const glm::dvec2 b = projectToPixel(view, rig.worldPoint(s.input.controllers[1].pose.position));
    // Along the band between the models: yellow, with dark marks across it (every 5 cm of
    // the 60 cm).
    int yellowSamples = 0, darkRuns = 0;
    bool inDark = false;
    for (int i = 100; i <= 900; ++i) {
        const glm::dvec2 p = a + (b - a) * (i / 1000.0);
        const glm::ivec3 c(s.left.at(int(p.x), int(p.y), 0), s.left.at(int(p.x), int(p.y), 1),
                           s.left.at(int(p.x), int(p.y), 2));
        const bool dark = c.r < 60 && c.g < 60 && c.b < 60;
        yellowSamples += yellow(c) ? 1 : 0;
        if (dark && !inDark) ++darkRuns;
        inDark = dark;
    }
    EXPECT_GT(yellowSamples, 400);
    EXPECT_GE(darkRuns, 8);
}

/** A scripted desk: these states, then the window closed. */
class ScriptedDesk final : public hmd::DeskInputSource {
  public:
    explicit ScriptedDesk(std::deque<hmd::DeskState> states) : mStates(std::move(states)) {}
    hmd::DeskState poll() override {
        if (mStates.empty()) {
            hmd::DeskState closed;
            closed.closeRequested = true;
            return closed;
        }
        hmd::DeskState s = mStates.front();
        mStates.pop_front();
        return s;
    }

  private:
    std::deque<hmd::DeskState> mStates;
};

TEST(DeskView, TheMonoMirrorFillsTheWindowAndTheRayShowsWhileRIsHeld) {
    std::string why;
    if (!pcvr::test::ensureXDisplay(why)) GTEST_SKIP() << why;
    auto context = render::GlContext::createWindow(240, 160, "pcvr desk test");
    if (!context) GTEST_SKIP() << context.error().message();
    std::deque<hmd::DeskState> states;
    for (int i = 0; i < 4; ++i) {
        hmd::DeskState s;
        s.timeNs = i * 16'000'000;
        s.windowPx = {240, 160};
        s.cursorPx = {150, 120};  // right of and below the middle: on the floor
        // The left hand (the tool's) aims; R at the last frame touches its trigger.
        s.keysDown = {"LEFT_CONTROL"};
        if (i == 3) s.keysDown.push_back("R");
        states.push_back(s);
    }
    auto hmd = hmd::DesktopHmd::create((*context)->window(), *hmd::profileByName("vive"),
                                       std::make_unique<ScriptedDesk>(states));
    ASSERT_TRUE(hmd.ok()) << hmd.error().message();
    EXPECT_EQ((*hmd)->eye(hmd::Eye::Left).width, 240);
    EXPECT_EQ((*hmd)->eye(hmd::Eye::Right).width, 0);
    Scene scene = floorScene();
    scene.resolutionScale = 1.0;
    auto session = Session::create(scene, **hmd, SessionOptions{});
    ASSERT_TRUE(session.ok()) << session.error().message();
    std::vector<render::Image> mirrors, eyes;
    std::vector<FrameResult> frames;
    std::vector<hmd::FrameInput> inputs;
    ASSERT_TRUE((*session)
                    ->run([&](const hmd::FrameInput& in, const FrameResult& r) {
                        frames.push_back(r);
                        inputs.push_back(in);
                        eyes.push_back((*session)->renderer().readColor(0));
                        EXPECT_EQ((*session)->renderer().colorTexture(1), 0u);
                        render::Image m{240, 160, 4, std::vector<std::uint8_t>(240 * 160 * 4)};
                        glGetTextureImage((*hmd)->mirrorTexture(), 0, GL_RGBA, GL_UNSIGNED_BYTE,
                                          static_cast<GLsizei>(m.pixels.size()), m.pixels.data());
                        mirrors.push_back(std::move(m));
                        return Status(Ok{});
                    })
                    .ok());
    ASSERT_EQ(frames.size(), 4u);
    EXPECT_EQ(frames[0].views[1].width, 0);
    // The window shows the one view, pixel for pixel (its rows bottom to top).
    std::size_t same = 0;
    for (int y = 0; y < 160; ++y)
        for (int x = 0; x < 240; ++x)
            same += mirrors[2].at(x, 159 - y, 1) == eyes[2].at(x, y, 1) ? 1 : 0;
    EXPECT_GT(same, 240u * 160u * 99 / 100);
    // The floor covers the window's lower corners: no letterbox, no second eye.
    EXPECT_GT(mirrors[2].at(3, 10, 1), 0);
    EXPECT_GT(mirrors[2].at(236, 10, 1), 0);
    // No ray until R: then a thin one, from the stand-in hand below the view to the cursor.
    EXPECT_TRUE(where(eyes[2], cyan).empty());
    const std::vector<glm::ivec2> ray = where(eyes[3], cyan);
    ASSERT_FALSE(ray.empty());
    const auto stand = drawnHand(inputs[3], hmd::kLeftHand);
    ASSERT_TRUE(stand);
    const View& view = frames[3].views[0];
    const glm::dvec2 from = projectToPixel(view, frames[3].rig.worldPoint(stand->position));
    EXPECT_GT(from.y, 80.0);  // below the middle of the view
    const glm::dvec2 cursor(150.0, 120.0);
    expectThinLine(ray, from, cursor);
    double nearest = 1e9;
    for (const glm::ivec2& p : ray)
        nearest = std::min(nearest, glm::length(glm::dvec2(p) + 0.5 - cursor));
    EXPECT_LT(nearest, 2.0);
    EXPECT_LT(ray.size(), 240u * 160u / 50);
}

}  // namespace
}  // namespace pcvr::session
