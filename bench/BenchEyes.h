#pragma once
// Both eyes of a VR headset (1440 x 1600 px each, about 100 degrees, 64 mm apart) for the
// benchmarks that select nodes without a session.

#include "core/Math.h"

#include <glm/gtc/quaternion.hpp>

#include <array>
#include <cmath>

namespace pcvr::bench {

/** The eyes of a head at `head` (world metres) looking along heading (radians from +y towards
 *  +x) and pitch (radians above the horizon). */
inline std::array<View, 2> vrEyes(const glm::dvec3& head, double headingRad, double pitchRad) {
    const glm::dvec3 dir(std::sin(headingRad) * std::cos(pitchRad),
                         std::cos(headingRad) * std::cos(pitchRad), std::sin(pitchRad));
    const glm::dvec3 up = std::abs(pitchRad) > 1.5 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
    const glm::dquat q = glm::quatLookAtRH(glm::normalize(dir), up);
    std::array<View, 2> views;
    for (int e = 0; e < 2; ++e) {
        View& v = views[e];
        v.eyeInWorld.orientation = q;
        v.eyeInWorld.position = head + q * glm::dvec3(e == 0 ? -0.032 : 0.032, 0.0, 0.0);
        v.fov =
            e == 0 ? FovTangents{-1.39, 1.25, 1.47, -1.47} : FovTangents{-1.25, 1.39, 1.47, -1.47};
        v.width = 1440;
        v.height = 1600;
    }
    return views;
}

}  // namespace pcvr::bench
