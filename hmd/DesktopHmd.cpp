#include "hmd/DesktopHmd.h"
#include "hmd/detail/Orientation.h"

#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace pcvr::hmd {
namespace {

/** The keys polled each frame, by the names DesktopInput uses (GLFW's without GLFW_KEY_). */
const std::vector<std::pair<int, const char*>>& keyTable() {
    static const std::vector<std::pair<int, const char*>> table = [] {
        std::vector<std::pair<int, const char*>> t;
        static const char* letters[] = {"A", "B", "C", "D", "E", "F", "G", "H", "I",
                                        "J", "K", "L", "M", "N", "O", "P", "Q", "R",
                                        "S", "T", "U", "V", "W", "X", "Y", "Z"};
        for (int i = 0; i < 26; ++i) t.emplace_back(GLFW_KEY_A + i, letters[i]);
        static const char* digits[] = {"0", "1", "2", "3", "4", "5", "6", "7", "8", "9"};
        for (int i = 0; i < 10; ++i) t.emplace_back(GLFW_KEY_0 + i, digits[i]);
        static const char* fkeys[] = {"F1", "F2", "F3", "F4",  "F5",  "F6",
                                      "F7", "F8", "F9", "F10", "F11", "F12"};
        for (int i = 0; i < 12; ++i) t.emplace_back(GLFW_KEY_F1 + i, fkeys[i]);
        t.insert(t.end(), {{GLFW_KEY_SPACE, "SPACE"},
                           {GLFW_KEY_TAB, "TAB"},
                           {GLFW_KEY_ESCAPE, "ESCAPE"},
                           {GLFW_KEY_ENTER, "ENTER"},
                           {GLFW_KEY_UP, "UP"},
                           {GLFW_KEY_DOWN, "DOWN"},
                           {GLFW_KEY_LEFT, "LEFT"},
                           {GLFW_KEY_RIGHT, "RIGHT"},
                           {GLFW_KEY_PAGE_UP, "PAGE_UP"},
                           {GLFW_KEY_PAGE_DOWN, "PAGE_DOWN"},
                           {GLFW_KEY_HOME, "HOME"},
                           {GLFW_KEY_END, "END"},
                           {GLFW_KEY_LEFT_SHIFT, "LEFT_SHIFT"},
                           {GLFW_KEY_RIGHT_SHIFT, "RIGHT_SHIFT"},
                           {GLFW_KEY_LEFT_CONTROL, "LEFT_CONTROL"},
                           {GLFW_KEY_RIGHT_CONTROL, "RIGHT_CONTROL"},
                           {GLFW_KEY_LEFT_ALT, "LEFT_ALT"},
                           {GLFW_KEY_LEFT_BRACKET, "LEFT_BRACKET"},
                           {GLFW_KEY_RIGHT_BRACKET, "RIGHT_BRACKET"},
                           {GLFW_KEY_MINUS, "MINUS"},
                           {GLFW_KEY_EQUAL, "EQUAL"}});
        return t;
    }();
    return table;
}

const std::vector<std::pair<int, const char*>>& gamepadButtonTable() {
    static const std::vector<std::pair<int, const char*>> table = {
        {GLFW_GAMEPAD_BUTTON_A, "A"},
        {GLFW_GAMEPAD_BUTTON_B, "B"},
        {GLFW_GAMEPAD_BUTTON_X, "X"},
        {GLFW_GAMEPAD_BUTTON_Y, "Y"},
        {GLFW_GAMEPAD_BUTTON_LEFT_BUMPER, "LEFT_BUMPER"},
        {GLFW_GAMEPAD_BUTTON_RIGHT_BUMPER, "RIGHT_BUMPER"},
        {GLFW_GAMEPAD_BUTTON_BACK, "BACK"},
        {GLFW_GAMEPAD_BUTTON_START, "START"},
        {GLFW_GAMEPAD_BUTTON_GUIDE, "GUIDE"},
        {GLFW_GAMEPAD_BUTTON_LEFT_THUMB, "LEFT_THUMB"},
        {GLFW_GAMEPAD_BUTTON_RIGHT_THUMB, "RIGHT_THUMB"},
        {GLFW_GAMEPAD_BUTTON_DPAD_UP, "DPAD_UP"},
        {GLFW_GAMEPAD_BUTTON_DPAD_RIGHT, "DPAD_RIGHT"},
        {GLFW_GAMEPAD_BUTTON_DPAD_DOWN, "DPAD_DOWN"},
        {GLFW_GAMEPAD_BUTTON_DPAD_LEFT, "DPAD_LEFT"}};
    return table;
}

class GlfwInputSource final : public DeskInputSource {
  public:
    explicit GlfwInputSource(GLFWwindow* window) : mWindow(window) {
        glfwSetWindowUserPointer(window, this);
        glfwSetScrollCallback(window, [](GLFWwindow* w, double, double dy) {
            static_cast<GlfwInputSource*>(glfwGetWindowUserPointer(w))->mScroll += dy;
        });
    }
    ~GlfwInputSource() override {
        glfwSetScrollCallback(mWindow, nullptr);
        glfwSetWindowUserPointer(mWindow, nullptr);
    }

