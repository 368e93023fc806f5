#pragma once
// The "locomotion" block of a scene file (docs/scene.md, docs/locomotion.md): which technique a
// session starts with and its settings, parsed from JSON.

#include "locomotion/Locomotion.h"

#include <nlohmann/json.hpp>

namespace pcvr::locomotion {

/** What a scene asks of locomotion. */
struct Config {
    Technique technique = Technique::RealWalking;
    Settings settings;         ///< settings.bounds is used only where boundsGiven
    bool boundsGiven = false;  ///< false: the session bounds teleports by the clouds' bounds
    double pickRadiusM = 0.1;  ///< world metres: points this near the ray stand for the surface
};

/** Parses a scene's "locomotion" object. Keys are the settings' names in snake_case
 *  (walk_speed_mps...) plus technique, turn_mode, ray_hand, height_mode, bounds ([[min], [max]]),
 *  snap_to_surface, pick_radius_m and vignette (bool); unknown keys are rejected so that a typo
 *  does not pass silently. Errors say `file: locomotion.<key>: what`. */
Result<Config> parseConfig(const nlohmann::json& block, const std::string& file);

}  // namespace pcvr::locomotion
