#pragma once
// The only headset seam. SimulatedHmd (trace-driven), DesktopHmd and OpenXrHmd implement it;
// everything above hmd/ runs the same whichever is behind it. Shaped after OpenVR's
// IVRSystem/IVRCompositor.

#include "core/Math.h"
#include "core/Result.h"
#include "core/Rig.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace pcvr::hmd {

enum class Eye : int { Left = 0, Right = 1 };

/** Triangles covering the pixels the lenses never show, in normalised viewport coordinates
 *  (0..1, origin lower left), three vertices per triangle. Empty: every pixel is visible. */
struct HiddenAreaMesh {
    std::vector<glm::vec2> vertices;
};

/** Everything fixed about one eye of a headset. */
struct EyeInfo {
    FovTangents fov;   ///< raw projection: tangents of the half-angles (OpenVR GetProjectionRaw)
    Pose eyeInHead;    ///< head <- eye (OpenVR GetEyeToHeadTransform); metres
    int width = 1080;  ///< recommended render size, pixels
    int height = 1200;
    HiddenAreaMesh hiddenArea;
};

/** A pose in tracking space (metres, seconds) with its validity. */
struct TrackedPose {
    Pose pose;
    bool valid = false;
};

/** Buttons and axes of one hand controller. */
struct ControllerState {
    float trigger = 0.0f;  ///< analog 0..1
    bool grip = false;
    glm::vec2 axis{0.0f};  ///< touchpad or thumbstick, -1..1 each
    bool axisTouched = false;
    bool axisClicked = false;
    bool menu = false;
    bool a = false;
    bool b = false;

    friend bool operator==(const ControllerState&, const ControllerState&) = default;
};

/** Desktop input that locomotion reads besides the controllers (keyboard and gamepad). */
struct DesktopInput {
    std::vector<std::string>
        keysDown;               ///< GLFW key names held this frame: "W", "A", "UP", "LEFT_SHIFT"...
    glm::vec2 leftStick{0.0f};  ///< gamepad sticks, -1..1, +y forward/up
    glm::vec2 rightStick{0.0f};
    float leftTrigger = 0.0f;  ///< gamepad triggers 0..1
    float rightTrigger = 0.0f;
    std::vector<std::string> buttonsDown;  ///< gamepad buttons held: "A", "B", "X", "Y", "START"...

    friend bool operator==(const DesktopInput&, const DesktopInput&) = default;
};

/** Index of a hand in FrameInput arrays. */
enum Hand : int { kLeftHand = 0, kRightHand = 1 };

/** What waitFrame() delivers for one frame. */
struct FrameInput {
    std::int64_t frameIndex = 0;
    TimeNs displayTimeNs = 0;  ///< predicted display time of this frame
    /** Whole refresh periods this frame's display slipped behind the cadence (0: on time); the
     *  compositor showed the previous frame again, reprojected, for each of them. */
    int latePeriods = 0;
    /** The compositor will not show this frame: its refresh shows the previous one reprojected. */
    bool dropped = false;
    /** Refreshes since the session began that showed a reprojected frame instead of a new one
     *  (late periods plus dropped frames, this frame included). */
    std::int64_t reprojectedRefreshes = 0;
    TrackedPose head;                        ///< tracking space <- head
    std::array<TrackedPose, 2> controllers;  ///< tracking space <- controller (ray along -Z)
    std::array<ControllerState, 2> buttons;
    DesktopInput desktop;
};

/** A headset. Not thread-safe: one render thread drives it. */
class Hmd {
  public:
    virtual ~Hmd() = default;
    /** A short name for logs ("sim:vive", "desktop", "openxr"). */
    virtual std::string name() const = 0;
    /** Fixed per-eye properties; valid for the lifetime of the headset. */
    virtual const EyeInfo& eye(Eye eye) const = 0;
    /** The refresh rate the headset runs at (Hz). */
    virtual double refreshHz() const = 0;
    /** Blocks until the next frame may begin (a simulated headset never blocks) and returns its
     * poses and controller state. Returns false once the session has ended (trace exhausted, window
     * closed, runtime asked to exit). */
    virtual bool waitFrame(FrameInput& out) = 0;
    /** Hands both eyes' colour textures (GL texture names) to the headset. A simulated headset
     * keeps nothing; a desktop headset mirrors them in its window. */
    virtual Status submit(unsigned leftTexture, unsigned rightTexture) = 0;
    /** GL name of an RGBA8 texture holding what the headset's window shows since the last
     *  submit() (its framebuffer size, rows bottom to top): screenshots, tests. 0 without a
     *  window or before the first submit. Owned by the headset. */
    virtual unsigned mirrorTexture() const { return 0; }
};

/** The world-space views of both eyes for a head pose in tracking space, placed by the rig. */
std::array<View, 2> eyeViews(const Hmd& hmd, const Rig& rig, const Pose& headInTracking);

}  // namespace pcvr::hmd
