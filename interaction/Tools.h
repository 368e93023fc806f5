#pragma once
// The tools a person holds: the precise measurement tool (distance and area), the virtual tape
// measure and the gesture transform, stepped once per frame from the headset's input after
// locomotion. Pure logic: time and input come in, the rig and the tools' state change, nothing
// is drawn here (render/ draws the state). See docs/interaction.md.

#include "core/Math.h"
#include "core/Rig.h"
#include "hmd/Hmd.h"
#include "interaction/Geometry.h"
#include "interaction/Gesture.h"
#include "interaction/Measurement.h"
#include "interaction/Picker.h"

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pcvr::interaction {

enum class Tool { None, Measure, Tape, Transform, Lens };
enum class MeasureMode { Distance, Area };
/** The see-through lens's shape (render::LensShape draws it; docs/layers.md, "Lens"). */
enum class LensShape { Sphere, Box, Cone };

/** "none", "measure", "tape", "transform", "lens". */
std::string_view toolName(Tool t);
std::optional<Tool> toolFromName(std::string_view name);
/** "distance", "area". */
std::string_view measureModeName(MeasureMode m);
std::optional<MeasureMode> measureModeFromName(std::string_view name);
/** "sphere", "box", "cone". */
std::string_view lensShapeName(LensShape s);
std::optional<LensShape> lensShapeFromName(std::string_view name);

/** The lens tool's defaults (interaction.lens) and how the thumbstick sizes it. Lengths are
 *  tracking metres, times the rig's scale in the world, like the pick window. */
struct LensSettings {
    LensShape shape = LensShape::Sphere;
    /** Sphere radius, box half-edge, or the cone's radius at the hand. */
    double radiusM = 0.25;
    /** How far ahead of the hand (along its ray) a sphere's or box's centre lies. */
    double distanceM = 0.5;
    double minRadiusM = 0.02;
    double maxRadiusM = 5.0;
    /** The radius grows (axis up) or shrinks (down) by e^(rate * deflection) per second of
     *  display time; deflections under deadZone are none. */
    double resizeRatePerS = 1.5;
    double deadZone = 0.2;
};

/** The lens this frame, in the world. */
struct LensState {
    LensShape shape = LensShape::Sphere;
    glm::dvec3 centre{0.0};
    glm::dquat orientation{1.0, 0.0, 0.0, 0.0};  ///< world <- the tool hand (the box's axes)
    double radiusM = 0.0;                        ///< world metres
};

struct ToolSettings {
    Tool tool = Tool::Measure;
    MeasureMode measureMode = MeasureMode::Distance;
    Triangulation triangulation = Triangulation::AdvancingFront;
    /** The controller whose trigger picks and whose menu, a and b buttons switch. */
    int hand = hmd::kLeftHand;
    /** Half-width of the pick window around the ray, tracking metres (times the rig's scale
     *  in the world, so a giant picks as an ordinary person does). */
    double pickRadiusM = 0.01;
    double maxPickDistanceM = 1000.0;  ///< tracking metres along the ray, times the scale
    /** What the measure tool's picks answer with: a scan point, or the splat surface. */
    PickMode pickMode = PickMode::Point;
    double triggerPressLevel = 0.5;    ///< pull that counts as a press (rising edge)
    double triggerReleaseLevel = 0.3;  ///< pull below which the trigger counts as released
    GestureLimits gesture;
    LensSettings lens;
};

/** Holds the active tool, the measurements and the gesture between frames. Not thread-safe.
 *
 *  Buttons (of ToolSettings::hand unless named): menu cycles the tool (measure, tape,
 *  transform, lens, none), a toggles the measure mode, b the triangulation (the desk keys F2, F3
 * and F4 are the session's commands for the same switches).
 *  - Measure: a trigger press picks along the hand's ray; distance mode makes a segment of
 *    every two picks, area mode adds each pick to the polygon and triangulates it anew. The left
 *    grip ends the measurement under way (kept when it measures something: two points, or an
 *    area of three or more), the right grip deletes the last measurement, the one under way
 *    first.
 *  - Tape: while both grips are held a tape spans the controllers; letting go keeps it.
 *  - Lens: a see-through lens on the tool hand (lens()): a sphere or box centred
 *    LensSettings::distanceM ahead of the hand, or the cone from each eye through the hand;
 *    the tool hand's axis pushed up or down grows or shrinks it (by display time, so replays
 *    repeat it), its a button cycles the shape (sphere, box, cone) instead of the measure mode.
 *  - Transform: one grip drags the world, two grips scale and turn it (Gesture.h); a change of
 *    the grips held starts a new grab from the rig as it is. */
class Tools {
  public:
    explicit Tools(ToolSettings settings = {});

    /** Switches at once: a tape or grab under way ends (a tape is kept), a measurement under way
     *  is ended as by the left grip. */
    void setTool(Tool tool);
    /** The lens's shape from now on (its size is kept). */
    void setLensShape(LensShape shape) { mLensShape = shape; }
    LensShape lensShape() const { return mLensShape; }
    /** The lens's radius, tracking metres (LensSettings::radiusM until the axis changes it). */
    double lensRadiusM() const { return mLensRadiusM; }
    /** The lens in the world this frame; nullopt unless the tool is the lens and its hand is
     *  tracked. */
    const std::optional<LensState>& lens() const { return mLens; }
    /** A measurement of the other mode under way is ended as by the left grip. */
    void setMeasureMode(MeasureMode mode);
    /** The area under way is triangulated anew; ended ones keep theirs. */
    void setTriangulation(Triangulation method);
    const ToolSettings& settings() const { return mSettings; }

    /** Steps the tools for one frame: buttons, picks (through picker; nullptr: every pick
     *  misses) and the gesture, which may move rig. */
    void update(const hmd::FrameInput& in, Rig& rig, Picker* picker);

    /** The measurements ended so far, oldest first. */
    const std::vector<Measurement>& ended() const { return mEnded; }
    /** The measurement under way (one or more points picked), if any. */
    const std::optional<Measurement>& current() const { return mCurrent; }
    /** ended() and the one under way where it measures something: what measurements.json
     *  holds. */
    std::vector<Measurement> measurements() const;
    /** The tape spanned this frame. */
    const std::optional<Measurement>& tape() const { return mTape; }
    /** The tool hand's ray this frame (world); nullopt when not tracked or no tool picks. */
    const std::optional<Ray>& ray() const { return mRay; }
    /** Whether the tool is in use this frame: it picks and the tool hand's trigger reads above
     *  0 (touched or pulled; the desk's R touches it). The overlay draws the ray only then. */
    bool aiming() const { return mRay.has_value() && mTriggerValue > 0.0f; }
    /** Where the last pick hit (world); nullopt before any or when it missed. */
    const std::optional<glm::dvec3>& lastPick() const { return mLastPick; }
    int picks() const { return mPicks; }
    int misses() const { return mMisses; }
    bool grabbing() const { return mGrab.has_value(); }

  private:
    struct Grab {
        Rig start;
        std::array<glm::dvec3, 2> hands{};  ///< tracking space at the start
        int mask = 0;                       ///< bit h: hand h grips
    };

    void addPoint(const glm::dvec3& p);
    void endMeasurement();
    void deleteLast();
    void endTape();
    void updateMeasure(const hmd::FrameInput& in, const Rig& rig, Picker* picker, bool pressed);
    void updateTape(const hmd::FrameInput& in, const Rig& rig);
    void updateTransform(const hmd::FrameInput& in, Rig& rig);
    void updateLens(const hmd::FrameInput& in, const Rig& rig);

    ToolSettings mSettings;
    std::vector<Measurement> mEnded;
    std::optional<Measurement> mCurrent;
    std::optional<Measurement> mTape;
    std::optional<Grab> mGrab;
    std::optional<Ray> mRay;
    std::optional<glm::dvec3> mLastPick;
    int mPicks = 0;
    int mMisses = 0;
    bool mTriggerDown = false;
    float mTriggerValue = 0.0f;  ///< the tool hand's trigger this frame
    std::array<hmd::ControllerState, 2> mPrev{};
    LensShape mLensShape = LensShape::Sphere;
    double mLensRadiusM = 0.0;
    std::optional<LensState> mLens;
    std::optional<TimeNs> mPrevTimeNs;  ///< the display time of the previous update
};

}  // namespace pcvr::interaction
