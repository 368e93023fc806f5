#include "core/Rig.h"

namespace pcvr {

glm::dquat trackingToWorldAxes() {
    return glm::angleAxis(glm::radians(90.0), glm::dvec3(1.0, 0.0, 0.0));
}

Pose Rig::worldFromTracking() const {
    const glm::dquat heading = glm::angleAxis(glm::radians(headingDeg), glm::dvec3(0.0, 0.0, 1.0));
    return Pose{positionWorld, glm::normalize(heading * trackingToWorldAxes())};
}

glm::dvec3 Rig::worldPoint(const glm::dvec3& tracking) const {
    return worldFromTracking().transformPoint(tracking * scale);
}

Pose Rig::worldPose(const Pose& tracking) const {
    const Pose w = worldFromTracking();
    return Pose{w.transformPoint(tracking.position * scale),
                glm::normalize(w.orientation * tracking.orientation)};
}

}  // namespace pcvr
