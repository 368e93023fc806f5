// Scene files: every render and budget key with its default, and unknown keys rejected by name.

#include "app/session/Scene.h"
#include "app/session/Session.h"

#include <gtest/gtest.h>

namespace pcvr::session {
namespace {

using nlohmann::json;

json base() {
    return json{{"format", "pcvr-scene"}, {"version", 1}, {"clouds", {{{"path", "a.las"}}}}};
}

Result<Scene> parse(const json& doc) {
    return parseScene(doc, "scene.json", "/data");
}

std::string errorOf(const json& doc) {
    auto s = parse(doc);
    return s.ok() ? std::string("(parsed)") : s.error().message();
}

TEST(Scene, DefaultsWhenRenderAndBudgetAreAbsent) {
    auto s = parse(base());
    ASSERT_TRUE(s.ok()) << s.error().message();
    EXPECT_EQ(s->clouds.front(), std::filesystem::path("/data/a.las"));
    // The shipped look (app/session/Look.cpp).
    const render::RenderSettings look = shippedRender();
    EXPECT_EQ(s->render.primitive, look.primitive);
    EXPECT_EQ(s->render.pointSize.mode, look.pointSize.mode);
    EXPECT_EQ(s->render.pointSize.scale, look.pointSize.scale);
    EXPECT_EQ(effectList(s->render.effects), effectList(look.effects));
    EXPECT_FALSE(s->quality.has_value());
    EXPECT_EQ(s->render.color.mode, render::ColorMode::Auto);
    EXPECT_EQ(s->render.msaa, 0);
    EXPECT_FALSE(s->render.hiddenArea);
    EXPECT_EQ(s->render.stereo, render::StereoMode::TwoPass);
    EXPECT_EQ(s->nodeOrder, render::NodeOrder::FrontToBack);
    EXPECT_EQ(s->budgetPoints, 2'000'000u);
    EXPECT_FALSE(s->budgetMode.has_value());
    EXPECT_FALSE(s->budgetTargetMs.has_value());
    EXPECT_EQ(s->resolutionScale, 1.0);
}

TEST(Scene, EveryRenderKey) {
    json doc = base();
    doc["render"] = {
        {"primitive", "paraboloid"},
        {"point_size", {{"mode", "adaptive"}, {"scale", 1.5}, {"min_px", 2}, {"max_px", 12}}},
        {"color", "constant"},
        {"constant_color", {1.0, 0.5, 2.0}},
        {"msaa", 4},
        {"hidden_area", true},
        {"node_order", "unordered"},
        {"stereo", "single_pass"},
        {"background", {0.1, 0.2, 0.3}},
        {"quality", "dynamic"}};
    doc["hmd"] = {{"resolution_scale", 0.25}};
    auto s = parse(doc);
    ASSERT_TRUE(s.ok()) << s.error().message();
    EXPECT_EQ(s->render.primitive, render::Primitive::Paraboloid);
    EXPECT_EQ(s->render.pointSize.mode, render::SizeMode::Adaptive);
    EXPECT_EQ(s->render.pointSize.scale, 1.5);
    EXPECT_EQ(s->render.pointSize.minPx, 2.0f);
    EXPECT_EQ(s->render.pointSize.maxPx, 12.0f);
    EXPECT_EQ(s->render.color.mode, render::ColorMode::Constant);
    EXPECT_EQ(s->render.color.constant, glm::vec3(1.0f, 0.5f, 1.0f));  // clamped to 0..1
    EXPECT_EQ(s->render.msaa, 4);
    EXPECT_TRUE(s->render.hiddenArea);
    EXPECT_EQ(s->nodeOrder, render::NodeOrder::Unordered);
    EXPECT_EQ(s->render.stereo, render::StereoMode::SinglePass);
    EXPECT_EQ(s->render.background, glm::vec3(0.1f, 0.2f, 0.3f));
    EXPECT_EQ(s->quality, QualityMode::Dynamic);
    EXPECT_EQ(s->resolutionScale, 0.25);

    doc["render"] = {{"point_size", {{"mode", "attenuated"}, {"size_m", 0.03}}}};
    s = parse(doc);
    ASSERT_TRUE(s.ok()) << s.error().message();
    EXPECT_EQ(s->render.pointSize.mode, render::SizeMode::Attenuated);
    EXPECT_DOUBLE_EQ(s->render.pointSize.sizeM, 0.03);
    // The shorthand of earlier scenes stays.
    doc["render"] = {{"point_size_px", 5}};
    s = parse(doc);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s->render.pointSize.px, 5.0f);
}

TEST(Scene, EveryBudgetKey) {
    json doc = base();
    doc["budget"] = {{"points", 300000},
                     {"mode", "dynamic"},
                     {"target_ms", 100},
                     {"min_points", 1000},
                     {"max_points", 900000}};
    auto s = parse(doc);
    ASSERT_TRUE(s.ok()) << s.error().message();
    EXPECT_EQ(s->budgetPoints, 300'000u);
    EXPECT_EQ(s->budgetMode, BudgetMode::Dynamic);
    EXPECT_EQ(s->budgetTargetMs, 100.0);
    EXPECT_EQ(s->budget.minPoints, 1000u);
    EXPECT_EQ(s->budget.maxPoints, 900'000u);
}

TEST(Scene, BadValuesSayWhichKeyAndWhatIsAllowed) {
    const auto with = [](const char* block, json value) {
        json doc = base();
        doc[block] = std::move(value);
        return errorOf(doc);
    };
    EXPECT_EQ(with("render", {{"primitive", "cube"}}),
              "scene.json: render.primitive: must be one of square, round, paraboloid");
    EXPECT_EQ(with("render", {{"color", 3}}),
              "scene.json: render.color: must be one of auto, rgb, intensity, classification, "
              "elevation, return, constant");
    EXPECT_EQ(with("render", {{"msaa", 3}}), "scene.json: render.msaa: must be 0 (off), 2, 4 or 8");
    EXPECT_EQ(with("render", {{"hidden_area", 1}}),
              "scene.json: render.hidden_area: must be true or false");
    EXPECT_EQ(with("render", {{"point_size", {{"px", 2}}}}),
              "scene.json: render.point_size.mode: is required");
    EXPECT_EQ(with("render", {{"point_size", {{"mode", "fixed"}, {"min_px", 9}, {"max_px", 3}}}}),
              "scene.json: render.point_size: min_px must not exceed max_px");
    EXPECT_EQ(with("render", {{"point_size_px", 2}, {"point_size", {{"mode", "fixed"}}}}),
              "scene.json: render.point_size_px: give either point_size_px (shorthand for a "
              "fixed size) or point_size");
    EXPECT_EQ(with("render", {{"quality", "auto"}}),
              "scene.json: render.quality: must be \"fixed\" or \"dynamic\"");
    EXPECT_EQ(with("budget", {{"mode", "auto"}}),
              "scene.json: budget.mode: must be \"fixed\" or \"dynamic\"");
    EXPECT_EQ(with("budget", {{"min_points", 10}, {"max_points", 5}}),
              "scene.json: budget.min_points: must not exceed budget.max_points");
    EXPECT_EQ(with("hmd", {{"resolution_scale", 0}}),
              "scene.json: hmd.resolution_scale: must be within 0.05..2");
}

TEST(Scene, NamedStylesStartFromTheScenesRenderSettings) {
    json doc = base();
    doc["render"] = {{"primitive", "square"}, {"point_size_px", 3}, {"effects", {"edl"}}};
    doc["styles"] = {
        {"heights", {{"color", "elevation"}, {"point_size", {{"mode", "attenuated"}}}}},
        {"plain-2", {{"primitive", "round"}, {"effects", json::array()}}}};
    auto s = parse(doc);
    ASSERT_TRUE(s.ok()) << s.error().message();
    ASSERT_EQ(s->styles.size(), 2u);
    const render::RenderSettings& heights = s->styles.at("heights");
    EXPECT_EQ(heights.color.mode, render::ColorMode::Elevation);
    EXPECT_EQ(heights.pointSize.mode, render::SizeMode::Attenuated);
    EXPECT_EQ(heights.primitive, render::Primitive::Square);  // the scene's
    ASSERT_EQ(heights.effects.size(), 1u);                    // the scene's
    EXPECT_EQ(heights.effects[0].kind, render::EffectKind::Edl);
    const render::RenderSettings& plain = s->styles.at("plain-2");
    EXPECT_EQ(plain.primitive, render::Primitive::Round);
    EXPECT_TRUE(plain.effects.empty());
    EXPECT_EQ(plain.pointSize.px, 3.0f);
    EXPECT_TRUE(parse(base())->styles.empty());

    const auto styled = [&](const json& styles) {
        json d = base();
        d["styles"] = styles;
        return errorOf(d);
    };
    EXPECT_EQ(styled(json::array()), "scene.json: styles: must be an object of named styles");
    EXPECT_NE(styled({{"edl", json::object()}}).find("styles.edl: 'edl' names an effect style"),
              std::string::npos);
    EXPECT_NE(styled({{"none", json::object()}}).find("styles.none:"), std::string::npos);
    EXPECT_NE(styled({{"a+b", json::object()}}).find("styles.a+b: a style's name has letters"),
              std::string::npos);
    EXPECT_NE(styled({{"x", 3}}).find("styles.x: must be an object"), std::string::npos);
    EXPECT_NE(styled({{"x", {{"msaa", 4}}}}).find("styles.x.msaa: unknown key"), std::string::npos);
    EXPECT_NE(styled({{"x", {{"color", "purple"}}}}).find("styles.x.color:"), std::string::npos);
    EXPECT_NE(styled({{"x", {{"effects", {"sparkle"}}}}}).find("styles.x.effects[0]"),
              std::string::npos)
        << styled({{"x", {{"effects", {"sparkle"}}}}});
    EXPECT_NE(styled({{"x", {{"point_size_px", 0}}}}).find("styles.x.point_size_px"),
              std::string::npos);
}

TEST(Scene, GeneratedCloudsAndBoundsFractionStarts) {
    json doc = base();
    doc["clouds"] = {
        {{"generate",
          {{"kind", "mobile"}, {"points", 1000}, {"seed", 7}, {"origin", {1.0, 2.0, 3.0}}}}},
        {{"path", "b.las"}}};
    doc["start"] = {{"bounds_fraction", {0.5, 0.25, 1.0}}};
    auto s = parse(doc);
    ASSERT_TRUE(s.ok()) << s.error().message();
    ASSERT_EQ(s->generated.size(), 1u);
    EXPECT_EQ(s->generated[0].kind, cloud::ScanKind::Mobile);
    EXPECT_EQ(s->generated[0].points, 1000u);
    EXPECT_EQ(s->generated[0].seed, 7u);
    EXPECT_EQ(s->generated[0].origin, glm::dvec3(1.0, 2.0, 3.0));
    ASSERT_EQ(s->clouds.size(), 2u);
    EXPECT_EQ(s->clouds[0].filename(), "mobile_1000_s7_1.000_2.000_3.000.pcvr");
    EXPECT_EQ(s->clouds[1], std::filesystem::path("/data/b.las"));
    EXPECT_EQ(s->startFraction, glm::dvec3(0.5, 0.25, 1.0));
    doc["clouds"] = {{{"generate", {{"kind", "forest"}, {"points", 10}}}}};
    EXPECT_EQ(errorOf(doc),
              "scene.json: clouds[0].generate.kind: must be aerial, mobile or indoor");
    doc["clouds"] = {{{"generate", {{"kind", "aerial"}}}}};
    EXPECT_EQ(errorOf(doc), "scene.json: clouds[0].generate.points: is required");
}

TEST(Scene, UnknownKeysAreRejectedEverywhere) {
    json doc = base();
    doc["budgett"] = {{"points", 5}};
    EXPECT_EQ(errorOf(doc),
              "scene.json: budgett: unknown key (known: format, version, clouds, meshes, start, "
              "hmd, render, locomotion, budget, interaction, layers, focus, styles, change)");
    doc = base();
    doc["render"] = {{"primitive", "round"}, {"bogus", 1}};
    EXPECT_EQ(errorOf(doc).rfind("scene.json: render.bogus: unknown key (known: point_size_px,", 0),
              0u)
        << errorOf(doc);
    const std::vector<std::pair<const char*, json>> blocks = {
        {"start", {{"positon", {0, 0, 0}}}},
        {"hmd", {{"ipd", 0.06}}},
        {"budget", {{"point", 5}}},
        {"render", {{"point_size", {{"mode", "fixed"}, {"pixels", 3}}}}},
    };
    for (const auto& [block, value] : blocks) {
        doc = base();
        doc[block] = value;
        EXPECT_NE(errorOf(doc).find("unknown key"), std::string::npos) << block;
    }
    doc = base();
    doc["clouds"] = {{{"path", "a.las"}, {"paht", "b.las"}}};
    EXPECT_EQ(errorOf(doc), "scene.json: clouds[0].paht: unknown key (known: path, units, epoch)");
}

TEST(Scene, RenderMethodAndComputeQuality) {
    json doc = base();
    auto s = parse(doc);
    ASSERT_TRUE(s.ok()) << s.error().message();
    EXPECT_EQ(s->render.method, render::RenderMethod::Points);
    EXPECT_EQ(s->render.computeQuality, render::ComputeQuality::Basic);
    doc["render"] = {{"method", "compute"}, {"compute_quality", "high"}};
    s = parse(doc);
    ASSERT_TRUE(s.ok()) << s.error().message();
    EXPECT_EQ(s->render.method, render::RenderMethod::Compute);
    EXPECT_EQ(s->render.computeQuality, render::ComputeQuality::High);
    // auto with MSAA parses: the renderer takes GL_POINTS for it.
    doc["render"] = {{"method", "auto"}, {"msaa", 4}};
    s = parse(doc);
    ASSERT_TRUE(s.ok()) << s.error().message();
    EXPECT_EQ(s->render.method, render::RenderMethod::Auto);
    doc["render"] = {{"method", "gl_points"}};
    EXPECT_EQ(errorOf(doc), "scene.json: render.method: must be one of points, compute, auto");
    doc["render"] = {{"compute_quality", "best"}};
    EXPECT_EQ(errorOf(doc), "scene.json: render.compute_quality: must be one of basic, high");
    doc["render"] = {{"method", "compute"}, {"msaa", 4}};
    EXPECT_EQ(errorOf(doc),
              "scene.json: render.msaa: the compute method draws without MSAA (compute_quality "
              "high blends instead); use msaa 0 or method points");
}

}  // namespace
}  // namespace pcvr::session
