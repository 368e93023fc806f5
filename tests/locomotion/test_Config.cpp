// The scene's "locomotion" block.

#include "locomotion/Config.h"

#include <gtest/gtest.h>

namespace pcvr::locomotion {
namespace {

using nlohmann::json;

std::string errorOf(const json& block) {
    auto c = parseConfig(block, "scene.json");
    return c.ok() ? std::string("ok") : c.error().message();
}

TEST(Config, ParsesEveryKindOfKey) {
    const json block = {{"technique", "dash"},
                        {"walk_speed_mps", 3.5},
                        {"turn_mode", "snap"},
                        {"snap_angle_deg", 45},
                        {"ray_hand", "left"},
                        {"dash_speed_mps", 30.0},
                        {"bounds", {{0, 1, 2}, {10, 11, 12}}},
                        {"snap_to_surface", true},
                        {"pick_radius_m", 0.25},
                        {"vignette", false},
                        {"height_mode", "seated"},
                        {"seated_eye_height_m", 1.3}};
    auto c = parseConfig(block, "scene.json");
    ASSERT_TRUE(c.ok()) << c.error().message();
    EXPECT_EQ(c->technique, Technique::Dash);
    EXPECT_EQ(c->settings.walkSpeedMps, 3.5);
    EXPECT_EQ(c->settings.turnMode, TurnMode::Snap);
    EXPECT_EQ(c->settings.snapAngleDeg, 45.0);
    EXPECT_EQ(c->settings.rayHand, hmd::kLeftHand);
    EXPECT_EQ(c->settings.dashSpeedMps, 30.0);
    EXPECT_TRUE(c->boundsGiven);
    EXPECT_EQ(c->settings.bounds.min, glm::dvec3(0, 1, 2));
    EXPECT_EQ(c->settings.bounds.max, glm::dvec3(10, 11, 12));
    EXPECT_TRUE(c->settings.snapToSurface);
    EXPECT_EQ(c->pickRadiusM, 0.25);
    EXPECT_FALSE(c->settings.vignetteEnabled);
    EXPECT_EQ(c->settings.heightMode, HeightMode::Seated);
    EXPECT_EQ(c->settings.seatedEyeHeightM, 1.3);

    auto empty = parseConfig(json::object(), "scene.json");
    ASSERT_TRUE(empty.ok());
    EXPECT_EQ(empty->technique, Technique::RealWalking);
    EXPECT_FALSE(empty->boundsGiven);
    EXPECT_TRUE(empty->settings.bounds.empty());
    // Narrower limits pull the default distance along instead of failing.
    auto near = parseConfig({{"max_target_distance_m", 2.0}}, "scene.json");
    ASSERT_TRUE(near.ok()) << near.error().message();
    EXPECT_EQ(near->settings.targetDistanceM, 2.0);
}

TEST(Config, BadBlocksNameTheKey) {
    EXPECT_EQ(errorOf(json::array()), "scene.json: locomotion: must be an object");
    EXPECT_EQ(errorOf({{"technique", "swim"}}),
              "scene.json: locomotion.technique: must be one of gamepad, walking, flying, "
              "teleport, dash");
    EXPECT_EQ(errorOf({{"walk_sped_mps", 2}}), "scene.json: locomotion.walk_sped_mps: unknown key");
    EXPECT_EQ(errorOf({{"walk_speed_mps", "fast"}}),
              "scene.json: locomotion.walk_speed_mps: must be a finite number");
    EXPECT_EQ(errorOf({{"walk_speed_mps", -2}}),
              "scene.json: locomotion.walk_speed_mps: must be a number >= 0");
    EXPECT_EQ(errorOf({{"turn_mode", 3}}),
              "scene.json: locomotion.turn_mode: must be one of smooth, snap");
    EXPECT_EQ(errorOf({{"bounds", {{0, 0, 0}, {1, -1, 1}}}}),
              "scene.json: locomotion.bounds: min must not exceed max");
    EXPECT_EQ(errorOf({{"bounds", {1, 2, 3}}}),
              "scene.json: locomotion.bounds: must be [[min x, y, z], [max x, y, z]]");
    EXPECT_EQ(errorOf({{"snap_to_surface", 1}}),
              "scene.json: locomotion.snap_to_surface: must be true or false");
    EXPECT_EQ(errorOf({{"pick_radius_m", 0}}),
              "scene.json: locomotion.pick_radius_m: must be a positive number");
    EXPECT_EQ(errorOf({{"target_distance_m", 80}}),
              "scene.json: locomotion.target_distance_m: must be within the min and max target "
              "distances");
}

}  // namespace
}  // namespace pcvr::locomotion
