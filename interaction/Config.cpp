#include "interaction/Config.h"

#include <cstdio>
#include <string_view>

namespace pcvr::interaction {

Result<Config> parseConfig(const nlohmann::json& block, const std::string& file) {
    if (!block.is_object()) return badInput(file, "interaction", "must be an object");
    Config c;
    const auto name = [&](const std::string& key) -> Result<std::string> {
        const nlohmann::json& j = block[key];
        if (!j.is_string()) return badInput(file, "interaction." + key, "must be a string");
        return j.get<std::string>();
    };
    for (const auto& [key, value] : block.items()) {
        if (key == "tool") {
            auto n = name(key);
            if (!n) return n.error();
            auto t = toolFromName(*n);
            if (!t)
                return badInput(file, "interaction.tool",
                                "must be one of none, measure, tape, transform, lens");
            c.tool = *t;
        } else if (key == "measure_mode") {
            auto n = name(key);
            if (!n) return n.error();
            auto m = measureModeFromName(*n);
            if (!m) return badInput(file, "interaction.measure_mode", "must be distance or area");
            c.measureMode = *m;
        } else if (key == "triangulation") {
            auto n = name(key);
            if (!n) return n.error();
            auto t = triangulationFromName(*n);
            if (!t)
                return badInput(file, "interaction.triangulation",
                                "must be bowyer_watson or advancing_front");
            c.triangulation = *t;
        } else if (key == "pick") {
            auto n = name(key);
            if (!n) return n.error();
            auto m = pickModeFromName(*n);
            if (!m) return badInput(file, "interaction.pick", "must be point or surface");
            c.pick = *m;
        } else if (key == "controller_models") {
            if (!value.is_boolean())
                return badInput(file, "interaction.controller_models", "must be true or false");
            c.controllerModels = value.get<bool>();
        } else if (key == "hand") {
            auto n = name(key);
            if (!n) return n.error();
            if (*n != "left" && *n != "right")
                return badInput(file, "interaction.hand", "must be left or right");
            c.hand = *n == "left" ? hmd::kLeftHand : hmd::kRightHand;
        } else if (key == "lens") {
            if (!value.is_object()) return badInput(file, "interaction.lens", "must be an object");
            for (const auto& [lensKey, v] : value.items()) {
                const std::string where = "interaction.lens." + lensKey;
                if (lensKey == "shape") {
                    const auto shape =
                        v.is_string() ? lensShapeFromName(v.get<std::string>()) : std::nullopt;
                    if (!shape) return badInput(file, where, "must be sphere, box or cone");
                    c.lens.shape = *shape;
                } else if (lensKey == "radius_m" || lensKey == "distance_m") {
                    const bool radius = lensKey == "radius_m";
                    const double lo = radius ? c.lens.minRadiusM : 0.0;
                    const double hi = radius ? c.lens.maxRadiusM : 10.0;
                    if (!v.is_number() || !(v.get<double>() >= lo && v.get<double>() <= hi)) {
                        char range[64];
                        std::snprintf(range, sizeof range, "must be a number %g..%g", lo, hi);
                        return badInput(file, where, range);
                    }
                    (radius ? c.lens.radiusM : c.lens.distanceM) = v.get<double>();
                } else {
                    return badInput(file, where,
                                    "unknown key (known: shape, radius_m, distance_m)");
                }
            }
        } else {
            return badInput(file, "interaction." + key,
                            "unknown key (known: tool, measure_mode, triangulation, pick, "
                            "controller_models, hand, lens)");
        }
    }
    return c;
}

ToolSettings toolSettings(const Config& config, int locomotionRayHand) {
    ToolSettings s;
    s.tool = config.tool;
    s.measureMode = config.measureMode;
    s.triangulation = config.triangulation;
    s.pickMode = config.pick;
    s.lens = config.lens;
    s.hand = config.hand.value_or(locomotionRayHand == hmd::kLeftHand ? hmd::kRightHand
                                                                      : hmd::kLeftHand);
    return s;
}

}  // namespace pcvr::interaction
