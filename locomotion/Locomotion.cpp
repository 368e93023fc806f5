#include "locomotion/Locomotion.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <utility>

namespace pcvr::locomotion {
namespace {

constexpr std::array<std::pair<Technique, std::string_view>, 5> kNames{{
    {Technique::Gamepad, "gamepad"},
    {Technique::RealWalking, "walking"},
    {Technique::JoystickFlying, "flying"},
    {Technique::PointTeleport, "teleport"},
    {Technique::Dash, "dash"},
}};

constexpr glm::dvec3 kUp{0.0, 1.0, 0.0};  // tracking space

bool keyDown(const hmd::DesktopInput& d, std::string_view key) {
    return std::find(d.keysDown.begin(), d.keysDown.end(), key) != d.keysDown.end();
}

/** A stick or pad with its length clamped to 1 and a radial dead zone: zero up to deadzone,
 *  then rising linearly to full at full tilt. Non-finite input counts as centred. */
glm::dvec2 shapeStick(glm::vec2 raw, double deadzone) {
    glm::dvec2 s(raw);
    if (!std::isfinite(s.x) || !std::isfinite(s.y)) return glm::dvec2(0.0);
    const double m = glm::length(s);
    if (m <= deadzone || m == 0.0) return glm::dvec2(0.0);
    const double shaped = std::min(1.0, (m - deadzone) / (1.0 - deadzone));
    // Without a dead zone, a stick inside the unit circle passes through unchanged (no rounding
    // from dividing and multiplying by its length), so speed stays exactly linear in tilt.
    if (deadzone == 0.0 && m <= 1.0) return s;
    return s * (shaped / m);
}

double unitClamp(double v) {
    return std::isfinite(v) ? std::clamp(v, -1.0, 1.0) : 0.0;
}

double ramp(double x, double start, double full) {
    return std::clamp((x - start) / (full - start), 0.0, 1.0);
}

double normalizeDeg(double deg) {
    double d = std::fmod(deg, 360.0);
    if (d < 0.0) d += 360.0;
    return d >= 360.0 ? 0.0 : d;
}

/** The horizontal gaze direction in tracking space (unit, y = 0). Looking straight up or down,
 *  the top of the head points where the face would look when levelled. */
glm::dvec3 horizontalGaze(const Pose& head) {
    glm::dvec3 f = head.forward();
    f.y = 0.0;
    if (glm::dot(f, f) < 1e-12) {
        glm::dvec3 up = head.orientation * kUp;
        up.y = 0.0;
        f = head.forward().y < 0.0 ? up : -up;
        if (glm::dot(f, f) < 1e-12) return glm::dvec3(0.0, 0.0, -1.0);
    }
    return glm::normalize(f);
}

Status positive(double v, const std::string& file, const char* name) {
    if (!std::isfinite(v) || v <= 0.0)
        return badInput(file, std::string("locomotion.") + name, "must be a positive number");
    return Ok{};
}

Status nonNegative(double v, const std::string& file, const char* name) {
    if (!std::isfinite(v) || v < 0.0)
        return badInput(file, std::string("locomotion.") + name, "must be a number >= 0");
    return Ok{};
}

}  // namespace

std::string_view techniqueName(Technique t) {
    for (const auto& [tech, name] : kNames)
        if (tech == t) return name;
    return "unknown";
}

std::optional<Technique> techniqueFromName(std::string_view name) {
    for (const auto& [tech, n] : kNames)
        if (n == name) return tech;
    return std::nullopt;
}

std::vector<Technique> allTechniques() {
    std::vector<Technique> all;
    for (const auto& entry : kNames) all.push_back(entry.first);
    return all;
}

Status validateSettings(const Settings& s, const std::string& file) {
    const auto bad = [&file](const char* name, const char* what) {
        return badInput(file, std::string("locomotion.") + name, what);
    };
    PCVR_TRY(nonNegative(s.walkSpeedMps, file, "walk_speed_mps"));
    PCVR_TRY(nonNegative(s.verticalSpeedMps, file, "vertical_speed_mps"));
    if (!std::isfinite(s.boostFactor) || s.boostFactor < 1.0)
        return bad("boost_factor", "must be a number >= 1");
    if (!std::isfinite(s.stickDeadzone) || s.stickDeadzone < 0.0 || s.stickDeadzone > 0.9)
        return bad("stick_deadzone", "must be within 0..0.9");
    PCVR_TRY(nonNegative(s.turnRateDegPerS, file, "turn_rate_deg_per_s"));
    if (!std::isfinite(s.snapAngleDeg) || s.snapAngleDeg <= 0.0 || s.snapAngleDeg > 180.0)
        return bad("snap_angle_deg", "must be within (0, 180]");
    if (!std::isfinite(s.snapPressInput) || !std::isfinite(s.snapReleaseInput) ||
        s.snapReleaseInput < 0.0 || s.snapReleaseInput >= s.snapPressInput ||
        s.snapPressInput > 1.0)
        return bad("snap_press_input", "needs 0 <= snap_release_input < snap_press_input <= 1");
    if (s.rayHand != hmd::kLeftHand && s.rayHand != hmd::kRightHand)
        return bad("ray_hand", "must be left or right");
    PCVR_TRY(nonNegative(s.flySpeedMps, file, "fly_speed_mps"));
    PCVR_TRY(nonNegative(s.flyPadSpeedMps, file, "fly_pad_speed_mps"));
    if (!std::isfinite(s.triggerPressLevel) || !std::isfinite(s.triggerReleaseLevel) ||
        s.triggerReleaseLevel < 0.0 || s.triggerReleaseLevel >= s.triggerPressLevel ||
        s.triggerPressLevel > 1.0)
        return bad("trigger_press_level",
                   "needs 0 <= trigger_release_level < trigger_press_level <= 1");
    PCVR_TRY(positive(s.minTargetDistanceM, file, "min_target_distance_m"));
    PCVR_TRY(positive(s.maxTargetDistanceM, file, "max_target_distance_m"));
    if (s.maxTargetDistanceM < s.minTargetDistanceM)
        return bad("max_target_distance_m", "must not be below min_target_distance_m");
    if (!std::isfinite(s.targetDistanceM) || s.targetDistanceM < s.minTargetDistanceM ||
        s.targetDistanceM > s.maxTargetDistanceM)
        return bad("target_distance_m", "must be within the min and max target distances");
    PCVR_TRY(nonNegative(s.targetDistanceRateMps, file, "target_distance_rate_mps"));
    PCVR_TRY(positive(s.dashSpeedMps, file, "dash_speed_mps"));
    if (!s.bounds.empty()) {
        for (int a = 0; a < 3; ++a)
            if (!std::isfinite(s.bounds.min[a]) || !std::isfinite(s.bounds.max[a]))
                return bad("bounds", "must be finite");
    }
    PCVR_TRY(nonNegative(s.vignetteStartMps, file, "vignette_start_mps"));
    if (!std::isfinite(s.vignetteFullMps) || s.vignetteFullMps <= s.vignetteStartMps)
        return bad("vignette_full_mps", "must be above vignette_start_mps");
    PCVR_TRY(nonNegative(s.vignetteStartDegPerS, file, "vignette_start_deg_per_s"));
    if (!std::isfinite(s.vignetteFullDegPerS) || s.vignetteFullDegPerS <= s.vignetteStartDegPerS)
        return bad("vignette_full_deg_per_s", "must be above vignette_start_deg_per_s");
    PCVR_TRY(positive(s.seatedEyeHeightM, file, "seated_eye_height_m"));
    PCVR_TRY(positive(s.standingEyeHeightM, file, "standing_eye_height_m"));
    PCVR_TRY(positive(s.maxStepS, file, "max_step_s"));
    return Ok{};
}

Locomotion::Locomotion(Settings settings, Technique technique)
    : mSettings(std::move(settings)),
      mTechnique(technique),
      mTargetDistanceM(mSettings.targetDistanceM) {
    assert(validateSettings(mSettings, "settings").ok());
}

void Locomotion::setTechnique(Technique technique) {
    mDash.reset();
    mTarget.reset();
    mVelocity = glm::dvec3(0.0);
    mTurnDegPerS = 0.0;
    mDistanceRateMps = 0.0;
    mTechnique = technique;
}

void Locomotion::setSettings(const Settings& settings) {
    assert(validateSettings(settings, "settings").ok());
    if (settings.heightMode != mSettings.heightMode ||
        settings.seatedEyeHeightM != mSettings.seatedEyeHeightM ||
        settings.standingEyeHeightM != mSettings.standingEyeHeightM)
        mHeightCalibrated = false;
    // A trigger already held on the newly chosen hand must not count as a press.
    if (settings.rayHand != mSettings.rayHand) mTriggerDown = true;
    mSettings = settings;
    mTargetDistanceM =
        std::clamp(mTargetDistanceM, mSettings.minTargetDistanceM, mSettings.maxTargetDistanceM);
}

double Locomotion::advanceTime(TimeNs t) {
    if (!mLastTimeNs) {
        mLastTimeNs = t;
        return 0.0;
    }
    // A display time that repeats or goes back moves nothing; the latest time stays the
    // reference, so that the span is never counted twice.
    if (t <= *mLastTimeNs) return 0.0;
    const double dt = static_cast<double>(t - *mLastTimeNs) * 1e-9;
    mLastTimeNs = t;
    return std::min(dt, mSettings.maxStepS);
}

void Locomotion::update(const hmd::FrameInput& in, Rig& rig) {
    // Inputs are held from one display time to the next (as a trace's buttons are), so the
    // motion commanded at the previous frame is integrated over the step first; what this
    // frame's input commands starts now. A trigger pulled from t0 to t1 thus moves exactly for
    // t1 - t0, whatever the frame times in between.
    const double dt = advanceTime(in.displayTimeNs);
    if (dt > 0.0) {
        if (mVelocity != glm::dvec3(0.0)) rig.positionWorld += mVelocity * (rig.scale * dt);
        if (mTurnDegPerS != 0.0) turnAboutHead(mTurnDegPerS * dt, rig);
        if (mDistanceRateMps != 0.0)
            mTargetDistanceM =
                std::clamp(mTargetDistanceM + mDistanceRateMps * dt, mSettings.minTargetDistanceM,
                           mSettings.maxTargetDistanceM);
    }
    if (in.head.valid) mHead = in.head.pose;
    calibrateHeight(in, rig);
    mVelocity = glm::dvec3(0.0);
    mTurnDegPerS = 0.0;
    mDistanceRateMps = 0.0;
    mSpeedMps = 0.0;
    mTarget.reset();

    // The trigger's press is tracked in every technique, so that switching technique with the
    // trigger held never reads as a fresh press.
    const double trigger = in.buttons[mSettings.rayHand].trigger;
    const bool wasDown = mTriggerDown;
    if (mTriggerDown && !(trigger >= mSettings.triggerReleaseLevel)) mTriggerDown = false;
    if (!mTriggerDown && trigger >= mSettings.triggerPressLevel) mTriggerDown = true;
    const bool pressed = mTriggerDown && !wasDown;

    if (mDash) {
        advanceDash(in.displayTimeNs, rig);
    } else {
        switch (mTechnique) {
            case Technique::Gamepad:
                updateGamepad(in, rig);
                break;
            case Technique::RealWalking:
                break;
            case Technique::JoystickFlying:
                updateFlying(in, rig);
                break;
            case Technique::PointTeleport:
            case Technique::Dash:
                updateTarget(in, rig, pressed);
                break;
        }
    }

    mVignette = 0.0;
    if (mSettings.vignetteEnabled)
        mVignette = std::max(ramp(mSpeedMps, mSettings.vignetteStartMps, mSettings.vignetteFullMps),
                             ramp(std::abs(mTurnDegPerS), mSettings.vignetteStartDegPerS,
                                  mSettings.vignetteFullDegPerS));
}

void Locomotion::calibrateHeight(const hmd::FrameInput& in, Rig& rig) {
    double offset = 0.0;
    if (mSettings.heightMode == HeightMode::Tracked) {
        mHeightCalibrated = true;
    } else {
        if (mHeightCalibrated || !in.head.valid) return;
        const double eye = mSettings.heightMode == HeightMode::Seated
                               ? mSettings.seatedEyeHeightM
                               : mSettings.standingEyeHeightM;
        offset = eye - in.head.pose.position.y;
        mHeightCalibrated = true;
    }
    if (offset == mHeightOffsetM) return;
    // Tracking +Y is world +Z at every heading, so the offset is a pure change of altitude.
    const double rise = (offset - mHeightOffsetM) * rig.scale;
    rig.positionWorld.z += rise;
    if (mDash) {  // a dash under way keeps gliding to the same place above the floor
        mDash->fromWorld.z += rise;
        mDash->toWorld.z += rise;
    }
    mHeightOffsetM = offset;
}

void Locomotion::command(const glm::dvec3& velocityTracking, const Rig& rig) {
    if (velocityTracking == glm::dvec3(0.0)) return;
    mSpeedMps = glm::length(velocityTracking);
    mVelocity = rig.worldFromTracking().orientation * velocityTracking;
}

void Locomotion::updateGamepad(const hmd::FrameInput& in, Rig& rig) {
    const hmd::DesktopInput& d = in.desktop;
    const double dz = mSettings.stickDeadzone;
    glm::dvec2 move = shapeStick(d.leftStick, dz);
    glm::dvec2 keys(0.0);
    if (keyDown(d, "W")) keys.y += 1.0;
    if (keyDown(d, "S")) keys.y -= 1.0;
    if (keyDown(d, "D")) keys.x += 1.0;
    if (keyDown(d, "A")) keys.x -= 1.0;
    if (keys != glm::dvec2(0.0)) {
        move += glm::normalize(keys);
        const double m = glm::length(move);
        if (m > 1.0) move /= m;
    }
    const glm::dvec2 right = shapeStick(d.rightStick, dz);
    const double vertical =
        unitClamp(right.y + (keyDown(d, "UP") ? 1.0 : 0.0) - (keyDown(d, "DOWN") ? 1.0 : 0.0));
    const double turnInput =
        unitClamp(-right.x + (keyDown(d, "LEFT") ? 1.0 : 0.0) - (keyDown(d, "RIGHT") ? 1.0 : 0.0));

    // Turn first, so that the motion commanded below already follows the new heading.
    turn(turnInput, rig);
    if (move == glm::dvec2(0.0) && vertical == 0.0) return;
    double boost =
        std::isfinite(d.rightTrigger) ? std::clamp(double(d.rightTrigger), 0.0, 1.0) : 0.0;
    if (keyDown(d, "LEFT_SHIFT")) boost = 1.0;
    const double factor = 1.0 + (mSettings.boostFactor - 1.0) * boost;
    const glm::dvec3 forward = horizontalGaze(mHead);
    const glm::dvec3 side(-forward.z, 0.0, forward.x);  // forward x up: the viewer's right
    command((forward * move.y + side * move.x) * (mSettings.walkSpeedMps * factor) +
                kUp * (vertical * mSettings.verticalSpeedMps * factor),
            rig);
}

void Locomotion::updateFlying(const hmd::FrameInput& in, const Rig& rig) {
    const hmd::TrackedPose& c = in.controllers[mSettings.rayHand];
    if (!c.valid) return;
    const hmd::ControllerState& b = in.buttons[mSettings.rayHand];
    const glm::dvec3 along = glm::normalize(c.pose.forward());
    glm::dvec3 side = glm::cross(along, kUp);
    // Pointing straight up or down, "sideways" is the controller's own right.
    side = glm::dot(side, side) > 1e-12 ? glm::normalize(side)
                                        : c.pose.orientation * glm::dvec3(1.0, 0.0, 0.0);
    const double pull = std::isfinite(b.trigger) ? std::clamp(double(b.trigger), 0.0, 1.0) : 0.0;
    const glm::dvec2 pad = shapeStick(b.axis, 0.0);
    command(along * (mSettings.flySpeedMps * pull + mSettings.flyPadSpeedMps * pad.y) +
                side * (mSettings.flyPadSpeedMps * pad.x),
            rig);
}

void Locomotion::updateTarget(const hmd::FrameInput& in, Rig& rig, bool pressed) {
    const hmd::TrackedPose& c = in.controllers[mSettings.rayHand];
    if (!c.valid) return;
    // The pad's dominant axis decides: y pushes the cross further or pulls it closer, x turns.
    // A thumb resting off-centre on a touchpad then does not do both at once.
    const glm::dvec2 pad = shapeStick(in.buttons[mSettings.rayHand].axis, 0.0);
    if (std::abs(pad.y) >= std::abs(pad.x)) {
        mDistanceRateMps = mSettings.targetDistanceRateMps * pad.y;
        turn(0.0, rig);
    } else {
        turn(-pad.x, rig);
    }

    TargetMarker m;
    m.rayWorld.origin = rig.worldPoint(c.pose.position);
    m.rayWorld.direction =
        glm::normalize(rig.worldFromTracking().orientation * glm::normalize(c.pose.forward()));
    m.feetWorld = m.rayWorld.origin + m.rayWorld.direction * (mTargetDistanceM * rig.scale);
    if (mSettings.snapToSurface && mPick) {
        if (const std::optional<glm::dvec3> hit = mPick->pick(m.rayWorld)) {
            m.feetWorld = *hit;
            m.onSurface = true;
        }
    }
    if (!mSettings.bounds.empty()) {
        const glm::dvec3 inside =
            glm::clamp(m.feetWorld, mSettings.bounds.min, mSettings.bounds.max);
        m.clamped = inside != m.feetWorld;
        m.feetWorld = inside;
    }
    mTarget = m;
    if (!pressed) return;

    const glm::dvec3 delta = m.feetWorld - feetWorld(rig);
    if (mTechnique == Technique::PointTeleport) {
        rig.positionWorld += delta;
        return;
    }
    const double length = glm::length(delta);
    if (length == 0.0) return;
    mDash = DashState{in.displayTimeNs, rig.positionWorld, rig.positionWorld + delta, length,
                      mSettings.dashSpeedMps * rig.scale};
    // Locked from here: no distance change or turn commanded this frame carries into the dash.
    mDistanceRateMps = 0.0;
    mTurnDegPerS = 0.0;
    mSpeedMps = mSettings.dashSpeedMps;
}

void Locomotion::advanceDash(TimeNs t, Rig& rig) {
    const DashState& d = *mDash;
    // From the start of the dash each frame, not accumulated, so that arrival is exact and the
    // path does not depend on the frame times.
    const double travelled =
        d.speedMps * static_cast<double>(std::max<TimeNs>(0, t - d.startNs)) * 1e-9;
    if (travelled >= d.lengthM) {
        rig.positionWorld = d.toWorld;
        mDash.reset();
        return;
    }
    rig.positionWorld = d.fromWorld + (d.toWorld - d.fromWorld) * (travelled / d.lengthM);
    mSpeedMps = mSettings.dashSpeedMps;
}

void Locomotion::turn(double u, Rig& rig) {
    if (mSettings.turnMode == TurnMode::Smooth) {
        mTurnDegPerS = u * mSettings.turnRateDegPerS;
        return;
    }
    if (mSnapArmed && std::abs(u) >= mSettings.snapPressInput) {
        turnAboutHead(u > 0.0 ? mSettings.snapAngleDeg : -mSettings.snapAngleDeg, rig);
        mSnapArmed = false;
    } else if (!mSnapArmed && std::abs(u) < mSettings.snapReleaseInput) {
        mSnapArmed = true;
    }
}

void Locomotion::turnAboutHead(double deltaDeg, Rig& rig) const {
    // About the vertical through the head, so that turning never swings the viewer around the
    // tracking-space origin.
    const glm::dvec3 head = mHead.position * rig.scale;
    const glm::dvec3 before = rig.worldFromTracking().orientation * head;
    rig.headingDeg = normalizeDeg(rig.headingDeg + deltaDeg);
    const glm::dvec3 after = rig.worldFromTracking().orientation * head;
    glm::dvec3 shift = before - after;
    shift.z = 0.0;  // a turn about the vertical never changes altitude, not even by rounding
    rig.positionWorld += shift;
}

glm::dvec3 Locomotion::feetWorld(const Rig& rig) const {
    return rig.worldPoint(glm::dvec3(mHead.position.x, -mHeightOffsetM, mHead.position.z));
}

}  // namespace pcvr::locomotion
