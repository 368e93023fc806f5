#pragma once
// Orientations in tracking space (Y up, -Z forward) shared by the desktop headset and the
// script language.

#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cmath>

namespace pcvr::hmd::detail {

/** The orientation whose -Z points along dir, with no roll (its X stays horizontal). */
inline glm::dquat lookAlong(const glm::dvec3& dir) {
    const glm::dvec3 d = glm::normalize(dir);
    const double yaw = std::atan2(-d.x, -d.z);
    const double pitch = std::asin(std::clamp(d.y, -1.0, 1.0));
    return glm::normalize(glm::angleAxis(yaw, glm::dvec3(0, 1, 0)) *
                          glm::angleAxis(pitch, glm::dvec3(1, 0, 0)));
}

}  // namespace pcvr::hmd::detail
