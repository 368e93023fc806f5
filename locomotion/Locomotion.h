#pragma once
// Locomotion: moves the Rig (tracking space -> world) from one frame's input. Pure logic: time is
// the frame's display time, never a clock; nothing here draws. See docs/locomotion.md.
//
// Units: every speed and distance setting is in tracking metres (per second). The rig's scale
// multiplies them into world metres, so a giant (scale 10) travels ten times as far through the
// world per second and sees the scene flow past exactly as a scale-1 viewer does at the same
// setting. Angles are degrees, counter-clockwise about world +Z as Rig::headingDeg.

#include "core/Math.h"
#include "core/Result.h"
#include "core/Rig.h"
#include "hmd/Hmd.h"
#include "locomotion/SurfacePick.h"

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pcvr::locomotion {

enum class Technique {
    Gamepad,         ///< gamepad sticks and keyboard (WASD, arrows) relative to the gaze
    RealWalking,     ///< the tracked head alone; the rig stays where it is
    JoystickFlying,  ///< trigger flies along the controller ray, pad backward and sideways
    PointTeleport,   ///< a cross on the ray; a trigger press puts the feet on it at once
    Dash,            ///< as teleport, but a fast glide at constant speed; controls locked
};

/** "gamepad", "walking", "flying", "teleport", "dash". */
std::string_view techniqueName(Technique t);
/** The technique with that name, or nullopt. */
std::optional<Technique> techniqueFromName(std::string_view name);
/** Every technique, in declaration order. */
std::vector<Technique> allTechniques();

enum class TurnMode {
    Smooth,  ///< heading changes at turnRateDegPerS times the turn input
    Snap,    ///< each push of the turn input past the press threshold turns snapAngleDeg at once
};

/** How the eye height is set. The offset found is added to the rig's altitude and stands for the
 *  height of the tracking floor above the virtual floor the feet are on. */
enum class HeightMode {
    Tracked,   ///< the tracking floor is the virtual floor; no offset
    Seated,    ///< at the first valid head pose (and on recalibrateHeight()) the eye is put
               ///< seatedEyeHeightM above the virtual floor
    Standing,  ///< the same with standingEyeHeightM
};

struct Settings {
    // Gamepad and keyboard.
    double walkSpeedMps = 2.0;      ///< horizontal speed at full left-stick tilt or WASD
    double verticalSpeedMps = 1.5;  ///< altitude speed at full right-stick y or UP/DOWN keys
    double boostFactor = 4.0;       ///< speed factor at full right trigger (or LEFT_SHIFT), >= 1;
                                    ///< linear in the trigger between 1 and this
    double stickDeadzone = 0.0;     ///< stick tilt below this counts as zero; above it speed rises
                                    ///< linearly from zero to full at full tilt; 0..0.9

    // Turning (gamepad right stick x and LEFT/RIGHT keys; teleport and dash: pad x).
    TurnMode turnMode = TurnMode::Smooth;
    double turnRateDegPerS = 60.0;   ///< smooth turning at full input
    double snapAngleDeg = 30.0;      ///< one snap turn (30 or 45 are usual); (0, 180]
    double snapPressInput = 0.75;    ///< |turn input| at which a snap fires
    double snapReleaseInput = 0.25;  ///< |turn input| below which the next snap is armed

    // Controllers.
    int rayHand = hmd::kRightHand;     ///< the hand whose controller casts the ray
    double flySpeedMps = 4.0;          ///< flying speed at full trigger pull, linear in the pull
    double flyPadSpeedMps = 2.0;       ///< flying speed at the pad's rim, linear in its radius
    double triggerPressLevel = 0.5;    ///< trigger pull that counts as a press (rising edge)
    double triggerReleaseLevel = 0.3;  ///< pull below which the trigger counts as released

    // Teleport and dash targets.
    double targetDistanceM = 4.0;        ///< initial distance of the cross along the ray
    double minTargetDistanceM = 0.5;     ///< the pad cannot pull the cross closer
    double maxTargetDistanceM = 50.0;    ///< nor push it further
    double targetDistanceRateMps = 4.0;  ///< change of the distance at full pad y (+y: further)
    double dashSpeedMps = 20.0;          ///< constant dash speed, instantaneous start and stop
    Box3d bounds;  ///< world box the feet may never leave by teleport or dash; empty: no limit
    bool snapToSurface = false;  ///< put the cross where the ray hits the surface (needs a pick)

    // Comfort.
    bool vignetteEnabled = true;
    double vignetteStartMps = 0.5;  ///< below this speed (tracking m/s) no vignette
    double vignetteFullMps = 4.0;   ///< at or above this speed full vignette
    double vignetteStartDegPerS = 10.0;
    double vignetteFullDegPerS = 90.0;
    HeightMode heightMode = HeightMode::Tracked;
    double seatedEyeHeightM = 1.2;
    double standingEyeHeightM = 1.7;

    /** Longest time one frame may integrate; a longer gap between display times (a stall, a
     *  headset taken off) moves as if it lasted this long. */
    double maxStepS = 0.25;
};

/** Ok, or BadInput naming the first setting out of range: `file: locomotion.<name>: what`. */
Status validateSettings(const Settings& s, const std::string& file);

/** Where a teleport or dash would put the feet, for the renderer's cross. */
struct TargetMarker {
    Ray rayWorld;            ///< from the controller, unit direction
    glm::dvec3 feetWorld;    ///< the cross, inside Settings::bounds
    bool onSurface = false;  ///< the surface pick placed it
    bool clamped = false;    ///< the bounds moved it
};

/** Holds the settings, the active technique and the state between frames. Not thread-safe. */
class Locomotion {
  public:
    explicit Locomotion(Settings settings = {}, Technique technique = Technique::RealWalking);

    /** Switches at once; a dash under way and any held motion stop. A trigger held across the
     * switch does not count as a press. */
    void setTechnique(Technique technique);
    Technique technique() const { return mTechnique; }

    /** The settings must pass validateSettings. A change of heightMode recalibrates at the next
     *  valid head pose; the target distance is clamped to the new limits. */
    void setSettings(const Settings& settings);
    const Settings& settings() const { return mSettings; }

    /** The pick used when settings().snapToSurface; not owned, must outlive its use; nullptr:
     *  none (targets stay at their distance along the ray). */
    void setSurfacePick(SurfacePick* pick) { mPick = pick; }

    /** Steps the rig to in.displayTimeNs. Inputs hold from one frame to the next: first the
     *  motion the previous frame commanded runs for the step (the time since the previous
     *  update; zero at the first and for a display time not after the previous one; capped at
     *  maxStepS), then this frame's input takes effect: discrete actions (teleport, snap turn,
     *  dash start) at once, velocities from now on. With zero input the rig is not touched. */
    void update(const hmd::FrameInput& in, Rig& rig);

    /** Comfort vignette strength 0..1 for the frame just updated, from the commanded speed and
     *  turn rate (tracking units); 0 when disabled or still. */
    double vignette() const { return mVignette; }
    /** The teleport or dash target of the frame just updated; nullopt for other techniques, with
     *  no tracked ray controller, or during a dash. */
    const std::optional<TargetMarker>& target() const { return mTarget; }
    bool dashing() const { return mDash.has_value(); }
    /** Height of the tracking floor above the virtual floor, tracking metres. */
    double heightOffsetM() const { return mHeightOffsetM; }
    /** Recalibrates the eye height at the next valid head pose (Seated and Standing modes). */
    void recalibrateHeight() { mHeightCalibrated = false; }
    /** The current distance of the target along the ray, tracking metres. */
    double targetDistanceM() const { return mTargetDistanceM; }

  private:
    struct DashState {
        TimeNs startNs = 0;
        glm::dvec3 fromWorld{0.0};
        glm::dvec3 toWorld{0.0};
        double lengthM = 0.0;   ///< world metres
        double speedMps = 0.0;  ///< world metres per second
    };

    double advanceTime(TimeNs t);
    void calibrateHeight(const hmd::FrameInput& in, Rig& rig);
    void updateGamepad(const hmd::FrameInput& in, Rig& rig);
    void updateFlying(const hmd::FrameInput& in, const Rig& rig);
    void updateTarget(const hmd::FrameInput& in, Rig& rig, bool pressed);
    void advanceDash(TimeNs t, Rig& rig);
    /** Holds a velocity (tracking metres per second, tracking axes) until the next frame. */
    void command(const glm::dvec3& velocityTracking, const Rig& rig);
    /** Turn input u (+1: full left, counter-clockwise): a held turn rate in smooth mode, a
     *  snap at once in snap mode. */
    void turn(double u, Rig& rig);
    void turnAboutHead(double deltaDeg, Rig& rig) const;
    glm::dvec3 feetWorld(const Rig& rig) const;

    Settings mSettings;
    Technique mTechnique;
    SurfacePick* mPick = nullptr;

    std::optional<TimeNs> mLastTimeNs;
    Pose mHead;  ///< last valid head pose, tracking space
    bool mTriggerDown = false;
    bool mSnapArmed = true;
    double mTargetDistanceM;
    double mHeightOffsetM = 0.0;
    bool mHeightCalibrated = false;
    std::optional<DashState> mDash;
    std::optional<TargetMarker> mTarget;
    double mVignette = 0.0;
    // What this frame's input commands, held until the next frame's display time.
    glm::dvec3 mVelocity{0.0};      ///< world axes, tracking metres per second (times rig scale)
    double mTurnDegPerS = 0.0;      ///< smooth turning, counter-clockwise positive
    double mDistanceRateMps = 0.0;  ///< change of the target distance
    double mSpeedMps = 0.0;         ///< commanded speed, tracking m/s (for the vignette)
};

}  // namespace pcvr::locomotion
