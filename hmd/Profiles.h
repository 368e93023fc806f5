#pragma once
// Headset profiles: the optics and timing of real devices, for the simulated headset.

#include "hmd/Hmd.h"

namespace pcvr::hmd {

struct HmdProfile {
    std::string name;  ///< "vive", "rift_cv1", "index"
    double refreshHz = 90.0;
    double ipdM = 0.064;          ///< distance between the eyes, metres
    std::array<EyeInfo, 2> eyes;  ///< left, right
    /** The lens's visible area: radii of an ellipse around each eye's optical axis, as fractions
     *  of the viewport's width and height. Used only when the hidden_area effect asks for it. */
    glm::dvec2 lensRadius{0.53, 0.53};
};

/** A bundled profile by name: "vive" (HTC Vive: 1080x1200 per eye, 90 Hz, about 110 degrees),
 *  "rift_cv1" (Oculus Rift CV1: 1080x1200, 90 Hz), "index" (Valve Index: 1440x1600, 120 Hz).
 *  BadInput for an unknown name. ipdM overrides the default 64 mm when > 0. */
Result<HmdProfile> profileByName(const std::string& name, double ipdM = 0.0);

/** The names profileByName accepts. */
std::vector<std::string> profileNames();

}  // namespace pcvr::hmd