    DeskState poll() override {
        glfwPollEvents();
        DeskState s;
        s.timeNs = std::chrono::duration_cast<std::chrono::nanoseconds>(
                       std::chrono::steady_clock::now().time_since_epoch())
                       .count();
        for (const auto& [key, name] : keyTable())
            if (glfwGetKey(mWindow, key) == GLFW_PRESS) s.keysDown.emplace_back(name);
        glfwGetCursorPos(mWindow, &s.cursorPx.x, &s.cursorPx.y);
        glfwGetWindowSize(mWindow, &s.windowPx.x, &s.windowPx.y);
        const int buttons[3] = {GLFW_MOUSE_BUTTON_LEFT, GLFW_MOUSE_BUTTON_RIGHT,
                                GLFW_MOUSE_BUTTON_MIDDLE};
        for (int i = 0; i < 3; ++i)
            s.mouseButtons[i] = glfwGetMouseButton(mWindow, buttons[i]) == GLFW_PRESS;
        s.scrollY = mScroll;
        mScroll = 0.0;
        GLFWgamepadstate pad;
        if (glfwJoystickIsGamepad(GLFW_JOYSTICK_1) && glfwGetGamepadState(GLFW_JOYSTICK_1, &pad)) {
            s.gamepadPresent = true;
            s.gamepadLeftStick = {pad.axes[GLFW_GAMEPAD_AXIS_LEFT_X],
                                  -pad.axes[GLFW_GAMEPAD_AXIS_LEFT_Y]};
            s.gamepadRightStick = {pad.axes[GLFW_GAMEPAD_AXIS_RIGHT_X],
                                   -pad.axes[GLFW_GAMEPAD_AXIS_RIGHT_Y]};
            // GLFW reports triggers -1 (released) .. 1 (pulled).
            s.gamepadLeftTrigger = (pad.axes[GLFW_GAMEPAD_AXIS_LEFT_TRIGGER] + 1.0f) * 0.5f;
            s.gamepadRightTrigger = (pad.axes[GLFW_GAMEPAD_AXIS_RIGHT_TRIGGER] + 1.0f) * 0.5f;
            for (const auto& [button, name] : gamepadButtonTable())
                if (pad.buttons[button] == GLFW_PRESS) s.gamepadButtons.emplace_back(name);
        }
        s.closeRequested = glfwWindowShouldClose(mWindow);
        return s;
    }

  private:
    GLFWwindow* mWindow;
    double mScroll = 0.0;
};

bool has(const std::vector<std::string>& names, const char* name) {
    return std::find(names.begin(), names.end(), name) != names.end();
}

}  // namespace

std::unique_ptr<DeskInputSource> glfwInputSource(GLFWwindow* window) {
    return std::make_unique<GlfwInputSource>(window);
}

DeskEmulator::DeskEmulator(std::array<EyeInfo, 2> eyes, DeskSettings settings)
    : mEyes(std::move(eyes)), mSettings(settings), mSpreadM(settings.handSpreadM) {}

int DeskEmulator::shownEyes() const {
    return mSingleEye || mEyes[1].width <= 0 || mEyes[1].height <= 0 ? 1 : 2;
}

std::optional<glm::dvec3> DeskEmulator::rayThrough(const DeskState& s,
                                                   const glm::dquat& head) const {
    if (s.windowPx.x <= 0 || s.windowPx.y <= 0) return std::nullopt;
    // The same letterboxed rectangles submit() draws the eyes into; cursor y runs downwards.
    const int shown = shownEyes();
    const glm::dvec2 px(s.windowPx);
    const glm::dvec2 cursor{s.cursorPx.x, px.y - s.cursorPx.y};
    for (int eye = 0; eye < shown; ++eye) {
        const glm::dvec4 r =
            detail::eyeRect(eye, shown, px, glm::dvec2(mEyes[eye].width, mEyes[eye].height));
        const double u = (cursor.x - r.x) / r.z;
        const double v = (cursor.y - r.y) / r.w;
        if (u < 0.0 || u > 1.0 || v < 0.0 || v > 1.0) continue;
        const FovTangents& f = mEyes[eye].fov;
        const glm::dvec3 local{f.left + u * (f.right - f.left), f.down + v * (f.up - f.down), -1.0};
        return glm::normalize(head * (mEyes[eye].eyeInHead.orientation * local));
    }
    return std::nullopt;
}

