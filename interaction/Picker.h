#pragma once
// What the tools ask of whoever can see the scene's points (the renderer's pick pass): where
// does a ray from a controller meet the surface?

#include "core/Math.h"

#include <optional>

namespace pcvr::interaction {

/** A pick along a controller's ray, world metres. */
struct PickRequest {
    Ray rayWorld;               ///< unit direction
    double radiusM = 0.01;      ///< half-width of the window around the ray that may answer
    double maxDistanceM = 1e3;  ///< along the ray
};

/** Answers pick requests. Not thread-safe; called from the frame step. */
class Picker {
  public:
    virtual ~Picker() = default;
    /** The point on the ray's axis at the depth of the nearest surface within the request's
     *  window, or nullopt where the window sees nothing up to maxDistanceM. */
    virtual std::optional<glm::dvec3> pick(const PickRequest& request) = 0;
};

}  // namespace pcvr::interaction
