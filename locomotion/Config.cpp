#include "locomotion/Config.h"

#include <algorithm>
#include <cmath>
#include <string_view>
#include <utility>

namespace pcvr::locomotion {
namespace {

using nlohmann::json;

std::string keyName(const std::string& key) {
    return "locomotion." + key;
}

Result<double> number(const json& j, const std::string& file, const std::string& key) {
    if (!j.is_number() || !std::isfinite(j.get<double>()))
        return badInput(file, keyName(key), "must be a finite number");
    return j.get<double>();
}

Result<bool> boolean(const json& j, const std::string& file, const std::string& key) {
    if (!j.is_boolean()) return badInput(file, keyName(key), "must be true or false");
    return j.get<bool>();
}

/** One of the names, as the index into them. */
Result<int> choice(const json& j, const std::string& file, const std::string& key,
                   std::initializer_list<std::string_view> names) {
    std::string list;
    int i = 0;
    for (const std::string_view n : names) {
        if (j.is_string() && j.get<std::string>() == n) return i;
        list += (i ? ", " : "") + std::string(n);
        ++i;
    }
    return badInput(file, keyName(key), "must be one of " + list);
}

Result<Box3d> box(const json& j, const std::string& file, const std::string& key) {
    if (!j.is_array() || j.size() != 2 || !j[0].is_array() || j[0].size() != 3 ||
        !j[1].is_array() || j[1].size() != 3)
        return badInput(file, keyName(key), "must be [[min x, y, z], [max x, y, z]]");
    glm::dvec3 c[2];
    for (int k = 0; k < 2; ++k)
        for (int a = 0; a < 3; ++a) {
            auto v = number(j[k][a], file, key);
            if (!v) return v.error();
            c[k][a] = *v;
        }
    if (c[0].x > c[1].x || c[0].y > c[1].y || c[0].z > c[1].z)
        return badInput(file, keyName(key), "min must not exceed max");
    Box3d b;
    b.extend(c[0]);
    b.extend(c[1]);
    return b;
}

}  // namespace

Result<Config> parseConfig(const json& block, const std::string& file) {
    if (!block.is_object()) return badInput(file, "locomotion", "must be an object");
    Config config;
    Settings& s = config.settings;
    const std::pair<const char*, double*> numbers[] = {
        {"walk_speed_mps", &s.walkSpeedMps},
        {"vertical_speed_mps", &s.verticalSpeedMps},
        {"boost_factor", &s.boostFactor},
        {"stick_deadzone", &s.stickDeadzone},
        {"turn_rate_deg_per_s", &s.turnRateDegPerS},
        {"snap_angle_deg", &s.snapAngleDeg},
        {"snap_press_input", &s.snapPressInput},
        {"snap_release_input", &s.snapReleaseInput},
        {"fly_speed_mps", &s.flySpeedMps},
        {"fly_pad_speed_mps", &s.flyPadSpeedMps},
        {"trigger_press_level", &s.triggerPressLevel},
        {"trigger_release_level", &s.triggerReleaseLevel},
        {"target_distance_m", &s.targetDistanceM},
        {"min_target_distance_m", &s.minTargetDistanceM},
        {"max_target_distance_m", &s.maxTargetDistanceM},
        {"target_distance_rate_mps", &s.targetDistanceRateMps},
        {"dash_speed_mps", &s.dashSpeedMps},
        {"vignette_start_mps", &s.vignetteStartMps},
        {"vignette_full_mps", &s.vignetteFullMps},
        {"vignette_start_deg_per_s", &s.vignetteStartDegPerS},
        {"vignette_full_deg_per_s", &s.vignetteFullDegPerS},
        {"seated_eye_height_m", &s.seatedEyeHeightM},
        {"standing_eye_height_m", &s.standingEyeHeightM},
        {"max_step_s", &s.maxStepS},
        {"pick_radius_m", &config.pickRadiusM},
    };
    for (const auto& [key, value] : block.items()) {
        bool known = false;
        for (const auto& [name, target] : numbers) {
            if (key != name) continue;
            auto v = number(value, file, key);
            if (!v) return v.error();
            *target = *v;
            known = true;
        }
        if (known) continue;
        if (key == "technique") {
            const auto t =
                value.is_string() ? techniqueFromName(value.get<std::string>()) : std::nullopt;
            if (!t)
                return badInput(file, keyName(key),
                                "must be one of gamepad, walking, flying, teleport, dash");
            config.technique = *t;
        } else if (key == "turn_mode") {
            auto c = choice(value, file, key, {"smooth", "snap"});
            if (!c) return c.error();
            s.turnMode = *c == 0 ? TurnMode::Smooth : TurnMode::Snap;
        } else if (key == "ray_hand") {
            auto c = choice(value, file, key, {"left", "right"});
            if (!c) return c.error();
            s.rayHand = *c == 0 ? hmd::kLeftHand : hmd::kRightHand;
        } else if (key == "height_mode") {
            auto c = choice(value, file, key, {"tracked", "seated", "standing"});
            if (!c) return c.error();
            s.heightMode = *c == 0   ? HeightMode::Tracked
                           : *c == 1 ? HeightMode::Seated
                                     : HeightMode::Standing;
        } else if (key == "bounds") {
            auto b = box(value, file, key);
            if (!b) return b.error();
            s.bounds = *b;
            config.boundsGiven = true;
        } else if (key == "snap_to_surface") {
            auto b = boolean(value, file, key);
            if (!b) return b.error();
            s.snapToSurface = *b;
        } else if (key == "vignette") {
            auto b = boolean(value, file, key);
            if (!b) return b.error();
            s.vignetteEnabled = *b;
        } else {
            return badInput(file, keyName(key), "unknown key");
        }
    }
    // A target distance left at its default follows changed limits rather than failing them.
    if (!block.contains("target_distance_m"))
        s.targetDistanceM = std::clamp(s.targetDistanceM, s.minTargetDistanceM,
                                       std::max(s.minTargetDistanceM, s.maxTargetDistanceM));
    if (!(config.pickRadiusM > 0.0))
        return badInput(file, keyName("pick_radius_m"), "must be a positive number");
    PCVR_TRY(validateSettings(s, file));
    return config;
}

}  // namespace pcvr::locomotion
