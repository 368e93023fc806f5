#pragma once
// A headset emulated at a desk: a window shows one view over the whole window (the mono mirror,
// by default) or both eyes side by side (the stereo mirror), the mouse looks and aims, the
// keyboard and any gamepad GLFW knows drive the emulated controllers, so every locomotion
// technique and tool can be used without a headset.
//
// Controls (the active hand is the right one, the left one while LEFT_CONTROL is held):
//   right mouse drag        look around (head yaw and pitch)
//   cursor                  aims the active hand's ray through the pixel under it
//   left mouse / SPACE      active hand's trigger      middle mouse / E   active hand's grip
//   Q                       the other hand's grip      TAB                menu
//   I J K L                 touchpad up/left/down/right (touched)   O    touchpad click
//   mouse wheel             touchpad up/down for a frame (teleport distance)
//   1 / 2                   a / b                      [ / ]              hands closer / apart
//   R                       active hand's trigger touched (shows the tool's ray, picks nothing)
//   F1                      stereo mirror: both eyes / left eye only    ESCAPE  ends the session
//   gamepad RB / LB         active trigger / grip      gamepad d-pad      touchpad
// Every key held is also passed on as DesktopInput (WASD, arrows and LEFT_SHIFT are what the
// gamepad/keyboard locomotion reads), with the gamepad's sticks, triggers and buttons.

#include "hmd/Profiles.h"
#include "hmd/detail/WindowMirror.h"

#include <array>
#include <memory>
#include <optional>

struct GLFWwindow;

namespace pcvr::hmd {

/** What the desk's devices say at one moment. */
struct DeskState {
    TimeNs timeNs = 0;                   ///< when polled, monotonic
    std::vector<std::string> keysDown;   ///< GLFW key names held: "W", "LEFT_SHIFT", "F1"...
    glm::dvec2 cursorPx{0.0};            ///< cursor in window pixels, origin top left
    glm::ivec2 windowPx{1280, 720};      ///< window size in the same pixels
    std::array<bool, 3> mouseButtons{};  ///< left, right, middle
    double scrollY = 0.0;                ///< wheel notches since the last poll (+: away)
    bool gamepadPresent = false;
    glm::vec2 gamepadLeftStick{0.0f};  ///< -1..1, +y forward (GLFW's y is flipped here)
    glm::vec2 gamepadRightStick{0.0f};
    float gamepadLeftTrigger = 0.0f;  ///< 0..1
    float gamepadRightTrigger = 0.0f;
    std::vector<std::string> gamepadButtons;  ///< "A", "B", "X", "Y", "LEFT_BUMPER", "DPAD_UP"...
    bool closeRequested = false;              ///< the window was closed
};

/** Where desk input comes from: a GLFW window, or a test's script. */
class DeskInputSource {
  public:
    virtual ~DeskInputSource() = default;
    /** The state now; called once per frame. */
    virtual DeskState poll() = 0;
};

/** Polls a GLFW window (keyboard, mouse, the first gamepad). Takes the window's user pointer and
 *  scroll callback; the window must outlive the source. */
std::unique_ptr<DeskInputSource> glfwInputSource(GLFWwindow* window);

/** The trigger's value while R is held: touched, below every press level (the tools show their
 *  ray while a trigger reads above 0). */
inline constexpr float kTouchedTrigger = 0.1f;

/** Tunables of the emulation. */
struct DeskSettings {
    double eyeHeightM = 1.7;     ///< the head's height in tracking space
    double lookDegPerPx = 0.2;   ///< mouse-look sensitivity
    double handSpreadM = 0.0;    ///< initial distance between the hands (0: both at the
                                 ///< eyes' centre, so a ray goes exactly through the cursor)
    double spreadRateMps = 0.5;  ///< [ and ] change the spread at this rate
};

/** Desk input to headset input: pure logic, no window, time from the states.
 *
 *  The hands sit at the eyes' centre while they are together (so the active hand's ray goes
 *  exactly through the cursor's pixel, at every depth); [ and ] spread them apart for two-handed
 *  gestures, each hand then half the spread to its side and a quarter of it below and half of it
 *  ahead of the eyes, so a tape between them is seen, not edge-on. */
class DeskEmulator {
  public:
    /** eyes as the window shows them: a second eye of no size is a mono view (the first eye
     *  over the whole window). */
    explicit DeskEmulator(std::array<EyeInfo, 2> eyes, DeskSettings settings = {});
    /** The frame input for one desk state (displayTimeNs = state.timeNs; frameIndex counts). */
    FrameInput step(const DeskState& state);
    /** True after F1 switched a stereo mirror to one eye; the window then shows the left eye
     *  alone. */
    bool singleEye() const { return mSingleEye; }
    /** Eyes the window shows: 1 (mono, or F1) or 2. */
    int shownEyes() const;
    double yawDeg() const { return mYawDeg; }
    double pitchDeg() const { return mPitchDeg; }

