#pragma once
// The "interaction" block of a scene file (docs/scene.md, docs/interaction.md): which tool a
// session starts with, its mode, triangulation and hand.

#include "core/Result.h"
#include "interaction/Tools.h"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

namespace pcvr::interaction {

/** What a scene asks of the tools. */
struct Config {
    Tool tool = Tool::Measure;
    MeasureMode measureMode = MeasureMode::Distance;
    Triangulation triangulation = Triangulation::AdvancingFront;
    /** What the measure tool's picks answer with (interaction.pick). */
    PickMode pick = PickMode::Point;
    /** Whether the session draws a model of each tracked controller
     *  (interaction.controller_models). */
    bool controllerModels = true;
    /** The lens tool's shape and sizes (interaction.lens). */
    LensSettings lens;
    /** The tool's hand; nullopt: the hand locomotion does not cast its ray with. */
    std::optional<int> hand;
};

/** Parses a scene's "interaction" object: tool (none, measure, tape, transform, lens),
 *  measure_mode (distance, area), triangulation (bowyer_watson, advancing_front), pick (point,
 *  surface), controller_models (true, false), hand (left, right), lens (an object: shape
 *  sphere, box or cone; radius_m and distance_m, tracking metres, radius_m within the lens's
 *  min and max, distance_m 0..10).
 *  Unknown keys are rejected. Errors say `file: interaction.<key>: what`. */
Result<Config> parseConfig(const nlohmann::json& block, const std::string& file);

/** The tools' settings for a config, the hand resolved against locomotion's ray hand. */
ToolSettings toolSettings(const Config& config, int locomotionRayHand);

}  // namespace pcvr::interaction
