#pragma once
// The rig places the headset's tracking space (Y up, metres, as OpenVR/OpenXR report it) in the
// world (Z up, as survey data is: X east, Y north). Locomotion moves it; tools scale and turn it.

#include "core/Math.h"

namespace pcvr {

struct Rig {
    glm::dvec3 positionWorld{
        0.0};                 ///< world position of the tracking-space origin (the floor centre)
    double headingDeg = 0.0;  ///< counter-clockwise about world +Z; 0: tracking forward is +Y
    double scale = 1.0;       ///< world metres per tracking metre (> 0); 10 makes a giant

    /** world <- tracking, rotation and translation only; scale is applied separately to
     *  tracking-space positions (see worldPoint). */
    Pose worldFromTracking() const;
    /** A tracking-space point in the world, with scale. */
    glm::dvec3 worldPoint(const glm::dvec3& tracking) const;
    /** A tracking-space pose in the world (position scaled, orientation turned). */
    Pose worldPose(const Pose& tracking) const;
};

/** Tracking space (Y up, -Z forward) to world (Z up, +Y forward): +90 degrees about X. */
glm::dquat trackingToWorldAxes();

}  // namespace pcvr
