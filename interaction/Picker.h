#pragma once
// What the tools ask of whoever can see the scene's points (the renderer's pick pass): which scan
// point does a ray from a controller target, or where does it meet the points' surface?

#include "core/Math.h"

#include <optional>
#include <string_view>

namespace pcvr::interaction {

/** What a pick answers with (interaction.pick). */
enum class PickMode {
    /** A real scan point, at its exact coordinates: the one nearest the ray in the window,
     *  nearest along the ray first, then nearest to its axis (docs/interaction.md, "Picks"). */
    Point,
    /** The point on the ray's axis at the depth of the splat surface the window sees. */
    Surface,
};

/** "point", "surface". */
std::string_view pickModeName(PickMode mode);
std::optional<PickMode> pickModeFromName(std::string_view name);

/** A pick along a controller's ray, world metres. */
struct PickRequest {
    Ray rayWorld;               ///< unit direction
    double radiusM = 0.01;      ///< half-width of the window around the ray that may answer
    double maxDistanceM = 1e3;  ///< along the ray
    PickMode mode = PickMode::Point;
};

/** Answers pick requests. Not thread-safe; called from the frame step. */
class Picker {
  public:
    virtual ~Picker() = default;
    /** The scan point (PickMode::Point) or the surface point on the ray's axis
     *  (PickMode::Surface) the request's window answers with, or nullopt where it holds
     *  nothing up to maxDistanceM. */
    virtual std::optional<glm::dvec3> pick(const PickRequest& request) = 0;
};

}  // namespace pcvr::interaction
