#pragma once
// What the session overlays each frame, from the tools' and locomotion's state: the tool hand's
// ray, the teleport and dash cross, the comfort vignette, the tape with its markings, the
// measurements' polylines and polygons and their labels.

#include "core/Math.h"
#include "core/Rig.h"
#include "interaction/Tools.h"
#include "locomotion/Locomotion.h"
#include "render/Overlay.h"

namespace pcvr::session {

/** The overlay for one frame. headWorld places the labels: each is 3 % of its distance from
 *  the head tall, so it reads alike near and far; they show metres (world units times
 *  metresPerUnit). Empty when there is nothing to show (no tracked tool ray, no target, no
 *  vignette, no measurement). */
render::OverlayScene overlayFor(const interaction::Tools& tools,
                                const locomotion::Locomotion& locomotion, const Rig& rig,
                                const Pose& headWorld, double metresPerUnit = 1.0);

/** A length as a label: "2.000 m" (metres to the millimetre). */
std::string lengthLabel(double metres);
/** An area as a label: "1.000 m2". */
std::string areaLabel(double squareMetres);

}  // namespace pcvr::session
