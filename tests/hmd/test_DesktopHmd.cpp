#include "hmd/DesktopHmd.h"
#include "hmd/detail/WindowMirror.h"
#include "tests/support/XServer.h"

#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <thread>

// Last: Xlib's macros (None, True, Status...) must not reach the headers above.
#include <X11/Xlib.h>
#include <X11/keysym.h>

// GLFW's native X11 access, declared here: glfw3native.h with GLFW_EXPOSE_NATIVE_X11 also wants
// the XRandR headers, which the build does not need otherwise.
extern "C" Display* glfwGetX11Display(void);
extern "C" Window glfwGetX11Window(GLFWwindow* window);

namespace pcvr::hmd {
namespace {

HmdProfile vive() {
    auto p = profileByName("vive");
    EXPECT_TRUE(p.ok());
    return *p;
}

DeskState state(TimeNs t) {
    DeskState s;
    s.timeNs = t;
    s.windowPx = {1280, 720};
    return s;
}

/** The window pixel (origin top left) where eye `eye` shows tangent direction (tx, ty), for a
 *  1280x720 window showing both eyes side by side. */
glm::dvec2 pixelOf(const EyeInfo& e, int eye, double tx, double ty) {
    const double slotW = 640.0;
    const double scale = std::min(slotW / e.width, 720.0 / e.height);
    const double w = std::floor(e.width * scale);
    const double h = std::floor(e.height * scale);
    const double x0 = eye * slotW + std::floor((slotW - w) / 2.0);
    const double y0 = std::floor((720.0 - h) / 2.0);
    const double u = (tx - e.fov.left) / (e.fov.right - e.fov.left);
    const double v = (ty - e.fov.down) / (e.fov.up - e.fov.down);
    return {x0 + u * w, 720.0 - (y0 + v * h)};
}

TEST(DeskEmulator, CursorAimsTheRayThroughItsPixel) {
    const HmdProfile p = vive();
    DeskEmulator emu(p.eyes);
    DeskState s = state(0);
    s.cursorPx = pixelOf(p.eyes[0], 0, 0.0, 0.0);
    FrameInput f = emu.step(s);
    EXPECT_TRUE(f.head.valid);
    EXPECT_EQ(f.head.pose.position, glm::dvec3(0, 1.7, 0));
    ASSERT_TRUE(f.controllers[kRightHand].valid);
    EXPECT_NEAR(glm::dot(f.controllers[kRightHand].pose.forward(), glm::dvec3(0, 0, -1)), 1.0,
                1e-9);
    // Up and to the right in the right eye's image.
    s.timeNs = 10;
    s.cursorPx = pixelOf(p.eyes[1], 1, 0.5, 0.25);
    f = emu.step(s);
    EXPECT_NEAR(glm::dot(f.controllers[kRightHand].pose.forward(),
                         glm::normalize(glm::dvec3(0.5, 0.25, -1))),
                1.0, 1e-9);
    // LEFT_CONTROL moves the left hand's aim instead; the right keeps its own.
    const glm::dvec3 rightBefore = f.controllers[kRightHand].pose.forward();
    s.timeNs = 20;
    s.keysDown = {"LEFT_CONTROL"};
    s.cursorPx = pixelOf(p.eyes[0], 0, -0.5, 0.0);
    f = emu.step(s);
    EXPECT_NEAR(
        glm::dot(f.controllers[kLeftHand].pose.forward(), glm::normalize(glm::dvec3(-0.5, 0, -1))),
        1.0, 1e-9);
    EXPECT_NEAR(glm::dot(f.controllers[kRightHand].pose.forward(), rightBefore), 1.0, 1e-12);
}

TEST(DeskEmulator, TheMonoViewAimsThroughTheWholeWindow) {
    // The mono mirror's eye for a 1280 x 720 window: the profile's vertical field of view, the
    // window's aspect, at the eyes' centre.
    const HmdProfile p = vive();
    const EyeInfo mono = monoEye(p.eyes, {1280, 720}, 1.0);
    EXPECT_EQ(mono.width, 1280);
    EXPECT_EQ(mono.height, 720);
    const double tall = 0.5 * (p.eyes[0].fov.up + p.eyes[1].fov.up) -
                        0.5 * (p.eyes[0].fov.down + p.eyes[1].fov.down);
    EXPECT_NEAR(mono.fov.up, 0.5 * tall, 1e-12);
    EXPECT_NEAR(mono.fov.down, -0.5 * tall, 1e-12);
    EXPECT_NEAR((mono.fov.right - mono.fov.left) / (mono.fov.up - mono.fov.down), 1280.0 / 720.0,
                1e-12);
    EXPECT_NEAR(glm::length(mono.eyeInHead.position), 0.0, 1e-12);
    EXPECT_EQ(monoEye(p.eyes, {1280, 720}, 0.5).width, 640);
    DeskEmulator emu({mono, EyeInfo{mono.fov, mono.eyeInHead, 0, 0, {}}});
    EXPECT_EQ(emu.shownEyes(), 1);
    DeskState s = state(0);
    s.cursorPx = {640, 360};
    FrameInput f = emu.step(s);
    EXPECT_NEAR(glm::dot(f.controllers[kRightHand].pose.forward(), glm::dvec3(0, 0, -1)), 1.0,
                1e-9);
    // The top left corner of the window is the view's.
    s.timeNs = 10;
    s.cursorPx = {0, 0};
    s.keysDown = {"F1", "R"};
    f = emu.step(s);
    EXPECT_NEAR(glm::dot(f.controllers[kRightHand].pose.forward(),
                         glm::normalize(glm::dvec3(mono.fov.left, mono.fov.up, -1))),
                1.0, 1e-9);
    EXPECT_EQ(emu.shownEyes(), 1);  // F1 has no second eye to leave out
    // R touches the trigger: below every press level, above 0.
    EXPECT_EQ(f.buttons[kRightHand].trigger, kTouchedTrigger);
    EXPECT_GT(kTouchedTrigger, 0.0f);
    EXPECT_LT(kTouchedTrigger, 0.3f);
}

TEST(DeskEmulator, RightDragLooksAround) {
    DeskEmulator emu(vive().eyes, DeskSettings{1.6, 0.1, 0.0, 0.5});
    DeskState s = state(0);
    s.mouseButtons[1] = true;
    s.cursorPx = {600, 300};
    emu.step(s);
    s.timeNs = 10;
    s.cursorPx = {500, 200};  // 100 px left and up: turn left 10 degrees, look up 10 degrees
    const FrameInput f = emu.step(s);
    EXPECT_DOUBLE_EQ(emu.yawDeg(), 10.0);
    EXPECT_DOUBLE_EQ(emu.pitchDeg(), 10.0);
    const glm::dvec3 fwd = f.head.pose.forward();
    EXPECT_NEAR(fwd.y, std::sin(glm::radians(10.0)), 1e-12);
    EXPECT_LT(fwd.x, 0.0);
    EXPECT_EQ(f.head.pose.position.y, 1.6);
}

TEST(DeskEmulator, KeysAndGamepadDriveTheControllers) {
    DeskEmulator emu(vive().eyes);
    DeskState s = state(0);
    s.keysDown = {"W", "SPACE", "Q", "I", "L", "TAB", "1"};
    s.gamepadPresent = true;
    s.gamepadLeftStick = {0.0f, 1.0f};
    s.gamepadRightTrigger = 0.5f;
    s.gamepadButtons = {"A"};
    FrameInput f = emu.step(s);
    EXPECT_EQ(f.buttons[kRightHand].trigger, 1.0f);
    EXPECT_TRUE(f.buttons[kLeftHand].grip);
    EXPECT_FALSE(f.buttons[kRightHand].grip);
    EXPECT_EQ(f.buttons[kRightHand].axis, glm::vec2(1, 1));
    EXPECT_TRUE(f.buttons[kRightHand].axisTouched);
    EXPECT_TRUE(f.buttons[kRightHand].menu);
    EXPECT_TRUE(f.buttons[kRightHand].a);
    EXPECT_EQ(f.desktop.keysDown, s.keysDown);
    EXPECT_EQ(f.desktop.leftStick, glm::vec2(0, 1));
    EXPECT_EQ(f.desktop.rightTrigger, 0.5f);
    EXPECT_EQ(f.desktop.buttonsDown, std::vector<std::string>{"A"});

    s = state(1'000'000'000);
    s.mouseButtons[0] = true;
    s.mouseButtons[2] = true;
    s.scrollY = -2.0;
    s.gamepadButtons = {"DPAD_LEFT"};
    f = emu.step(s);
    EXPECT_EQ(f.buttons[kRightHand].trigger, 1.0f);
    EXPECT_TRUE(f.buttons[kRightHand].grip);
    EXPECT_EQ(f.buttons[kRightHand].axis, glm::vec2(-1, -1));

    // ] spreads the hands at 0.5 m/s (for a two-handed gesture); F1 switches to one eye.
    s = state(1'000'000'000);
    s.keysDown = {"RIGHT_BRACKET", "F1"};
    emu.step(s);
    s.timeNs = 2'000'000'000;
    f = emu.step(s);
    EXPECT_NEAR(glm::distance(f.controllers[0].pose.position, f.controllers[1].pose.position), 0.5,
                1e-9);
    // Spread hands are ahead of and below the eyes too, so a tape between them is in view.
    const glm::dvec3 inHead =
        f.head.pose.inverse().transformPoint(f.controllers[kRightHand].pose.position);
    EXPECT_NEAR(inHead.x, 0.25, 1e-9);
    EXPECT_NEAR(inHead.y, -0.125, 1e-9);
    EXPECT_NEAR(inHead.z, -0.25, 1e-9);
    EXPECT_TRUE(emu.singleEye());
    s.keysDown = {};
    s.timeNs = 2'100'000'000;
    emu.step(s);
    EXPECT_TRUE(emu.singleEye());  // a held key toggles once
}

/** A scripted desk: the states a test wants, then the window closed. */
class ScriptedDesk final : public DeskInputSource {
  public:
    explicit ScriptedDesk(std::deque<DeskState> states) : mStates(std::move(states)) {}
    DeskState poll() override {
        if (mStates.empty()) {
            DeskState closed;
            closed.closeRequested = true;
            return closed;
        }
        DeskState s = mStates.front();
        mStates.pop_front();
        return s;
    }

  private:
    std::deque<DeskState> mStates;
};

/** GLFW on an X display (tests/support/XServer.h), initialised once for the test binary. */
bool glfwOnX(std::string& why) {
    static const bool ok = [] {
        std::string w;
        if (!test::ensureXDisplay(w)) return false;
        return glfwInit() == GLFW_TRUE;
    }();
    if (!ok) {
        test::ensureXDisplay(why);
        if (why.empty()) why = "GLFW cannot start on the X display";
    }
    return ok;
}

class DesktopWindow : public ::testing::Test {
  protected:
    void SetUp() override {
        std::string why;
        if (!glfwOnX(why)) GTEST_SKIP() << why;
        glfwDefaultWindowHints();
        glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
        glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
        glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
        mWindow = glfwCreateWindow(256, 128, "pcvr test", nullptr, nullptr);
        if (!mWindow) GTEST_SKIP() << "the X display gives no OpenGL 4.5 core window";
        glfwMakeContextCurrent(mWindow);
        glfwSwapInterval(0);
    }
    void TearDown() override {
        if (mWindow) glfwDestroyWindow(mWindow);
    }
    unsigned solidTexture(int w, int h, const float rgba[4]) {
        GLuint t = 0;
        glCreateTextures(GL_TEXTURE_2D, 1, &t);
        glTextureStorage2D(t, 1, GL_RGBA8, w, h);
        glClearTexImage(t, 0, GL_RGBA, GL_FLOAT, rgba);
        return t;
    }
    /** RGB of the window's mirror at (x, y) (rows bottom to top) of the 256 x 128 window. */
    static glm::ivec3 mirrorPixel(const DesktopHmd& hmd, int x, int y) {
        std::vector<unsigned char> img(256 * 128 * 4);
        glGetTextureImage(hmd.mirrorTexture(), 0, GL_RGBA, GL_UNSIGNED_BYTE,
                          static_cast<GLsizei>(img.size()), img.data());
        const unsigned char* p = &img[(static_cast<std::size_t>(y) * 256 + x) * 4];
        return glm::ivec3(p[0], p[1], p[2]);
    }
    GLFWwindow* mWindow = nullptr;
};

TEST_F(DesktopWindow, ShowsBothEyesSideBySideAndEndsWhenClosed) {
    std::deque<DeskState> states;
    for (int i = 0; i < 3; ++i) states.push_back(state(i * 16'000'000));
    states[2].keysDown = {"F1"};
    DesktopOptions options;
    options.mirror = DeskMirror::Stereo;
    auto hmd = DesktopHmd::create(mWindow, vive(), std::make_unique<ScriptedDesk>(states), options);
    ASSERT_TRUE(hmd.ok()) << hmd.error().message();
    EXPECT_EQ((*hmd)->eye(Eye::Left).width, 540);
    const float red[4] = {1, 0, 0, 1};
    const float green[4] = {0, 1, 0, 1};
    const unsigned left = solidTexture(108, 120, red);
    const unsigned right = solidTexture(108, 120, green);

    FrameInput f;
    ASSERT_TRUE((*hmd)->waitFrame(f));
    ASSERT_TRUE((*hmd)->submit(left, right).ok());
    // The frame just shown: left half red, right half green, letterboxed in black.
    const auto pixel = [&](int x, int y) { return mirrorPixel(**hmd, x, y); };
    ASSERT_NE((*hmd)->mirrorTexture(), 0u);
    EXPECT_EQ(pixel(64, 64), glm::ivec3(255, 0, 0));
    EXPECT_EQ(pixel(192, 64), glm::ivec3(0, 255, 0));
    EXPECT_EQ(pixel(2, 64), glm::ivec3(0, 0, 0));  // left of the letterboxed image
    ASSERT_TRUE((*hmd)->waitFrame(f));
    ASSERT_TRUE((*hmd)->submit(left, right).ok());
    ASSERT_TRUE((*hmd)->waitFrame(f));  // F1: one eye, the left, over the whole window
    ASSERT_TRUE((*hmd)->submit(left, right).ok());
    EXPECT_EQ(pixel(128, 64), glm::ivec3(255, 0, 0));
    EXPECT_EQ(pixel(250, 64), glm::ivec3(0, 0, 0));
    EXPECT_EQ(f.frameIndex, 2);
    EXPECT_FALSE((*hmd)->waitFrame(f));  // the scripted window closes
    EXPECT_EQ((*hmd)->framesShown(), 3);
    EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
    GLuint textures[2] = {left, right};
    glDeleteTextures(2, textures);
}

TEST_F(DesktopWindow, TheMonoMirrorShowsOneViewOverTheWholeWindow) {
    std::deque<DeskState> states{state(0)};
    states[0].windowPx = {256, 128};
    auto hmd = DesktopHmd::create(mWindow, vive(), std::make_unique<ScriptedDesk>(states));
    ASSERT_TRUE(hmd.ok()) << hmd.error().message();
    // The window's size (eye scale 0.5 twice over), its aspect; no second eye.
    EXPECT_EQ((*hmd)->eye(Eye::Left).width, 256);
    EXPECT_EQ((*hmd)->eye(Eye::Left).height, 128);
    EXPECT_EQ((*hmd)->eye(Eye::Right).width, 0);
    const float red[4] = {1, 0, 0, 1};
    const float green[4] = {0, 1, 0, 1};
    const unsigned left = solidTexture(256, 128, red);
    const unsigned right = solidTexture(256, 128, green);
    FrameInput f;
    ASSERT_TRUE((*hmd)->waitFrame(f));
    ASSERT_TRUE((*hmd)->submit(left, right).ok());
    for (const glm::ivec2 p : {glm::ivec2(1, 1), glm::ivec2(128, 64), glm::ivec2(254, 126)})
        EXPECT_EQ(mirrorPixel(**hmd, p.x, p.y), glm::ivec3(255, 0, 0)) << p.x << " " << p.y;
    GLuint textures[2] = {left, right};
    glDeleteTextures(2, textures);
}

/** Framebuffers and textures alive among the first GL names (a fresh context hands out small
 *  ones), to see what an object made and freed. */
glm::ivec2 liveGlNames() {
    glm::ivec2 live(0);
    for (GLuint n = 1; n < 256; ++n) {
        live.x += glIsFramebuffer(n) == GL_TRUE;
        live.y += glIsTexture(n) == GL_TRUE;
    }
    return live;
}

TEST_F(DesktopWindow, MirrorFreesWhatItMadeAndOnlyThat) {
    const float red[4] = {1, 0, 0, 1};
    const unsigned eye = solidTexture(32, 32, red);
    const glm::ivec2 before = liveGlNames();
    {
        detail::WindowMirror mirror;
        EXPECT_EQ(mirror.texture(), 0u);
        for (int frame = 0; frame < 3; ++frame) ASSERT_TRUE(mirror.show(mWindow, &eye, 1));
        EXPECT_NE(mirror.texture(), 0u);
        // Two eye framebuffers, the mirror's framebuffer and its texture, however many frames.
        EXPECT_EQ(liveGlNames(), before + glm::ivec2(3, 1));
    }
    EXPECT_EQ(liveGlNames(), before);
    EXPECT_EQ(glIsTexture(eye), GL_TRUE);  // the eye texture is the caller's

    // forget(): the context keeps the objects (freed with it), the mirror frees none.
    unsigned kept = 0;
    {
        detail::WindowMirror mirror;
        ASSERT_TRUE(mirror.show(mWindow, &eye, 1));
        kept = mirror.texture();
        mirror.forget();
        EXPECT_EQ(mirror.texture(), 0u);
    }
    EXPECT_EQ(liveGlNames(), before + glm::ivec2(3, 1));
    EXPECT_EQ(glIsTexture(kept), GL_TRUE);
    EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
    glDeleteTextures(1, &eye);
}

TEST_F(DesktopWindow, GlfwInputEndsTheSessionWhenTheWindowCloses) {
    DesktopOptions options;
    options.frameLimit = 50;
    auto hmd = DesktopHmd::create(mWindow, vive(), nullptr, options);
    ASSERT_TRUE(hmd.ok()) << hmd.error().message();
    EXPECT_GT((*hmd)->refreshHz(), 0.0);
    FrameInput f;
    TimeNs last = 0;
    for (int i = 0; i < 3; ++i) {
        ASSERT_TRUE((*hmd)->waitFrame(f));
        EXPECT_GT(f.displayTimeNs, last);
        last = f.displayTimeNs;
        EXPECT_TRUE(f.head.valid);
        ASSERT_TRUE((*hmd)->submit(0, 0).ok());
    }
    glfwSetWindowShouldClose(mWindow, GLFW_TRUE);
    EXPECT_FALSE((*hmd)->waitFrame(f));
    EXPECT_FALSE(DesktopHmd::create(nullptr, vive(), nullptr).ok());
}

/** Delivers a key press or release to the window as the X server would. */
void sendKey(GLFWwindow* window, KeySym sym, bool press) {
    Display* display = glfwGetX11Display();
    XKeyEvent e{};
    e.type = press ? KeyPress : KeyRelease;
    e.display = display;
    e.window = glfwGetX11Window(window);
    e.root = DefaultRootWindow(display);
    e.time = CurrentTime;
    e.same_screen = True;
    e.keycode = XKeysymToKeycode(display, sym);
    XEvent event{};
    event.xkey = e;
    XSendEvent(display, e.window, True, press ? KeyPressMask : KeyReleaseMask, &event);
    XFlush(display);
}

bool holds(const DeskState& s, const std::string& key) {
    return std::find(s.keysDown.begin(), s.keysDown.end(), key) != s.keysDown.end();
}

/** Polls until pred holds (the X server delivers asynchronously), at most 2 s. */
template <typename Pred>
DeskState pollUntil(DeskInputSource& input, Pred pred) {
    DeskState s;
    for (int i = 0; i < 200; ++i) {
        s = input.poll();
        if (pred(s)) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return s;
}

// The window's keys as the desk backend polls them: held keys by their GLFW names, released
// ones gone, ESCAPE ends the session.
TEST_F(DesktopWindow, GlfwInputPollsTheKeysHeld) {
    {
        auto input = glfwInputSource(mWindow);
        sendKey(mWindow, XK_w, true);
        sendKey(mWindow, XK_space, true);
        DeskState s = pollUntil(
            *input, [](const DeskState& d) { return holds(d, "W") && holds(d, "SPACE"); });
        EXPECT_TRUE(holds(s, "W") && holds(s, "SPACE"));
        EXPECT_FALSE(holds(s, "A"));
        sendKey(mWindow, XK_w, false);
        s = pollUntil(*input, [](const DeskState& d) { return !holds(d, "W"); });
        EXPECT_FALSE(holds(s, "W"));
        EXPECT_TRUE(holds(s, "SPACE"));
        sendKey(mWindow, XK_space, false);
        s = pollUntil(*input, [](const DeskState& d) { return d.keysDown.empty(); });
        EXPECT_TRUE(s.keysDown.empty());
    }
    DesktopOptions options;
    options.frameLimit = 1000;
    auto hmd = DesktopHmd::create(mWindow, vive(), nullptr, options);
    ASSERT_TRUE(hmd.ok()) << hmd.error().message();
    FrameInput f;
    ASSERT_TRUE((*hmd)->waitFrame(f));
    ASSERT_TRUE((*hmd)->submit(0, 0).ok());
    sendKey(mWindow, XK_Escape, true);
    bool ended = false;
    for (int i = 0; i < 200 && !ended; ++i) {
        if (!(*hmd)->waitFrame(f)) {
            ended = true;
            break;
        }
        ASSERT_TRUE((*hmd)->submit(0, 0).ok());
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    EXPECT_TRUE(ended) << "ESCAPE ends the session";
    sendKey(mWindow, XK_Escape, false);
}

}  // namespace
}  // namespace pcvr::hmd
