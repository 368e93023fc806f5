#pragma once
// Gesture transform: the hands grab the world. Every rig is derived from the rig and the hands at
// the grab's start, never from the previous frame, so a long gesture does not drift.

#include "core/Math.h"
#include "core/Rig.h"

#include <array>

namespace pcvr::interaction {

/** Limits of the two-handed scale (world metres per tracking metre). */
struct GestureLimits {
    double minScale = 1e-6;
    double maxScale = 1e6;
    /** Hands closer than this at the grab's start (tracking metres) neither scale nor turn. */
    double minHandDistanceM = 0.01;
};

/** One hand: the world point under the hand at the start stays under it (heading and scale as
 *  at the start). Positions are tracking space. */
Rig oneHandGrab(const Rig& start, const glm::dvec3& handStart, const glm::dvec3& handNow);

/** Two hands: the rig's scale is start.scale times the hands' distance at the start over their
 *  distance now (hands apart: the world grows), clamped to the limits; the heading turns by the
 *  hands' turn about the vertical (tracking +Y; pitch and roll never change); the world point
 *  under the hands' midpoint at the start stays under their midpoint. Positions are tracking
 *  space. */
Rig twoHandGrab(const Rig& start, const std::array<glm::dvec3, 2>& handsStart,
                const std::array<glm::dvec3, 2>& handsNow, const GestureLimits& limits = {});

}  // namespace pcvr::interaction