FrameInput DeskEmulator::step(const DeskState& s) {
    const DeskState& last = mHaveLast ? mLast : s;
    const double dtS =
        mHaveLast ? std::max(0.0, static_cast<double>(s.timeNs - last.timeNs) * 1e-9) : 0.0;
    const auto pressedNow = [&](const char* key) {
        return has(s.keysDown, key) && !(mHaveLast && has(last.keysDown, key));
    };

    if (pressedNow("F1") && mEyes[1].width > 0) mSingleEye = !mSingleEye;
    if (s.mouseButtons[1] && mHaveLast && last.mouseButtons[1]) {
        const glm::dvec2 d = s.cursorPx - last.cursorPx;
        mYawDeg -= d.x * mSettings.lookDegPerPx;
        mPitchDeg = std::clamp(mPitchDeg - d.y * mSettings.lookDegPerPx, -89.0, 89.0);
    }
    if (has(s.keysDown, "LEFT_BRACKET")) mSpreadM -= mSettings.spreadRateMps * dtS;
    if (has(s.keysDown, "RIGHT_BRACKET")) mSpreadM += mSettings.spreadRateMps * dtS;
    mSpreadM = std::clamp(mSpreadM, 0.0, 1.5);

    FrameInput in;
    in.frameIndex = mFrame++;
    in.displayTimeNs = s.timeNs;
    const glm::dquat head =
        glm::normalize(glm::angleAxis(glm::radians(mYawDeg), glm::dvec3(0, 1, 0)) *
                       glm::angleAxis(glm::radians(mPitchDeg), glm::dvec3(1, 0, 0)));
    in.head.valid = true;
    in.head.pose = Pose{{0.0, mSettings.eyeHeightM, 0.0}, head};

    const int active = has(s.keysDown, "LEFT_CONTROL") ? kLeftHand : kRightHand;
    const int other = 1 - active;
    // The ray follows the cursor unless the mouse is looking around.
    if (!s.mouseButtons[1])
        if (auto dir = rayThrough(s, head)) mAim[active] = detail::lookAlong(*dir);
    for (int h = 0; h < 2; ++h) {
        // Spread hands go ahead and down as well as apart, so a tape between them is in view.
        const double side = (h == kLeftHand ? -0.5 : 0.5) * mSpreadM;
        in.controllers[h].valid = true;
        in.controllers[h].pose =
            Pose{in.head.pose.transformPoint(glm::dvec3(side, -0.25 * mSpreadM, -0.5 * mSpreadM)),
                 mAim[h]};
    }

    const auto& pad = s.gamepadButtons;
    ControllerState& b = in.buttons[active];
    // R touches the trigger without pulling it (shows the tool's ray; kTouchedTrigger is
    // below every press level).
    b.trigger = (s.mouseButtons[0] || has(s.keysDown, "SPACE") || has(pad, "RIGHT_BUMPER")) ? 1.0f
                : has(s.keysDown, "R") ? kTouchedTrigger
                                       : 0.0f;
    b.grip = s.mouseButtons[2] || has(s.keysDown, "E") || has(pad, "LEFT_BUMPER");
    in.buttons[other].grip = has(s.keysDown, "Q");
    b.menu = has(s.keysDown, "TAB");
    b.a = has(s.keysDown, "1");
    b.b = has(s.keysDown, "2");
    glm::vec2 axis{0.0f};
    if (has(s.keysDown, "I") || has(pad, "DPAD_UP")) axis.y += 1.0f;
    if (has(s.keysDown, "K") || has(pad, "DPAD_DOWN")) axis.y -= 1.0f;
    if (has(s.keysDown, "L") || has(pad, "DPAD_RIGHT")) axis.x += 1.0f;
    if (has(s.keysDown, "J") || has(pad, "DPAD_LEFT")) axis.x -= 1.0f;
    if (s.scrollY != 0.0) axis.y = static_cast<float>(std::clamp(s.scrollY, -1.0, 1.0));
    b.axis = axis;
    b.axisClicked = has(s.keysDown, "O");
    b.axisTouched = axis != glm::vec2(0.0f) || b.axisClicked;

    in.desktop.keysDown = s.keysDown;
    in.desktop.buttonsDown = s.gamepadButtons;
    in.desktop.leftStick = s.gamepadLeftStick;
    in.desktop.rightStick = s.gamepadRightStick;
    in.desktop.leftTrigger = s.gamepadLeftTrigger;
    in.desktop.rightTrigger = s.gamepadRightTrigger;

    mLast = s;
    mHaveLast = true;
    return in;
}

