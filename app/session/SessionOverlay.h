#pragma once
// What the session overlays each frame, from the tools' and locomotion's state: the controller
// models, the tool hand's ray, the teleport and dash cross, the comfort vignette, the tape's
// ruled band, the measurements' polylines and polygons and their labels.

#include "core/Math.h"
#include "core/Rig.h"
#include "hmd/Hmd.h"
#include "interaction/Menu.h"
#include "interaction/Tools.h"
#include "locomotion/Locomotion.h"
#include "render/Overlay.h"

namespace pcvr::session {

/** A controller closer than this to the head (tracking metres) is a stand-in: the desk's
 *  emulated controllers sit at the eyes so that a ray goes through the cursor at every depth,
 *  and traces recorded at the desk replay them there. */
inline constexpr double kStandInM = 0.05;
/** How far along a stand-in's ray (tracking metres) the ray drawn from the stand-in hand
 *  meets it; the tool's ray is drawn this long. */
inline constexpr double kStandInAimM = 2.0;

/** Whether the controller is tracked and a stand-in (within kStandInM of the head). */
bool standIn(const hmd::FrameInput& input, int hand);

/** Where a hand is drawn (tracking space): its controller's pose, or for a stand-in (kStandInM)
 *  a hand 30 cm below, 12 cm to its side of and 40 cm ahead of the head, turned toward the point
 *  kStandInAimM along the controller's ray (which the desk's cursor covers). nullopt while the
 *  controller is not tracked. */
std::optional<Pose> drawnHand(const hmd::FrameInput& input, int hand);

/** The overlay for one frame, from the tools, locomotion, the rig and the frame's input (the
 *  head places the labels: each is 3 % of its distance from the head tall, so it reads alike
 *  near and far; they show metres, world units times metresPerUnit):
 *  - with controllerModels (interaction.controller_models), each tracked controller as a model
 *    (render::OverlayScene::solids) where drawnHand puts it, hand-sized at any scale: a dark
 *    grip behind the pose, a head in the hand's colour (left blue, right orange), a white tip
 *    where the ray starts; a stand-in's only while a ray is drawn from it;
 *  - the tool's ray only while the tool is in use (Tools::aiming), kStandInAimM long, from the
 *    hand as drawn (so the desk's ray runs from the stand-in below the view to the cursor);
 *  - menuPoint (the open menu's row the tool hand's ray meets, pointAtPanel): a ray from the
 *    tool hand as drawn to it;
 *  - the teleport and dash cross and its ray, the vignette, measurements, the tape's band;
 *  - shared: other viewers' measurements (a joined server's, SharedMeasurements::others),
 *    drawn as the tools' own.
 *  Empty when there is nothing to show (no tracked controller, no target, no vignette, no
 *  measurement). */
render::OverlayScene overlayFor(const interaction::Tools& tools,
                                const locomotion::Locomotion& locomotion, const Rig& rig,
                                const hmd::FrameInput& input, double metresPerUnit = 1.0,
                                bool controllerModels = true,
                                std::optional<glm::dvec3> menuPoint = std::nullopt,
                                std::span<const interaction::Measurement> shared = {});

/** The open menu as a panel on its hand: 11 cm above the hand's controller (in front of the
 *  head, 0.5 m ahead, while the controller is not tracked or is a stand-in), 0.2 m wide and 0.018 m
 * a row, both in tracking metres (times the rig's scale in the world, so it stays hand-sized),
 * parallel to the head's image plane; rows read "label: value". nullopt while the menu is closed.
 */
std::optional<render::OverlayScene::Panel> menuPanel(const interaction::Menu& menu,
                                                     const hmd::FrameInput& input, const Rig& rig);

/** A notice (a save said in the view): a light green label 2.5 cm tall (tracking metres times
 *  the rig's scale), 0.6 m ahead of the head and 10 cm below its eyes, so it follows the view. */
render::OverlayScene::Label noticeLabel(const std::string& text, const hmd::FrameInput& input,
                                        const Rig& rig);

/** Where a ray meets a menu panel: the row and the world point. */
struct PanelPoint {
    int row = 0;
    glm::dvec3 hitWorld{0.0};
};
/** The row of panel that rayWorld (unit direction) meets in front of its origin, nullopt where
 *  it misses the rows (beside, above, below them, or parallel to the panel). */
std::optional<PanelPoint> pointAtPanel(const render::OverlayScene::Panel& panel,
                                       const Ray& rayWorld);

/** A length as a label: "2.000 m" (metres to the millimetre). */
std::string lengthLabel(double metres);
/** An area as a label: "1.000 m2". */
std::string areaLabel(double squareMetres);

}  // namespace pcvr::session
