#pragma once
// FrameInput sequences built in code for the locomotion tests.

#include "hmd/Hmd.h"
#include "locomotion/Locomotion.h"

#include <cmath>
#include <functional>

namespace pcvr::locomotion::test {

constexpr double kMm = 1e-3;

/** Display time of frame i at hz, as the simulated headset computes it. */
inline TimeNs frameTime(std::int64_t i, double hz = 90.0) {
    return static_cast<TimeNs>(std::llround(static_cast<double>(i) * 1e9 / hz));
}

/** Rotation about tracking +Y (yaw, counter-clockwise seen from above: +90 looks toward -X). */
inline glm::dquat yaw(double deg) {
    return glm::angleAxis(glm::radians(deg), glm::dvec3(0.0, 1.0, 0.0));
}
/** Rotation about tracking +X (pitch: positive looks up). */
inline glm::dquat pitch(double deg) {
    return glm::angleAxis(glm::radians(deg), glm::dvec3(1.0, 0.0, 0.0));
}

/** A frame at time t: head at (0, 1.7, 0) looking forward, right controller at (0.2, 1.2, -0.3)
 *  pointing forward, every button released. */
inline hmd::FrameInput frameAt(TimeNs t) {
    hmd::FrameInput in;
    in.displayTimeNs = t;
    in.head = {Pose{{0.0, 1.7, 0.0}}, true};
    in.controllers[hmd::kRightHand] = {Pose{{0.2, 1.2, -0.3}}, true};
    return in;
}

/** Runs frames first..first+count-1 at hz; edit shapes each frame's input (frame index, input).
 *  Returns the next frame index, to continue from. */
inline std::int64_t run(Locomotion& loco, Rig& rig, std::int64_t count, double hz,
                        const std::function<void(std::int64_t, hmd::FrameInput&)>& edit,
                        std::int64_t first = 0) {
    for (std::int64_t i = first; i < first + count; ++i) {
        hmd::FrameInput in = frameAt(frameTime(i, hz));
        in.frameIndex = i;
        if (edit) edit(i, in);
        loco.update(in, rig);
    }
    return first + count;
}

/** Heading difference in degrees, wrapped to (-180, 180]. */
inline double headingDiff(double a, double b) {
    double d = std::fmod(a - b, 360.0);
    if (d <= -180.0) d += 360.0;
    if (d > 180.0) d -= 360.0;
    return d;
}

inline bool bitIdentical(const Rig& a, const Rig& b) {
    return a.positionWorld.x == b.positionWorld.x && a.positionWorld.y == b.positionWorld.y &&
           a.positionWorld.z == b.positionWorld.z && a.headingDeg == b.headingDeg &&
           a.scale == b.scale;
}

}  // namespace pcvr::locomotion::test
