// Post effects and accuracy in a session: render.effects and render.accuracy from scene files,
// the frames.csv columns of what ran, effects toggled at run time, and the accuracy figures
// against the reference rendering on a real scan (las/autzen_trim.las).

#include "app/session/Replay.h"
#include "app/session/Session.h"

#include "tests/render/GlTest.h"
#include "tests/session/SessionSupport.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

namespace pcvr::session {
namespace {

using nlohmann::json;
using render::EffectKind;
using render::test::GlTest;

json sceneDoc(json render) {
    return json{{"format", "pcvr-scene"},
                {"version", 1},
                {"clouds", {{{"path", "a.las"}}}},
                {"render", std::move(render)}};
}

std::string errorOf(const json& render) {
    auto s = parseScene(sceneDoc(render), "scene.json", "/data");
    return s.ok() ? std::string("(parsed)") : s.error().message();
}

TEST(SceneEffects, EffectsAreListedInOrderWithTheirParameters) {
    auto s = parseScene(
        sceneDoc(
            {{"effects",
              {{{"name", "fill"}, {"radius_px", 3}, {"depth_threshold", 0.2}, {"min_neighbors", 4}},
               "edl",
               {{"name", "ssao"}, {"samples", 8}, {"radius_m", 0.25}, {"blur_px", 0}},
               {{"name", "edges"}, {"color", {1, 0, 0}}, {"width_px", 2}}}},
             {"accuracy", true}}),
        "scene.json", "/data");
    ASSERT_TRUE(s.ok()) << s.error().message();
    const std::vector<render::EffectSettings>& fx = s->render.effects;
    ASSERT_EQ(fx.size(), 4u);
    EXPECT_EQ(fx[0].kind, EffectKind::Fill);
    EXPECT_EQ(fx[0].fill.radiusPx, 3);
    EXPECT_EQ(fx[0].fill.depthThreshold, 0.2);
    EXPECT_EQ(fx[0].fill.minNeighbors, 4);
    EXPECT_EQ(fx[1].kind, EffectKind::Edl);
    EXPECT_EQ(fx[1].edl.strength, render::EdlEffect{}.strength);  // the default
    EXPECT_EQ(fx[2].ssao.samples, 8);
    EXPECT_EQ(fx[2].ssao.radiusM, 0.25);
    EXPECT_EQ(fx[2].ssao.blurPx, 0);
    EXPECT_EQ(fx[3].edges.color, glm::vec3(1, 0, 0));
    EXPECT_EQ(fx[3].edges.widthPx, 2);
    EXPECT_TRUE(s->accuracy);

    // Without the key: the shipped look's effects; an empty list: none.
    auto unlisted = parseScene(sceneDoc(json::object()), "scene.json", "/data");
    ASSERT_TRUE(unlisted.ok());
    EXPECT_EQ(effectList(unlisted->render.effects), effectList(shippedRender().effects));
    EXPECT_FALSE(unlisted->accuracy);
    auto none = parseScene(sceneDoc({{"effects", json::array()}}), "scene.json", "/data");
    ASSERT_TRUE(none.ok());
    EXPECT_TRUE(none->render.effects.empty());
}

TEST(SceneEffects, BadEffectListsAreRefusedByKey) {
    EXPECT_EQ(errorOf({{"effects", "edl"}}), "scene.json: render.effects: must be an array");
    EXPECT_EQ(errorOf({{"effects", {"glow"}}}),
              "scene.json: render.effects[0].name: must be one of fill, edl, ssao, blur, edges");
    EXPECT_EQ(errorOf({{"effects", {{{"name", "edl"}, {"radius", 2}}}}}),
              "scene.json: render.effects[0].radius: unknown key (known: name, strength, "
              "radius_px, neighbors)");
    EXPECT_EQ(errorOf({{"effects", {{{"name", "fill"}, {"radius_px", 9}}}}}),
              "scene.json: render.effects[0].radius_px: must be an integer from 1 to 8");
    EXPECT_EQ(errorOf({{"effects", {{{"name", "fill"}, {"radius_px", 1}, {"min_neighbors", 3}}}}}),
              "scene.json: render.effects[0]: fill.min_neighbors: must be 1..2 * radius_px");
    EXPECT_EQ(errorOf({{"effects", {{{"name", "edl"}, {"neighbors", 6}}}}}),
              "scene.json: render.effects[0]: edl.neighbors: must be 4 or 8");
    EXPECT_EQ(errorOf({{"effects", {"blur", "edl", "blur"}}}),
              "scene.json: render.effects: blur: listed twice");
    EXPECT_EQ(errorOf({{"accuracy", 1}}), "scene.json: render.accuracy: must be true or false");
}

/** autzen_trim.las from the south edge, 60 m up, looking north, at a tenth of a Vive's eye, in
 *  1 px squares without effects (the renderer's defaults, not the shipped look). */
Scene autzenScene() {
    Scene scene = test::autzenFromSouth(test::sharedData("las/autzen_trim.las"));
    scene.render = render::RenderSettings{};
    scene.render.pointSize.px = 1.0f;
    scene.resolutionScale = 0.1;
    return scene;
}

std::unique_ptr<hmd::Hmd> simulated(std::int64_t frames) {
    return test::scriptedHmd("start 0 1.7 0\nturn by 30 in 0.1 s\n", frames);
}

class SessionEffects : public GlTest {
  protected:
    /** Runs scene for `frames` frames into DIR as a replay would; the results and frames.csv. */
    std::pair<std::vector<FrameResult>, std::string> replay(const Scene& scene, int frames,
                                                            const std::string& name) {
        const auto dir = test::scratchDir(name);
        ReplayOptions options;
        options.outDir = dir;
        options.writeImages = false;
        auto hmd = simulated(frames);
        auto session = Session::create(scene, *hmd, SessionOptions{});
        EXPECT_TRUE(session.ok()) << session.error().message();
        if (!session) return {};
        auto files =
            ReplayFiles::create(options, (*session)->renderer().passNames(), scene.accuracy);
        EXPECT_TRUE(files.ok());
        std::vector<FrameResult> results;
        EXPECT_TRUE((*session)
                        ->run([&](const hmd::FrameInput& in, const FrameResult& r) {
                            results.push_back(r);
                            return (*files)->add(in, r, (*session)->renderer());
                        })
                        .ok());
        EXPECT_TRUE((*files)->commit().ok());
        return {results, test::readFile(dir / "frames.csv")};
    }
};

std::string header(const std::string& csv) {
    return csv.substr(0, csv.find('\n'));
}

TEST_F(SessionEffects, FramesCsvNamesOnlyTheEffectsThatRan) {
    Scene scene = autzenScene();
    render::EffectSettings fill;
    fill.kind = EffectKind::Fill;
    render::EffectSettings edl;
    edl.kind = EffectKind::Edl;
    scene.render.effects = {fill, edl};
    const auto [results, csv] = replay(scene, 2, "effects_columns");
    // The renderer's passes, then the overlay's that ran: the controllers' models (the tool's
    // ray shows only while its trigger is touched, which this trace never does).
    EXPECT_EQ(header(csv),
              "frame,t_ns,cpu_ms,gpu_ms,points,budget,nodes,target_ms,missed,gpu_ms_clear,"
              "gpu_ms_points,gpu_ms_fill,gpu_ms_edl,gpu_ms_controllers");
    ASSERT_EQ(results.size(), 2u);
    for (const FrameResult& r : results) EXPECT_FALSE(r.accuracy.has_value());

    const auto [plainResults, plainCsv] = replay(autzenScene(), 1, "effects_none");
    EXPECT_EQ(header(plainCsv),
              "frame,t_ns,cpu_ms,gpu_ms,points,budget,nodes,target_ms,missed,gpu_ms_clear,"
              "gpu_ms_points,gpu_ms_controllers");
    // Without a tool and without controller models nothing is overlaid: no overlay column.
    Scene bare = autzenScene();
    bare.interaction.tool = interaction::Tool::None;
    bare.interaction.controllerModels = false;
    EXPECT_EQ(header(replay(bare, 1, "effects_bare").second),
              "frame,t_ns,cpu_ms,gpu_ms,points,budget,nodes,target_ms,missed,gpu_ms_clear,"
              "gpu_ms_points");
}

TEST_F(SessionEffects, EffectsToggleAtRunTime) {
    auto hmd = simulated(3);
    auto session = Session::create(autzenScene(), *hmd, SessionOptions{});
    ASSERT_TRUE(session.ok()) << session.error().message();
    std::vector<std::vector<std::string>> rows;
    auto frames = (*session)->run([&](const hmd::FrameInput& in, const FrameResult& r) {
        std::vector<std::string> names;
        for (const render::PassTime& p : r.times.passes) names.push_back(p.name);
        rows.push_back(names);
        // After the first frame SSAO comes on; after the second it goes again.
        render::EffectSettings ssao;
        ssao.kind = EffectKind::Ssao;
        if (in.frameIndex == 0) return (*session)->setEffects({ssao});
        if (in.frameIndex == 1) return (*session)->setEffects({});
        return Status(Ok{});
    });
    ASSERT_TRUE(frames.ok()) << frames.error().message();
    ASSERT_EQ(rows.size(), 3u);
    EXPECT_EQ(rows[0], (std::vector<std::string>{"clear", "points"}));
    EXPECT_EQ(rows[1], (std::vector<std::string>{"clear", "points", "ssao"}));
    EXPECT_EQ(rows[2], (std::vector<std::string>{"clear", "points"}));
    EXPECT_TRUE((*session)->scene().render.effects.empty());
}

TEST(SessionEffectsToggle, SwitchedOnEffectsKeepTheirOrder) {
    std::vector<render::EffectSettings> fx;
    fx = toggled(fx, EffectKind::Edges);
    fx = toggled(fx, EffectKind::Fill);
    fx = toggled(fx, EffectKind::Edl);
    ASSERT_EQ(effectList(fx), "fill, edl, edges");
    fx = toggled(fx, EffectKind::Fill);
    EXPECT_EQ(effectList(fx), "edl, edges");
    EXPECT_EQ(effectList(toggled(toggled(fx, EffectKind::Edl), EffectKind::Edges)), "none");
}

// Desk keys F7 (fill) and F9 (ssao), pressed in a scripted trace as a user would at the desk,
// switch effects on and, pressed again, off: the frames' pass rows follow.
TEST_F(SessionEffects, DeskKeysSwitchEffectsFromATrace) {
    auto hmd = test::scriptedHmd(
        "hold 0.03 s\nkey F7 for 0.03 s\nkey F9 for 0.03 s\nhold 0.03 s\nkey F7 for 0.03 s\n"
        "hold 0.03 s\n");
    ASSERT_NE(hmd, nullptr);
    auto session = Session::create(autzenScene(), *hmd, SessionOptions{});
    ASSERT_TRUE(session.ok()) << session.error().message();
    std::vector<std::string> seen;
    ASSERT_TRUE((*session)
                    ->run([&](const hmd::FrameInput&, const FrameResult& r) {
                        std::string names;
                        for (const render::PassTime& p : r.times.passes)
                            if (p.name != "clear" && p.name != "points" && p.name != "overlay")
                                names += (names.empty() ? "" : "+") + p.name;
                        if (seen.empty() || seen.back() != names) seen.push_back(names);
                        return Status(Ok{});
                    })
                    .ok());
    EXPECT_EQ(seen, (std::vector<std::string>{"", "fill", "fill+ssao", "ssao"}));
}

/** Column `name` of every data row of csv. */
std::vector<double> column(const std::string& csv, const std::string& name) {
    std::istringstream in(csv);
    std::string line;
    std::getline(in, line);
    std::istringstream head(line);
    std::string cell;
    int index = -1;
    for (int i = 0; std::getline(head, cell, ','); ++i)
        if (cell == name) index = i;
    std::vector<double> values;
    while (index >= 0 && std::getline(in, line)) {
        std::istringstream row(line);
        for (int i = 0; std::getline(row, cell, ','); ++i)
            if (i == index) values.push_back(cell == "inf" ? INFINITY : std::stod(cell));
    }
    return values;
}

// The reference scores perfectly against itself (shading effects are applied to both); 1-pixel
// points leave holes that filling closes most of, and both show in frames.csv.
TEST_F(SessionEffects, AccuracyAgainstTheReferenceRendering) {
    Scene same = autzenScene();
    same.accuracy = true;
    render::EffectSettings edl;
    edl.kind = EffectKind::Edl;
    same.render.effects = {edl};
    same.render = referenceSettings(same.render);
    EXPECT_EQ(same.render.effects.size(), 1u);
    const auto [sameResults, sameCsv] = replay(same, 2, "accuracy_same");
    ASSERT_EQ(sameResults.size(), 2u);
    for (const FrameResult& r : sameResults) {
        ASSERT_TRUE(r.accuracy.has_value());
        EXPECT_GT(r.accuracy->silhouettePixels, 1000u);
        EXPECT_EQ(r.accuracy->holes, 0.0);
        EXPECT_EQ(r.accuracy->psnrDb, INFINITY);
        EXPECT_EQ(r.accuracy->ssim, 1.0);
    }
    EXPECT_EQ(column(sameCsv, "psnr_db"), (std::vector<double>{INFINITY, INFINITY}));

    Scene small = autzenScene();
    small.accuracy = true;
    const auto [smallResults, smallCsv] = replay(small, 1, "accuracy_points");
    Scene filled = small;
    render::EffectSettings fill;
    fill.kind = EffectKind::Fill;
    filled.render.effects = {fill};
    const auto [filledResults, filledCsv] = replay(filled, 1, "accuracy_fill");
    const render::Accuracy& a = *smallResults.at(0).accuracy;
    const render::Accuracy& b = *filledResults.at(0).accuracy;
    EXPECT_GT(a.holes, 0.05) << "1 px points at a tenth of a Vive's eye leave holes";
    EXPECT_LT(b.holes, 0.5 * a.holes);
    EXPECT_GT(b.psnrDb, a.psnrDb);
    EXPECT_GT(b.ssim, a.ssim);
    EXPECT_TRUE(std::isfinite(a.psnrDb) && a.ssim > 0.0 && a.ssim < 1.0);
    EXPECT_EQ(column(smallCsv, "holes"), std::vector<double>{a.holes});
    EXPECT_EQ(column(filledCsv, "ssim"), std::vector<double>{b.ssim});
}

}  // namespace
}  // namespace pcvr::session
