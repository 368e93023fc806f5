#pragma once
// What the session overlays each frame, from the tools' and locomotion's state: the tool hand's
// ray, the teleport and dash cross, the comfort vignette, the tape with its markings, the
// measurements' polylines and polygons and their labels.

#include "core/Math.h"
#include "core/Rig.h"
#include "hmd/Hmd.h"
#include "interaction/Menu.h"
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

/** The open menu as a panel on its hand: 11 cm above the hand's controller (in front of the
 *  head, 0.5 m ahead, while the controller is not tracked), 0.2 m wide and 0.018 m a row, both
 *  in tracking metres (times the rig's scale in the world, so it stays hand-sized), parallel to
 *  the head's image plane; rows read "label: value". nullopt while the menu is closed. */
std::optional<render::OverlayScene::Panel> menuPanel(const interaction::Menu& menu,
                                                     const hmd::FrameInput& input, const Rig& rig);

/** A length as a label: "2.000 m" (metres to the millimetre). */
std::string lengthLabel(double metres);
/** An area as a label: "1.000 m2". */
std::string areaLabel(double squareMetres);

}  // namespace pcvr::session
