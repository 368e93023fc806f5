#include "interaction/Config.h"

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
                                "must be one of none, measure, tape, transform");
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
        } else {
            return badInput(file, "interaction." + key,
                            "unknown key (known: tool, measure_mode, triangulation, pick, "
                            "controller_models, hand)");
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
    s.hand = config.hand.value_or(locomotionRayHand == hmd::kLeftHand ? hmd::kRightHand
                                                                      : hmd::kLeftHand);
    return s;
}

}  // namespace pcvr::interaction