DesktopHmd::DesktopHmd(GLFWwindow* window, std::array<EyeInfo, 2> eyes,
                       std::unique_ptr<DeskInputSource> input, const DesktopOptions& options,
                       double refreshHz)
    : mWindow(window),
      mEyes(eyes),
      mInput(std::move(input)),
      mEmulator(eyes, options.settings),
      mFrameLimit(options.frameLimit),
      mRefreshHz(refreshHz) {}

DesktopHmd::~DesktopHmd() {
    // Without the window's context current the mirror's GL objects cannot be freed; they go
    // with the context.
    if (glfwGetCurrentContext() != mWindow) mMirror.forget();
}

EyeInfo monoEye(const std::array<EyeInfo, 2>& profileEyes, glm::ivec2 windowPx, double scale) {
    EyeInfo e;
    // Centred (a desk view looks where the head looks), as tall as the profile's eyes.
    const double up = 0.5 * (profileEyes[0].fov.up + profileEyes[1].fov.up);
    const double down = 0.5 * (profileEyes[0].fov.down + profileEyes[1].fov.down);
    const double aspect = windowPx.y > 0 ? static_cast<double>(windowPx.x) / windowPx.y : 1.0;
    const double halfUp = 0.5 * (up - down);
    const double half = halfUp * aspect;
    e.fov = FovTangents{-half, half, halfUp, -halfUp};
    e.eyeInHead.position =
        0.5 * (profileEyes[0].eyeInHead.position + profileEyes[1].eyeInHead.position);
    e.width = std::max(16, static_cast<int>(std::lround(windowPx.x * scale)));
    e.height = std::max(16, static_cast<int>(std::lround(windowPx.y * scale)));
    return e;
}

Result<std::unique_ptr<DesktopHmd>> DesktopHmd::create(GLFWwindow* window,
                                                       const HmdProfile& profile,
                                                       std::unique_ptr<DeskInputSource> input,
                                                       const DesktopOptions& options) {
    if (window == nullptr)
        return Error{ErrorKind::MissingRuntime, "", "desktop", "no window to show the eyes in"};
    if (!(options.eyeScale >= 0.1 && options.eyeScale <= 2.0))
        return badInput("", "desktop", "eye scale must be within 0.1..2");
    std::array<EyeInfo, 2> eyes = profile.eyes;
    if (options.mirror == DeskMirror::Mono) {
        glm::ivec2 px(0);
        glfwGetFramebufferSize(window, &px.x, &px.y);
        eyes[0] = monoEye(profile.eyes, glm::max(px, glm::ivec2(1)), 2.0 * options.eyeScale);
        eyes[1] = EyeInfo{eyes[0].fov, eyes[0].eyeInHead, 0, 0, {}};
    } else {
        for (EyeInfo& e : eyes) {
            e.width = std::max(16, static_cast<int>(std::lround(e.width * options.eyeScale)));
            e.height = std::max(16, static_cast<int>(std::lround(e.height * options.eyeScale)));
        }
    }
    double hz = 60.0;
    if (GLFWmonitor* monitor = glfwGetPrimaryMonitor())
        if (const GLFWvidmode* mode = glfwGetVideoMode(monitor); mode && mode->refreshRate > 0)
            hz = mode->refreshRate;
    if (!input) input = glfwInputSource(window);
    return std::unique_ptr<DesktopHmd>(new DesktopHmd(window, eyes, std::move(input), options, hz));
}

bool DesktopHmd::waitFrame(FrameInput& out) {
    if (mFrameLimit > 0 && mFrames >= mFrameLimit) return false;
    DeskState s = mInput->poll();
    if (s.closeRequested ||
        std::find(s.keysDown.begin(), s.keysDown.end(), "ESCAPE") != s.keysDown.end())
        return false;
    // Traces need strictly increasing times, and a coarse clock may repeat.
    if (mFrames > 0 && s.timeNs <= mLastNs) s.timeNs = mLastNs + 1;
    mLastNs = s.timeNs;
    out = mEmulator.step(s);
    ++mFrames;
    return true;
}

Status DesktopHmd::submit(unsigned leftTexture, unsigned rightTexture) {
    if (glfwGetCurrentContext() != mWindow)
        return Error{ErrorKind::Other, "", "desktop", "the window's context is not current"};
    const unsigned textures[2] = {leftTexture, rightTexture};
    if (!mMirror.show(mWindow, textures, mEmulator.shownEyes()))
        return Ok{};  // minimised: nothing to show
    ++mShown;
    return Ok{};
}

}  // namespace pcvr::hmd