  private:
    /** The tracking-space direction through a window pixel, or nullopt off the shown eyes. */
    std::optional<glm::dvec3> rayThrough(const DeskState& s, const glm::dquat& head) const;

    std::array<EyeInfo, 2> mEyes;
    DeskSettings mSettings;
    std::int64_t mFrame = 0;
    bool mHaveLast = false;
    DeskState mLast;
    double mYawDeg = 0.0;
    double mPitchDeg = 0.0;
    double mSpreadM = 0.0;
    bool mSingleEye = false;
    std::array<glm::dquat, 2> mAim{glm::dquat(1, 0, 0, 0), glm::dquat(1, 0, 0, 0)};
};

/** What the desk window shows. */
enum class DeskMirror {
    /** One view from the eyes' centre over the whole window (eye 0; eye 1 has no size, so the
     *  renderer skips it): the desk's view. */
    Mono,
    /** Both eyes side by side, letterboxed (F1: the left alone): what the headset would see. */
    Stereo,
};

/** Options of a desk headset. */
struct DesktopOptions {
    /** Stereo: render size per eye relative to the profile's; mono: the view is the window's
     *  size times twice this (0.1..2). */
    double eyeScale = 0.5;
    std::int64_t frameLimit = 0;  ///< > 0: the session ends after that many frames
    DeskMirror mirror = DeskMirror::Mono;
    DeskSettings settings;
};

/** The mono mirror's eye for a window of windowPx pixels: at the centre of the profile's eyes,
 *  looking ahead, centred, as tall a field of view as the profile's eyes (the mean of their up
 *  and down tangents) and the window's aspect, windowPx times scale pixels (at least 16 each way).
 */
EyeInfo monoEye(const std::array<EyeInfo, 2>& profileEyes, glm::ivec2 windowPx, double scale);

/** The desk headset. It draws into a window whose GL context the renderer shares: the window
 *  and its context belong to the caller, must be current whenever submit() runs and when this
 *  object is destroyed, and must outlive it. */
class DesktopHmd final : public Hmd {
  public:
    /** The profile gives the eyes (field of view, IPD; sizes scaled by options.eyeScale); a
     *  mono mirror has eye 0 monoEye() for the window's framebuffer size now (a window resized
     *  later letterboxes it) and eye 1 of no size. input null: the window's own GLFW input.
     *  window must not be null. */
    static Result<std::unique_ptr<DesktopHmd>> create(GLFWwindow* window, const HmdProfile& profile,
                                                      std::unique_ptr<DeskInputSource> input,
                                                      const DesktopOptions& options = {});
    ~DesktopHmd() override;

    std::string name() const override { return "desktop"; }
    const EyeInfo& eye(Eye e) const override { return mEyes[static_cast<int>(e)]; }
    double refreshHz() const override { return mRefreshHz; }
    /** Polls input; false when the window was closed, ESCAPE pressed or the frame limit hit.
     *  Display times are the poll times, made strictly increasing. */
    bool waitFrame(FrameInput& out) override;
    /** Blits the mono view, or both eyes side by side (or the left eye alone), into the window,
     *  letterboxed, and swaps its buffers. A texture name of 0 leaves its slot black. */
    Status submit(unsigned leftTexture, unsigned rightTexture) override;
    /** Frames submitted so far. */
    std::int64_t framesShown() const { return mShown; }
    /** GL name of an RGBA8 texture holding what the window shows since the last submit() (its
     *  framebuffer size, rows bottom to top); 0 before the first. Owned by this object. */
    unsigned mirrorTexture() const override { return mMirror.texture(); }

  private:
    DesktopHmd(GLFWwindow* window, std::array<EyeInfo, 2> eyes,
               std::unique_ptr<DeskInputSource> input, const DesktopOptions& options,
               double refreshHz);

    GLFWwindow* mWindow;
    std::array<EyeInfo, 2> mEyes;
    std::unique_ptr<DeskInputSource> mInput;
    DeskEmulator mEmulator;
    std::int64_t mFrameLimit;
    double mRefreshHz;
    std::int64_t mFrames = 0;
    std::int64_t mShown = 0;
    TimeNs mLastNs = 0;
    detail::WindowMirror mMirror;
};

}  // namespace pcvr::hmd
