#include "interaction/Gesture.h"

#include <algorithm>
#include <cmath>

namespace pcvr::interaction {

Rig oneHandGrab(const Rig& start, const glm::dvec3& handStart, const glm::dvec3& handNow) {
    Rig rig = start;
    rig.positionWorld =
        start.positionWorld + (start.worldPoint(handStart) - start.worldPoint(handNow));
    return rig;
}

namespace {

/** Yaw of a tracking-space vector into out, degrees counter-clockwise about +Y as seen from
 *  above (0 along tracking +X, world +X at heading 0); false when the vector is (nearly)
 *  vertical. */
bool yawDeg(const glm::dvec3& v, double& out) {
    // Tracking (x, y, z) is world (x, -z, y) at heading 0.
    const double wx = v.x;
    const double wy = -v.z;
    if (std::hypot(wx, wy) < 1e-9) return false;
    out = glm::degrees(std::atan2(wy, wx));
    return true;
}

}  // namespace

Rig twoHandGrab(const Rig& start, const std::array<glm::dvec3, 2>& handsStart,
                const std::array<glm::dvec3, 2>& handsNow, const GestureLimits& limits) {
    const glm::dvec3 midStart = (handsStart[0] + handsStart[1]) * 0.5;
    const glm::dvec3 midNow = (handsNow[0] + handsNow[1]) * 0.5;
    const double d0 = glm::length(handsStart[1] - handsStart[0]);
    const double d1 = glm::length(handsNow[1] - handsNow[0]);
    Rig rig = start;
    if (d0 >= limits.minHandDistanceM && d1 > 0.0) {
        rig.scale = std::clamp(start.scale * d0 / d1, limits.minScale, limits.maxScale);
        double yaw0 = 0.0;
        double yaw1 = 0.0;
        if (yawDeg(handsStart[1] - handsStart[0], yaw0) &&
            yawDeg(handsNow[1] - handsNow[0], yaw1)) {
            // The world turns with the hands: a world direction that lay along the hands at
            // the start lies along them now.
            rig.headingDeg = start.headingDeg + (yaw0 - yaw1);
        }
    }
    const glm::dvec3 anchor = start.worldPoint(midStart);
    rig.positionWorld = start.positionWorld;
    rig.positionWorld += anchor - rig.worldPoint(midNow);
    return rig;
}

}  // namespace pcvr::interaction
