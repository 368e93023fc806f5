// The scene's "interaction" block.

#include "interaction/Config.h"

#include <gtest/gtest.h>

namespace pcvr::interaction {
namespace {

TEST(InteractionConfig, ParsesEveryKeyAndDefaultsTheHandToTheOtherOne) {
    auto c = parseConfig(nlohmann::json::parse(R"({"tool": "tape", "measure_mode": "area",
        "triangulation": "bowyer_watson", "pick": "surface", "controller_models": false})"),
                         "s.json");
    ASSERT_TRUE(c.ok()) << c.error().message();
    EXPECT_EQ(c->tool, Tool::Tape);
    EXPECT_EQ(c->measureMode, MeasureMode::Area);
    EXPECT_EQ(c->triangulation, Triangulation::BowyerWatson);
    EXPECT_EQ(c->pick, PickMode::Surface);
    EXPECT_FALSE(c->controllerModels);
    EXPECT_EQ(toolSettings(*c, hmd::kRightHand).pickMode, PickMode::Surface);
    EXPECT_FALSE(c->hand);
    EXPECT_EQ(toolSettings(*c, hmd::kRightHand).hand, hmd::kLeftHand);
    EXPECT_EQ(toolSettings(*c, hmd::kLeftHand).hand, hmd::kRightHand);
    auto r = parseConfig(nlohmann::json::parse(R"({"hand": "right"})"), "s.json");
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(toolSettings(*r, hmd::kRightHand).hand, hmd::kRightHand);
    // Defaults.
    auto d = parseConfig(nlohmann::json::object(), "s.json");
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d->tool, Tool::Measure);
    EXPECT_EQ(d->measureMode, MeasureMode::Distance);
    EXPECT_EQ(d->triangulation, Triangulation::AdvancingFront);
    EXPECT_EQ(d->pick, PickMode::Point);
    EXPECT_TRUE(d->controllerModels);
    EXPECT_EQ(d->lens.shape, LensShape::Sphere);
    auto l = parseConfig(nlohmann::json::parse(
                             R"({"tool": "lens", "lens": {"shape": "cone", "radius_m": 0.4,
                                 "distance_m": 1.5}})"),
                         "s.json");
    ASSERT_TRUE(l.ok()) << l.error().message();
    EXPECT_EQ(l->tool, Tool::Lens);
    const ToolSettings t = toolSettings(*l, hmd::kRightHand);
    EXPECT_EQ(t.lens.shape, LensShape::Cone);
    EXPECT_DOUBLE_EQ(t.lens.radiusM, 0.4);
    EXPECT_DOUBLE_EQ(t.lens.distanceM, 1.5);
}

TEST(InteractionConfig, BadValuesNameTheirKey) {
    const std::pair<const char*, const char*> cases[] = {
        {R"({"tool": "ruler"})",
         "s.json: interaction.tool: must be one of none, measure, tape, transform, lens"},
        {R"({"lens": {"shape": "cylinder"}})",
         "s.json: interaction.lens.shape: must be sphere, box or cone"},
        {R"({"lens": {"radius_m": 0}})",
         "s.json: interaction.lens.radius_m: must be a number 0.02..5"},
        {R"({"lens": {"distance_m": "far"}})",
         "s.json: interaction.lens.distance_m: must be a number 0..10"},
        {R"({"lens": {"size": 1}})",
         "s.json: interaction.lens.size: unknown key (known: shape, radius_m, distance_m)"},
        {R"({"lens": 1})", "s.json: interaction.lens: must be an object"},
        {R"({"measure_mode": 3})", "s.json: interaction.measure_mode: must be a string"},
        {R"({"triangulation": "ear"})",
         "s.json: interaction.triangulation: must be bowyer_watson or advancing_front"},
        {R"({"hand": "both"})", "s.json: interaction.hand: must be left or right"},
        {R"({"pick": "splat"})", "s.json: interaction.pick: must be point or surface"},
        {R"({"controller_models": 1})",
         "s.json: interaction.controller_models: must be true or false"},
        {R"({"tol": "tape"})",
         "s.json: interaction.tol: unknown key (known: tool, measure_mode, "
         "triangulation, pick, controller_models, hand, lens)"},
        {R"([1])", "s.json: interaction: must be an object"},
    };
    for (const auto& [doc, message] : cases) {
        auto c = parseConfig(nlohmann::json::parse(doc), "s.json");
        ASSERT_FALSE(c.ok()) << doc;
        EXPECT_EQ(c.error().message(), message);
    }
}

}  // namespace
}  // namespace pcvr::interaction
