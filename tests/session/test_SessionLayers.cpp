// Data layers in scenes and sessions (docs/layers.md): the "layers" and "focus" blocks, errors
// by key, and the layer rows of the command table (menu rows, desk keys Y, U, H in a trace)
// hiding a layer of a real scan (las/autzen_trim.las: classes 1 and 2) at run time, and picks
// that pass through a hidden layer.

#include "app/session/Session.h"

#include "app/session/SessionPick.h"
#include "cloud/io/Reader.h"
#include "cloud/io/Transformed.h"
#include "cloud/store/StoreBuilder.h"
#include "cloud/store/StoreLayers.h"
#include "render/Layers.h"
#include "tests/render/GlTest.h"
#include "tests/session/PlaneFile.h"
#include "tests/session/SessionSupport.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

namespace pcvr::session {
namespace {

using nlohmann::json;

json withLayers(json layers, json focus = nullptr) {
    json doc{{"format", "pcvr-scene"},
             {"version", 1},
             {"clouds", {{{"path", "a.las"}}, {{"path", "b.pcvr"}}}},
             {"layers", std::move(layers)}};
    if (!focus.is_null()) doc["focus"] = std::move(focus);
    return doc;
}

std::string errorOf(const json& doc) {
    auto s = parseScene(doc, "scene.json", "/data");
    return s.ok() ? std::string("(parsed)") : s.error().message();
}

TEST(SceneLayers, EveryKeyOfALayerAndTheFocus) {
    auto s = parseScene(withLayers({{{"name", "trees"},
                                     {"select",
                                      {{"classes", {3, 4, 5}},
                                       {"return", "first"},
                                       {"intensity", {10, 2000}},
                                       {"elevation", {-5.5, 80}},
                                       {"gps_time", {100.0, 200.5}},
                                       {"cloud", 1}}},
                                     {"priority", "context"},
                                     {"style",
                                      {{"color", "constant"},
                                       {"constant_color", {0, 0.5, 0}},
                                       {"point_size", {{"mode", "attenuated"}, {"size_m", 0.2}}},
                                       {"primitive", "round"}}},
                                     {"visible", false}},
                                    {{"name", "ground"},
                                     {"select", {{"classes", {2}}, {"return", 2}}},
                                     {"priority", "focus"},
                                     {"style", {{"point_size_px", 3}}}},
                                    {{"name", "rest"}, {"select", json::object()}}},
                                   {{"technique", "blend"}, {"blend", 0.3}}),
                        "scene.json", "/data");
    ASSERT_TRUE(s.ok()) << s.error().message();
    const std::vector<render::LayerSettings>& l = s->render.layers;
    ASSERT_EQ(l.size(), 3u);
    EXPECT_EQ(l[0].name, "trees");
    EXPECT_EQ(l[0].select.classes, (std::vector<std::uint8_t>{3, 4, 5}));
    EXPECT_EQ(l[0].select.returns, render::ReturnRule::First);
    EXPECT_EQ(l[0].select.intensity, (std::array<double, 2>{10, 2000}));
    EXPECT_EQ(l[0].select.elevation, (std::array<double, 2>{-5.5, 80}));
    EXPECT_EQ(l[0].select.gpsTime, (std::array<double, 2>{100.0, 200.5}));
    EXPECT_EQ(l[0].select.cloud, 1);
    EXPECT_EQ(l[0].priority, render::LayerPriority::Context);
    ASSERT_TRUE(l[0].color.has_value());
    EXPECT_EQ(l[0].color->mode, render::ColorMode::Constant);
    EXPECT_EQ(l[0].color->constant, glm::vec3(0, 0.5f, 0));
    ASSERT_TRUE(l[0].pointSize.has_value());
    EXPECT_EQ(l[0].pointSize->mode, render::SizeMode::Attenuated);
    EXPECT_EQ(l[0].pointSize->sizeM, 0.2);
    EXPECT_EQ(l[0].primitive, render::Primitive::Round);
    EXPECT_FALSE(l[0].visible);
    EXPECT_EQ(l[1].select.returns, render::ReturnRule::Number);
    EXPECT_EQ(l[1].select.returnNumber, 2);
    EXPECT_EQ(l[1].pointSize->mode, render::SizeMode::Fixed);
    EXPECT_EQ(l[1].pointSize->px, 3.0f);
    EXPECT_FALSE(l[1].color.has_value()) << "unset style fields keep the scene's";
    EXPECT_FALSE(l[1].primitive.has_value());
    EXPECT_TRUE(l[2].visible);
    EXPECT_EQ(l[2].priority, render::LayerPriority::Neutral);
    EXPECT_EQ(s->render.focus.technique, render::FocusTechnique::Blend);
    EXPECT_EQ(s->render.focus.blend, 0.3);
    auto halo = parseScene(withLayers({{{"name", "a"}, {"select", json::object()}}},
                                      {{"technique", "halo"}, {"halo_px", 6}}),
                           "scene.json", "/data");
    ASSERT_TRUE(halo.ok()) << halo.error().message();
    EXPECT_EQ(halo->render.focus.technique, render::FocusTechnique::Halo);
    EXPECT_EQ(halo->render.focus.haloPx, 6);
    auto blueprint = parseScene(
        withLayers(
            {{{"name", "a"}, {"select", json::object()}}},
            {{"technique", "blueprint"}, {"blueprint_px", 3}, {"blueprint_color", {1, 0.5, 0}}}),
        "scene.json", "/data");
    ASSERT_TRUE(blueprint.ok()) << blueprint.error().message();
    EXPECT_EQ(blueprint->render.focus.technique, render::FocusTechnique::Blueprint);
    EXPECT_EQ(blueprint->render.focus.blueprintPx, 3);
    EXPECT_EQ(blueprint->render.focus.blueprintColor, glm::vec3(1.0f, 0.5f, 0.0f));

    // Without the blocks: no layers, no technique.
    auto plain = parseScene(
        json{{"format", "pcvr-scene"}, {"version", 1}, {"clouds", {{{"path", "a.las"}}}}},
        "scene.json", "/data");
    ASSERT_TRUE(plain.ok());
    EXPECT_TRUE(plain->render.layers.empty());
    EXPECT_EQ(plain->render.focus.technique, render::FocusTechnique::None);
}

TEST(SceneLayers, BadLayersAreRefusedByKey) {
    const json ok = {{"name", "a"}, {"select", json::object()}};
    EXPECT_EQ(errorOf(withLayers(json::array())), "scene.json: layers: must be a non-empty array");
    EXPECT_EQ(errorOf(withLayers({{{"select", json::object()}}})),
              "scene.json: layers[0].name: must be a non-empty string");
    EXPECT_EQ(errorOf(withLayers({{{"name", "a"}}})), "scene.json: layers[0].select: is required");
    EXPECT_EQ(errorOf(withLayers({ok, ok})),
              "scene.json: layers[1].name: \"a\" names an earlier layer too");
    EXPECT_EQ(errorOf(withLayers({{{"name", "a"}, {"select", {{"class", {2}}}}}})),
              "scene.json: layers[0].select.class: unknown key (known: classes, return, "
              "intensity, elevation, gps_time, cloud, changed)");
    EXPECT_EQ(errorOf(withLayers({{{"name", "a"}, {"select", {{"classes", {300}}}}}})),
              "scene.json: layers[0].select.classes: must be a non-empty array of classes 0..255");
    EXPECT_EQ(errorOf(withLayers({{{"name", "a"}, {"select", {{"return", "second"}}}}})),
              "scene.json: layers[0].select.return: must be first, last, single, intermediate or "
              "a number 1..15");
    EXPECT_EQ(errorOf(withLayers({{{"name", "a"}, {"select", {{"elevation", {5, 1}}}}}})),
              "scene.json: layers[0].select.elevation: must be [lo, hi] with lo <= hi");
    EXPECT_EQ(errorOf(withLayers({{{"name", "a"}, {"select", {{"cloud", 2}}}}})),
              "scene.json: layers[0].select.cloud: must be an integer from 0 to 1");
    EXPECT_EQ(
        errorOf(withLayers({{{"name", "a"}, {"select", json::object()}, {"priority", "top"}}})),
        "scene.json: layers[0].priority: must be one of focus, context, neutral");
    EXPECT_EQ(errorOf(withLayers(
                  {{{"name", "a"}, {"select", json::object()}, {"style", {{"size", 2}}}}})),
              "scene.json: layers[0].style.size: unknown key (known: color, constant_color, "
              "point_size, point_size_px, primitive)");
    EXPECT_EQ(errorOf(withLayers({ok}, {{"technique", "outline"}})),
              "scene.json: focus.technique: must be one of none, mask, blend, halo, blueprint");
    EXPECT_EQ(errorOf(withLayers({ok}, {{"blueprint_px", 0}})),
              "scene.json: focus.blueprint_px: must be an integer from 1 to 16");
    EXPECT_EQ(errorOf(withLayers({ok}, {{"blueprint_color", {1, 2, 0}}})),
              "scene.json: focus.blueprint_color: each component must be 0..1");
    EXPECT_EQ(errorOf(withLayers({ok}, {{"halo_px", 20}})),
              "scene.json: focus.halo_px: must be an integer from 1 to 16");
    EXPECT_EQ(errorOf(withLayers({ok}, {{"blend", 2}})),
              "scene.json: focus.blend: must be within 0..1");
    json focusAlone{{"format", "pcvr-scene"},
                    {"version", 1},
                    {"clouds", {{{"path", "a.las"}}}},
                    {"focus", {{"technique", "mask"}}}};
    EXPECT_EQ(errorOf(focusAlone), "scene.json: focus: needs layers");
    json compute = withLayers({ok});
    compute["render"] = {{"method", "compute"}};
    EXPECT_EQ(errorOf(compute),
              "scene.json: layers: drawn by the point pipeline only "
              "(render.method points or auto)");
    // The lens likewise; with MSAA, focus techniques and the lens are scenes like any other.
    json lensCompute = focusAlone;
    lensCompute.erase("focus");
    lensCompute["render"] = {{"method", "compute"}};
    lensCompute["interaction"] = {{"tool", "lens"}};
    EXPECT_EQ(errorOf(lensCompute),
              "scene.json: interaction.tool: the lens is drawn by the point pipeline only "
              "(render.method points or auto, which takes points)");
    lensCompute["render"] = {{"method", "auto"}, {"msaa", 4}};
    EXPECT_EQ(errorOf(lensCompute), "(parsed)");
    json maskMsaa = withLayers({ok}, {{"technique", "mask"}});
    maskMsaa["render"] = {{"msaa", 4}};
    EXPECT_EQ(errorOf(maskMsaa), "(parsed)");
}

/** autzen_trim.las from the south edge at a tenth of a Vive's eye in 2 px squares coloured by
 *  class, its ground (class 2) and unclassified points (class 1) as two layers. */
Scene layeredAutzen() {
    Scene scene = pcvr::test::autzenFromSouth(pcvr::test::sharedData("las/autzen_trim.las"));
    scene.render = render::RenderSettings{};
    scene.render.pointSize.px = 2.0f;
    scene.render.color.mode = render::ColorMode::Classification;
    scene.resolutionScale = 0.1;
    scene.interaction.tool = interaction::Tool::None;
    scene.interaction.controllerModels = false;
    render::LayerSettings ground;
    ground.name = "ground";
    ground.select.classes = {2};
    render::LayerSettings rest;
    rest.name = "unclassified";
    rest.select.classes = {1};
    scene.render.layers = {ground, rest};
    return scene;
}

class SessionLayers : public render::test::GlTest {
  protected:
    /** The left eye of each frame of scene under script. */
    std::vector<render::Image> frames(const Scene& scene, const std::string& script,
                                      std::unique_ptr<Session>* keep = nullptr) {
        auto hmd = pcvr::test::scriptedHmd(script);
        auto session = Session::create(scene, *hmd, SessionOptions{});
        EXPECT_TRUE(session.ok()) << session.error().message();
        if (!session) return {};
        std::vector<render::Image> images;
        EXPECT_TRUE((*session)
                        ->run([&](const hmd::FrameInput&, const FrameResult&) {
                            images.push_back((*session)->renderer().readColor(0));
                            return Status(Ok{});
                        })
                        .ok());
        if (keep) *keep = std::move(session).value();
        return images;
    }
};

bool samePixels(const render::Image& a, const render::Image& b) {
    return a.width == b.width && a.height == b.height && a.pixels == b.pixels;
}

TEST_F(SessionLayers, DeskKeysHideALayerAndSetItsPriority) {
    // U hides the selected layer (the first, ground); Y then selects the next, H sets its
    // priority to focus.
    std::unique_ptr<Session> session;
    const auto images =
        frames(layeredAutzen(),
               "hold 0.03 s\nkey U for 0.03 s\nhold 0.03 s\nkey Y for 0.03 s\nkey H for 0.03 s\n"
               "hold 0.03 s\n",
               &session);
    ASSERT_GE(images.size(), 10u);
    ASSERT_NE(session, nullptr);
    EXPECT_EQ(session->commandState(Command::Layer).values,
              (std::vector<std::string>{"ground", "unclassified"}));
    EXPECT_EQ(session->commandState(Command::Layer).current, 1);
    EXPECT_EQ(session->commandState(Command::LayerPriority).current, 1);  // focus
    const std::vector<render::LayerSettings>& now = session->renderer().settings().layers;
    EXPECT_FALSE(now[0].visible);
    EXPECT_TRUE(now[1].visible);
    EXPECT_EQ(now[1].priority, render::LayerPriority::Focus);

    // The last frame is the frame of the same scene with its ground hidden from the start.
    Scene hidden = layeredAutzen();
    hidden.render.layers[0].visible = false;
    const auto reference = frames(hidden, "hold 0.03 s\n");
    ASSERT_FALSE(reference.empty());
    EXPECT_TRUE(samePixels(images.back(), reference.back()));
    EXPECT_FALSE(samePixels(images.front(), reference.back()));
}

TEST_F(SessionLayers, DeskKeyUHidesALayerOfALayeredStoreFromSelectionAndTheGpuPool) {
    // autzen_trim built with a layer per class: "unclassified" (1) and "ground" (2), the
    // scene's layer names, so each scene layer governs the store layer of its name.
    const auto dir = pcvr::test::scratchDir("session_layered_store");
    const auto las = pcvr::test::sharedData("las/autzen_trim.las");
    const std::vector<cloud::BuildInput> inputs = {
        {las.string(), [las] { return cloud::openInHorizontalUnits(las); }}};
    auto rules = cloud::classificationLayers(inputs);
    ASSERT_TRUE(rules.ok()) << rules.error().message();
    cloud::BuildOptions options;
    options.nodePoints = 4096;
    const auto store = dir / "autzen.pcvr";
    ASSERT_TRUE(cloud::buildLayeredStore(inputs, store, options, *rules).ok());
    Scene scene = layeredAutzen();
    scene.clouds = {store};
    std::unique_ptr<Session> session;
    const auto images = frames(scene, "hold 0.03 s\nkey U for 0.03 s\nhold 0.03 s\n", &session);
    ASSERT_GE(images.size(), 6u);
    ASSERT_NE(session, nullptr);
    ASSERT_NE(session->clouds().stores, nullptr);
    const render::StoreClouds& clouds = *session->clouds().stores;
    auto opened = cloud::Store::open(store);
    ASSERT_TRUE(opened.ok());
    const cloud::StoreHeader& h = (*opened)->header();
    const std::vector<std::uint8_t> of = cloud::storeNodeLayers(h, (*opened)->nodes());
    ASSERT_EQ(h.layers.size(), 2u);
    ASSERT_EQ(h.layers[1].name, "ground");
    // The last frame selects no ground node, and the pool holds none.
    std::uint64_t groundSelected = 0;
    for (const cloud::SelectedNode& n : clouds.selection().nodes) groundSelected += of[n.node] == 1;
    EXPECT_EQ(groundSelected, 0u);
    for (std::uint32_t i = 0; i < of.size(); ++i)
        if (of[i] == 1) EXPECT_FALSE(clouds.pool().contains({0, i})) << "node " << i;
    // And draws what the scene with its ground hidden from the start draws.
    Scene hidden = scene;
    hidden.render.layers[0].visible = false;
    const auto reference = frames(hidden, "hold 0.03 s\n");
    ASSERT_FALSE(reference.empty());
    EXPECT_TRUE(samePixels(images.back(), reference.back()));
    EXPECT_FALSE(samePixels(images.front(), reference.back()));
}

TEST_F(SessionLayers, WithoutLayersTheRowsSayNoneAndChangeNothing) {
    Scene scene = layeredAutzen();
    scene.render.layers.clear();
    std::unique_ptr<Session> session;
    const auto images = frames(scene, "hold 0.02 s\nkey U for 0.03 s\nhold 0.02 s\n", &session);
    ASSERT_NE(session, nullptr);
    EXPECT_EQ(session->commandState(Command::LayerShown).values,
              (std::vector<std::string>{"none"}));
    EXPECT_TRUE(samePixels(images.front(), images.back()));
    EXPECT_EQ(session->renderer().passNames(), (std::vector<std::string>{"clear", "points"}));
}

/** Pixels of the background (black) in image. */
std::size_t background(const render::Image& image) {
    std::size_t n = 0;
    for (std::size_t i = 0; i + 3 < image.pixels.size(); i += 4)
        n += image.pixels[i] == 0 && image.pixels[i + 1] == 0 && image.pixels[i + 2] == 0;
    return n;
}

TEST_F(SessionLayers, TheLensToolMasksTheContextAroundItsHandAndTheTraceSizesIt) {
    // Every point context; the lens a cone from each eye through the tool hand (left, the one
    // locomotion does not cast its ray with), held 0.5 m ahead of the head.
    Scene scene = layeredAutzen();
    scene.render.layers[0].priority = render::LayerPriority::Context;
    scene.render.layers[1].priority = render::LayerPriority::Context;
    scene.interaction.tool = interaction::Tool::Lens;
    scene.interaction.lens.shape = interaction::LensShape::Cone;
    scene.interaction.lens.radiusM = 0.05;
    const std::string script =
        "hand left at 0 -0.3 -0.5\nhold 0.03 s\ntouch left axis 0 0.9 for 0.5 s\nhold 0.03 s\n"
        "key F2 for 0.03 s\nhold 0.03 s\n";
    std::unique_ptr<Session> session;
    const auto images = frames(scene, script, &session);
    ASSERT_GE(images.size(), 50u);
    ASSERT_NE(session, nullptr);
    EXPECT_EQ(session->tools().settings().hand, hmd::kLeftHand);
    // F2 took the next tool: none, and the lens pass is gone with the lens.
    EXPECT_EQ(session->tools().settings().tool, interaction::Tool::None);
    EXPECT_EQ(session->renderer().passNames(), (std::vector<std::string>{"clear", "points"}));
    const double grown = session->tools().lensRadiusM();
    EXPECT_NEAR(grown, 0.05 * std::exp(1.5 * 0.9 * 0.5), 0.05 * 0.1);

    Scene plainScene = scene;
    plainScene.interaction.tool = interaction::Tool::None;
    const auto plain = frames(plainScene, "hold 0.03 s\n");
    ASSERT_FALSE(plain.empty());
    // The first frames show the small lens, the frames after the push a larger one: more of the
    // scan is masked; once the tool is switched off the frame is the plain one again.
    const std::size_t none = background(plain.back());
    const std::size_t small = background(images[1]);
    const std::size_t large = background(images[images.size() - 8]);
    EXPECT_GT(small, none);
    EXPECT_GT(large, small + 100);
    EXPECT_TRUE(samePixels(images.back(), plain.back()));
    // The same trace gives the same frames.
    const auto again = frames(scene, script);
    ASSERT_EQ(again.size(), images.size());
    for (std::size_t i = 0; i < images.size(); ++i)
        EXPECT_TRUE(samePixels(again[i], images[i])) << "frame " << i;
}

TEST_F(SessionLayers, TheLensToolWorksWithMsaa) {
    // Was turned off with a warning under MSAA: now the lens pass runs before the points, which
    // are resolved after it, and the lens masks the scan around the hand.
    Scene scene = layeredAutzen();
    scene.render.msaa = 4;
    scene.render.layers[0].priority = render::LayerPriority::Context;
    scene.render.layers[1].priority = render::LayerPriority::Context;
    scene.interaction.tool = interaction::Tool::Lens;
    scene.interaction.lens.shape = interaction::LensShape::Cone;
    scene.interaction.lens.radiusM = 0.1;
    std::unique_ptr<Session> session;
    const auto images = frames(scene, "hand left at 0 -0.3 -0.5\nhold 0.03 s\n", &session);
    ASSERT_NE(session, nullptr);
    ASSERT_FALSE(images.empty());
    EXPECT_EQ(session->tools().settings().tool, interaction::Tool::Lens);
    EXPECT_EQ(session->renderer().passNames(),
              (std::vector<std::string>{"clear", "lens", "points", "resolve"}));
    Scene plainScene = scene;
    plainScene.interaction.tool = interaction::Tool::None;
    const auto plain = frames(plainScene, "hand left at 0 -0.3 -0.5\nhold 0.03 s\n");
    ASSERT_FALSE(plain.empty());
    EXPECT_GT(background(images.back()), background(plain.back()) + 50);
}

/** A crafted scene for picks: a wall (class 6, x in [-1, 1]) 5 m north of kPickOrigin in
 *  front of a target (class 2, x in [-1, 3]) 10 m north, and beside the wall a patch in no layer
 *  (class 1, x in [2, 3]) 5 m north too; vertical planes on a 2 cm grid, z in [0, 2]. */
const glm::dvec3 kPickOrigin{1000.0, 2000.0, 10.0};

std::filesystem::path writeWallAndTarget(const std::filesystem::path& path) {
    cloud::PointChunk chunk;
    chunk.reset(cloud::kClassification);
    const auto plane = [&](double x0, double x1, double y, std::uint8_t cls) {
        for (int i = 0; x0 + 0.02 * i <= x1 + 1e-9; ++i)
            for (int k = 0; k <= 100; ++k) {
                chunk.position.push_back(kPickOrigin + glm::dvec3(x0 + 0.02 * i, y, 0.02 * k));
                chunk.classification.push_back(cls);
            }
    };
    plane(-1.0, 1.0, 5.0, 6);
    plane(2.0, 3.0, 5.0, 1);
    plane(-1.0, 3.0, 10.0, 2);
    return session::test::writeLas(path, chunk, kPickOrigin);
}

/** The wall-and-target file as a scene standing at kPickOrigin, snapping to the surface, with
 *  layers "wall" (class 6, of the given priority) and "target" (class 2); a store above
 *  storeAbove points (built into dir/stores). */
Scene wallAndTargetScene(const std::filesystem::path& file, const std::filesystem::path& dir,
                         std::uint64_t storeAbove, render::LayerPriority wallPriority) {
    Scene scene = layeredAutzen();
    scene.clouds = {file};
    scene.storeAbovePoints = storeAbove;
    scene.storeDir = dir / "stores";
    scene.start.positionWorld = kPickOrigin;
    scene.locomotion.settings.snapToSurface = true;
    render::LayerSettings wall, target;
    wall.name = "wall";
    wall.select.classes = {6};
    wall.priority = wallPriority;
    target.name = "target";
    target.select.classes = {2};
    scene.render.layers = {wall, target};
    return scene;
}

TEST_F(SessionLayers, PicksPassThroughAHiddenLayerToWhatIsBehindIt) {
    const std::filesystem::path dir = pcvr::test::scratchDir("layers_picks");
    const std::filesystem::path file = writeWallAndTarget(dir / "wall_and_target.las");
    // Rays 1 m up, north: through the wall to the target, and through the patch in no layer.
    const Ray throughWall{kPickOrigin + glm::dvec3(0.0, 0.0, 1.0), {0.0, 1.0, 0.0}};
    const Ray throughPatch{kPickOrigin + glm::dvec3(2.5, 0.0, 1.0), {0.0, 1.0, 0.0}};
    // The plain file (drawn whole) and the same file as a store (built at the first load).
    for (const std::uint64_t storeAbove : {std::uint64_t{1'000'000}, std::uint64_t{1'000}}) {
        SCOPED_TRACE(storeAbove < 1'000'000 ? "store" : "plain");
        Scene scene = wallAndTargetScene(file, dir, storeAbove, render::LayerPriority::Neutral);
        auto hmd = pcvr::test::scriptedHmd("hold 0.02 s\n");
        ASSERT_NE(hmd, nullptr);
        auto session = Session::create(scene, *hmd, SessionOptions{});
        ASSERT_TRUE(session.ok()) << session.error().message();
        EXPECT_EQ((*session)->clouds().stores != nullptr, storeAbove < 1'000'000);
        SessionPicker picker((*session)->renderer(), (*session)->clouds());
        locomotion::PointSetPick* snap = (*session)->clouds().pick.get();
        ASSERT_NE(snap, nullptr);
        // The north (y) distance each pick lands at: every pick kind of the session.
        const auto picked = [&](const Ray& ray) {
            std::vector<double> at;
            for (const interaction::PickMode mode :
                 {interaction::PickMode::Point, interaction::PickMode::Surface}) {
                interaction::PickRequest request;
                request.rayWorld = ray;
                request.mode = mode;
                const std::optional<glm::dvec3> hit = picker.pick(request);
                at.push_back(hit ? hit->y - kPickOrigin.y : -1.0);
            }
            const std::optional<glm::dvec3> snapped = snap->pick(ray);
            at.push_back(snapped ? snapped->y - kPickOrigin.y : -1.0);
            return at;
        };
        const auto landsAt = [](const std::vector<double>& at, double y) {
            for (const double a : at)
                if (!(std::abs(a - y) < 0.03)) return false;
            return true;
        };
        EXPECT_TRUE(landsAt(picked(throughWall), 5.0))
            << ::testing::PrintToString(picked(throughWall));
        EXPECT_TRUE(landsAt(picked(throughPatch), 5.0));
        // The wall hidden (layer row 0, shown off): the target behind it; the patch in no layer
        // still answers.
        ASSERT_TRUE((*session)->setCommand(Command::LayerShown, 0).ok());
        EXPECT_FALSE((*session)->renderer().settings().layers[0].visible);
        EXPECT_TRUE(landsAt(picked(throughWall), 10.0))
            << ::testing::PrintToString(picked(throughWall));
        EXPECT_TRUE(landsAt(picked(throughPatch), 5.0));
        // Both layers hidden: nothing behind the wall; the patch still.
        ASSERT_TRUE((*session)->setCommand(Command::Layer, 1).ok());
        ASSERT_TRUE((*session)->setCommand(Command::LayerShown, 0).ok());
        EXPECT_EQ(picked(throughWall), (std::vector<double>{-1.0, -1.0, -1.0}));
        EXPECT_TRUE(landsAt(picked(throughPatch), 5.0));
        // Shown again: the wall.
        ASSERT_TRUE((*session)->setCommand(Command::Layer, 0).ok());
        ASSERT_TRUE((*session)->setCommand(Command::LayerShown, 1).ok());
        EXPECT_TRUE(landsAt(picked(throughWall), 5.0))
            << ::testing::PrintToString(picked(throughWall));
    }
}

TEST_F(SessionLayers, PicksLookThroughTheLensAtWhatIsBehindTheContext) {
    // The wall the context, the target behind it neutral, the lens tool a cone from each eye
    // through the tool hand 0.5 m ahead of the head: the ray from the left eye through the
    // lens's centre meets the wall inside the cone, so every pick kind passes through it to
    // the target; with the hand held to the side, the same ray meets the wall.
    const std::filesystem::path dir = pcvr::test::scratchDir("layers_lens_picks");
    const std::filesystem::path file = writeWallAndTarget(dir / "wall_and_target.las");
    for (const std::uint64_t storeAbove : {std::uint64_t{1'000'000}, std::uint64_t{1'000}}) {
        SCOPED_TRACE(storeAbove < 1'000'000 ? "store" : "plain");
        Scene scene = wallAndTargetScene(file, dir, storeAbove, render::LayerPriority::Context);
        scene.interaction.tool = interaction::Tool::Lens;
        scene.interaction.lens.shape = interaction::LensShape::Cone;
        scene.interaction.lens.radiusM = 0.1;
        // The north (y) distance each pick of a session lands at, after its script.
        const auto picked = [&](const std::string& script, std::optional<Ray>& ray) {
            auto hmd = pcvr::test::scriptedHmd(script);
            EXPECT_NE(hmd, nullptr);
            auto session = Session::create(scene, *hmd, SessionOptions{});
            EXPECT_TRUE(session.ok()) << session.error().message();
            std::vector<double> at;
            if (!hmd || !session) return at;
            View left;
            EXPECT_TRUE((*session)
                            ->run([&](const hmd::FrameInput&, const FrameResult& r) {
                                left = r.views[0];
                                return Status(Ok{});
                            })
                            .ok());
            const std::optional<render::Lens>& lens = (*session)->renderer().lens();
            EXPECT_TRUE(lens.has_value());
            if (!lens) return at;
            if (!ray) {
                const glm::dvec3 eye = left.eyeInWorld.position;
                ray = Ray{eye, glm::normalize(lens->centre - eye)};
            }
            for (const interaction::PickMode mode :
                 {interaction::PickMode::Point, interaction::PickMode::Surface}) {
                interaction::PickRequest request;
                request.rayWorld = *ray;
                request.mode = mode;
                const std::optional<glm::dvec3> hit = (*session)->picker().pick(request);
                at.push_back(hit ? hit->y - kPickOrigin.y : -1.0);
            }
            locomotion::PointSetPick* snap = (*session)->clouds().pick.get();
            EXPECT_NE(snap, nullptr);
            const std::optional<glm::dvec3> snapped = snap ? snap->pick(*ray) : std::nullopt;
            at.push_back(snapped ? snapped->y - kPickOrigin.y : -1.0);
            return at;
        };
        const auto landsAt = [](const std::vector<double>& at, double y) {
            if (at.size() != 3) return false;
            for (const double a : at)
                if (!(std::abs(a - y) < 0.03)) return false;
            return true;
        };
        std::optional<Ray> ray;
        const std::vector<double> through = picked("hand left at 0 0 -0.5\nhold 0.02 s\n", ray);
        ASSERT_TRUE(ray.has_value());
        // The ray heads north and meets the wall (x in [-1, 1], z in [0, 2] about the origin).
        ASSERT_GT(ray->direction.y, 0.9);
        const glm::dvec3 atWall =
            ray->origin +
            ray->direction * ((kPickOrigin.y + 5.0 - ray->origin.y) / ray->direction.y);
        ASSERT_LT(std::abs(atWall.x - kPickOrigin.x), 1.0);
        ASSERT_GT(atWall.z - kPickOrigin.z, 0.0);
        ASSERT_LT(atWall.z - kPickOrigin.z, 2.0);
        EXPECT_TRUE(landsAt(through, 10.0)) << ::testing::PrintToString(through);
        const std::vector<double> beside = picked("hand left at 0.8 0 -0.5\nhold 0.02 s\n", ray);
        EXPECT_TRUE(landsAt(beside, 5.0)) << ::testing::PrintToString(beside);
    }
}

TEST(SceneLayers, ChangeBetweenEpochsIsParsedAndRefusedByKey) {
    json doc{
        {"format", "pcvr-scene"},
        {"version", 1},
        {"clouds", {{{"path", "a.las"}, {"epoch", 2019}}, {{"path", "b.las"}, {"epoch", 2024.5}}}},
        {"change", {{"distance", 0.1}}},
        {"layers", {{{"name", "moved"}, {"select", {{"changed", true}}}}}}};
    auto s = parseScene(doc, "scene.json", "/data");
    ASSERT_TRUE(s.ok()) << s.error().message();
    EXPECT_EQ(s->changeDistance, 0.1);
    EXPECT_EQ(s->cloudEpochs, (std::vector<std::optional<double>>{2019.0, 2024.5}));
    EXPECT_EQ(s->render.layers[0].select.changed, true);

    json same = doc;
    same["clouds"][1]["epoch"] = 2019;
    EXPECT_EQ(errorOf(same),
              "scene.json: change: needs clouds of exactly two epochs (clouds[].epoch), not 1");
    json noChange = doc;
    noChange.erase("change");
    EXPECT_EQ(errorOf(noChange),
              "scene.json: layers[0].select.changed: needs the scene's change block "
              "(change.distance)");
    json badEpoch = doc;
    badEpoch["clouds"][0]["epoch"] = "2019";
    EXPECT_EQ(errorOf(badEpoch), "scene.json: clouds[0].epoch: must be a number");
    json negative = doc;
    negative["change"]["distance"] = -1;
    EXPECT_EQ(errorOf(negative).rfind("scene.json: change.distance: ", 0), 0u) << errorOf(negative);
    json noDistance = doc;
    noDistance["change"] = json::object();
    EXPECT_EQ(errorOf(noDistance), "scene.json: change.distance: is required");
    json flag = doc;
    flag["layers"][0]["select"]["changed"] = 1;
    EXPECT_EQ(errorOf(flag), "scene.json: layers[0].select.changed: must be true or false");
}

TEST_F(SessionLayers, TheChangedLayerHoldsWhatOnlyOneEpochHas) {
    // Two epochs of the crafted place: the first has the wall in front of the target, the
    // second only the target (the same points). With the change tagged at load, a layer of the
    // changed points holds the wall alone: hidden, the picks reach the target (which is not
    // changed: hidden too, nothing would answer).
    const std::filesystem::path dir = pcvr::test::scratchDir("layers_change");
    const std::filesystem::path first = writeWallAndTarget(dir / "first.las");
    cloud::PointChunk target;
    target.reset(cloud::kClassification);
    {
        auto all = cloud::readAll(first, 1'000'000);
        ASSERT_TRUE(all.ok()) << all.error().message();
        for (std::size_t i = 0; i < all->size(); ++i)
            if (all->classification[i] == 2) {
                target.position.push_back(all->position[i]);
                target.classification.push_back(2);
            }
    }
    const std::filesystem::path second =
        session::test::writeLas(dir / "second.las", target, kPickOrigin);
    const Ray throughWall{kPickOrigin + glm::dvec3(0.0, 0.0, 1.0), {0.0, 1.0, 0.0}};
    Scene scene = layeredAutzen();
    scene.clouds = {first, second};
    scene.cloudEpochs = {1.0, 2.0};
    scene.changeDistance = 0.05;
    scene.start.positionWorld = kPickOrigin;
    render::LayerSettings moved;
    moved.name = "moved";
    moved.select.changed = true;
    moved.visible = false;
    render::LayerSettings kept;
    kept.name = "kept";
    kept.select.changed = false;
    scene.render.layers = {moved, kept};
    auto hmd = pcvr::test::scriptedHmd("hold 0.02 s\n");
    ASSERT_NE(hmd, nullptr);
    auto session = Session::create(scene, *hmd, SessionOptions{});
    ASSERT_TRUE(session.ok()) << session.error().message();
    SessionPicker picker((*session)->renderer(), (*session)->clouds());
    const auto pickedY = [&]() {
        interaction::PickRequest request;
        request.rayWorld = throughWall;
        const std::optional<glm::dvec3> hit = picker.pick(request);
        return hit ? hit->y - kPickOrigin.y : -1.0;
    };
    EXPECT_NEAR(pickedY(), 10.0, 0.03);
    ASSERT_TRUE((*session)->setCommand(Command::LayerShown, 1).ok());
    EXPECT_NEAR(pickedY(), 5.0, 0.03);
    // The unchanged target hidden instead: the wall still answers; both hidden: nothing.
    ASSERT_TRUE((*session)->setCommand(Command::Layer, 1).ok());
    ASSERT_TRUE((*session)->setCommand(Command::LayerShown, 0).ok());
    EXPECT_NEAR(pickedY(), 5.0, 0.03);
    ASSERT_TRUE((*session)->setCommand(Command::Layer, 0).ok());
    ASSERT_TRUE((*session)->setCommand(Command::LayerShown, 0).ok());
    EXPECT_EQ(pickedY(), -1.0);

    // A cloud with an epoch drawn as a LOD source keeps no flags: refused, by its file.
    Scene big = scene;
    big.storeAbovePoints = 1'000;
    big.storeDir = dir / "stores";
    auto refused = Session::create(big, *hmd, SessionOptions{});
    ASSERT_FALSE(refused.ok());
    EXPECT_EQ(refused.error().kind, ErrorKind::BadInput);
    EXPECT_EQ(refused.error().file, first.string());
    EXPECT_EQ(refused.error().where, "epoch");
}

}  // namespace
}  // namespace pcvr::session
