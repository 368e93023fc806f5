// OpenXrHmd against a runtime: the strict test runtime of tests/hmd/xr_runtime, which the Khronos
// loader loads through XR_RUNTIME_JSON as it would Monado (20 Hz frames, 320x240 views, the EGL
// binding on a headless context here). Its report says what it saw: the session's states, every
// frame's layers and images, any call that broke the specification's rules, and the head,
// controller and button truth it served, which these tests compare with what pcvr received.

#include "hmd/HiddenArea.h"
#include "hmd/OpenXrHmd.h"
#include "render/GlContext.h"
#include "tests/support/ScopedEnv.h"
#include "tests/support/TestData.h"
#include "tests/support/XServer.h"

#ifdef PCVR_TEST_XR_RUNTIME_JSON

#include <epoxy/egl.h>
#include <epoxy/gl.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#define XR_USE_PLATFORM_EGL
#define XR_USE_GRAPHICS_API_OPENGL
#include <openxr/openxr.h>
#include <openxr/openxr_platform.h>

#include <cstdlib>
#include <cstring>
#include <memory>

namespace pcvr::hmd {
namespace {

using nlohmann::json;

constexpr const char* kSimple = "/interaction_profiles/khr/simple_controller";
constexpr const char* kVive = "/interaction_profiles/htc/vive_controller";
constexpr const char* kTouch = "/interaction_profiles/oculus/touch_controller";
constexpr const char* kIndex = "/interaction_profiles/valve/index_controller";

/** Points the loader at the test runtime for one test and restores the environment after. */
class RuntimeEnv {
  public:
    explicit RuntimeEnv(const std::string& name) : mDir(test::scratchDir(name)) {
        set("XR_RUNTIME_JSON", PCVR_TEST_XR_RUNTIME_JSON);
        set("PCVR_TEST_XR_REPORT", (mDir / "report.json").c_str());
        set("PCVR_TEST_XR_PROFILE", nullptr);
        set("PCVR_TEST_XR_EXTENSIONS", nullptr);
        set("PCVR_TEST_XR_HZ", nullptr);
    }
    void set(const std::string& name, const char* value) {
        mEnv.push_back(std::make_unique<test::ScopedEnv>(name, value));
    }
    json report() const {
        const std::string text = test::readFile(mDir / "report.json");
        return text.empty() ? json() : json::parse(text);
    }
    ~RuntimeEnv() {
        while (!mEnv.empty()) mEnv.pop_back();  // newest first
    }

  private:
    std::filesystem::path mDir;
    std::vector<std::unique_ptr<test::ScopedEnv>> mEnv;
};

class OpenXrRuntime : public ::testing::Test {
  protected:
    void SetUp() override {
        // As the render fixture: no headless GL 4.5 is a failure, never a silent skip.
        auto ctx = render::GlContext::createHeadless();
        ASSERT_TRUE(ctx.ok()) << ctx.error().message();
        mContext = std::move(*ctx);
    }
    void TearDown() override {
        if (!mTextures.empty())
            glDeleteTextures(static_cast<GLsizei>(mTextures.size()), mTextures.data());
    }
    unsigned solidTexture(int w, int h, const float rgba[4]) {
        GLuint t = 0;
        glCreateTextures(GL_TEXTURE_2D, 1, &t);
        glTextureStorage2D(t, 1, GL_RGBA8, w, h);
        glClearTexImage(t, 0, GL_RGBA, GL_FLOAT, rgba);
        mTextures.push_back(t);
        return t;
    }
    /** Runs a whole session of frameLimit frames, red left and green right, keeping every
     *  frame's input; the headset is gone (and the report written) on return. */
    std::vector<FrameInput> runSession(std::int64_t frameLimit, std::array<EyeInfo, 2>* eyes,
                                       double* hz) {
        OpenXrOptions options;
        options.frameLimit = frameLimit;
        auto hmd = createOpenXrHmd(nullptr, options);
        EXPECT_TRUE(hmd.ok()) << hmd.error().message();
        if (!hmd) return {};
        const float red[4] = {1, 0, 0, 1};
        const float green[4] = {0, 1, 0, 1};
        const unsigned left = solidTexture(160, 120, red);
        const unsigned right = solidTexture(160, 120, green);
        std::vector<FrameInput> frames;
        FrameInput in;
        while ((*hmd)->waitFrame(in)) {
            frames.push_back(in);
            const Status s = (*hmd)->submit(left, right);
            EXPECT_TRUE(s.ok()) << s.error().message();
            if (frames.size() > 100) break;
        }
        if (eyes) *eyes = {(*hmd)->eye(Eye::Left), (*hmd)->eye(Eye::Right)};
        if (hz) *hz = (*hmd)->refreshHz();
        return frames;
    }
    std::unique_ptr<render::GlContext> mContext;
    std::vector<GLuint> mTextures;
};

Pose poseOf(const json& a) {
    return Pose{
        glm::dvec3(a[0].get<double>(), a[1].get<double>(), a[2].get<double>()),
        glm::dquat(a[3].get<double>(), a[4].get<double>(), a[5].get<double>(), a[6].get<double>())};
}

void expectNear(const Pose& got, const Pose& want, double tol, const std::string& what) {
    EXPECT_LT(glm::length(got.position - want.position), tol) << what;
    EXPECT_GT(std::abs(glm::dot(got.orientation, want.orientation)), 1.0 - tol) << what;
}

TEST_F(OpenXrRuntime, SessionRunsItsFramesAndEndsCleanly) {
    RuntimeEnv env("openxr_session");
    std::array<EyeInfo, 2> eyes;
    double hz = 0.0;
    const std::vector<FrameInput> frames = runSession(8, &eyes, &hz);
    ASSERT_EQ(frames.size(), 8u);
    const json r = env.report();
    ASSERT_FALSE(r.is_null()) << "the runtime wrote no report (xrDestroyInstance not called?)";
    EXPECT_EQ(r["violations"], json::array()) << r["violations"].dump(1);
    EXPECT_EQ(r["binding"], "egl");
    // Request exit, wait for STOPPING, end the session, see EXITING, destroy it.
    EXPECT_EQ(r["states"], json({"XR_SESSION_STATE_IDLE", "XR_SESSION_STATE_READY",
                                 "XR_SESSION_STATE_SYNCHRONIZED", "XR_SESSION_STATE_VISIBLE",
                                 "XR_SESSION_STATE_FOCUSED", "XR_SESSION_STATE_VISIBLE",
                                 "XR_SESSION_STATE_SYNCHRONIZED", "XR_SESSION_STATE_STOPPING",
                                 "XR_SESSION_STATE_IDLE", "XR_SESSION_STATE_EXITING"}));
    EXPECT_TRUE(r["exit_requested"].get<bool>());
    EXPECT_TRUE(r["session_ended"].get<bool>());
    EXPECT_TRUE(r["session_destroyed"].get<bool>());
    EXPECT_EQ(r["swapchains_created"], 2);
    EXPECT_EQ(r["swapchains_destroyed"], 2);
    // Eight frames for pcvr and one more that carried the exit; the first (READY, not yet
    // visible) and that last one show no layers.
    EXPECT_EQ(r["frames_waited"], 9);
    EXPECT_EQ(r["frames_begun"], 9);
    EXPECT_EQ(r["frames_ended"], 9);
    EXPECT_EQ(r["frames_with_layers"], 7);
    EXPECT_EQ(r["frames_discarded"], 0);
    EXPECT_DOUBLE_EQ(hz, 20.0);

    // The eyes as the runtime reports them: 320x240, its asymmetric fields of view, 63 mm apart,
    // and the visibility mask's four corner triangles (each 0.3 x 0.3 of the view, halved).
    for (int e = 0; e < 2; ++e) {
        EXPECT_EQ(eyes[e].width, 320);
        EXPECT_EQ(eyes[e].height, 240);
        const double outward = std::tan(-0.95);
        const double inward = std::tan(0.80);
        EXPECT_NEAR(eyes[e].fov.left, e == 0 ? outward : -inward, 1e-6);
        EXPECT_NEAR(eyes[e].fov.right, e == 0 ? inward : -outward, 1e-6);
        EXPECT_NEAR(eyes[e].fov.up, std::tan(0.85), 1e-6);
        EXPECT_NEAR(eyes[e].fov.down, std::tan(-0.90), 1e-6);
        EXPECT_NEAR(eyes[e].eyeInHead.position.x, e == 0 ? -0.0315 : 0.0315, 1e-6);
        EXPECT_NEAR(glm::length(eyes[e].eyeInHead.position), 0.0315, 1e-6);
        EXPECT_NEAR(hiddenAreaFraction(eyes[e].hiddenArea), 4 * 0.5 * 0.3 * 0.3, 1e-5);
    }

    const json& truth = r["frames"];
    ASSERT_EQ(truth.size(), 9u);
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const FrameInput& f = frames[i];
        const json& t = truth[i];
        SCOPED_TRACE("frame " + std::to_string(i));
        EXPECT_EQ(f.frameIndex, static_cast<std::int64_t>(i));
        EXPECT_EQ(f.displayTimeNs, t["display_ns"].get<std::int64_t>());
        if (i > 0) {  // whole refresh periods later (more than one where a frame was late)
            const std::int64_t step = f.displayTimeNs - frames[i - 1].displayTimeNs;
            EXPECT_GT(step, 0);
            EXPECT_EQ(step % 50'000'000, 0);
        }
        ASSERT_TRUE(f.head.valid);
        const Pose head = poseOf(t["head"]);
        expectNear(f.head.pose, head, 1e-5, "head");
        if (i == 0) {
            // Not focused yet: no layers shown, no controllers.
            EXPECT_FALSE(t.contains("shown") && !t["shown"].empty());
            EXPECT_FALSE(f.controllers[0].valid);
            continue;
        }
        // What the compositor got: both eyes' images whole, each at its eye's pose.
        ASSERT_EQ(t["shown"].size(), 2u);
        for (int e = 0; e < 2; ++e) {
            const json& shown = t["shown"][e];
            EXPECT_EQ(shown["rect"], json({0, 0, 320, 240}));
            EXPECT_EQ(shown["differing_fraction"], 0.0);
            const json want = e == 0 ? json({255.0, 0.0, 0.0}) : json({0.0, 255.0, 0.0});
            EXPECT_EQ(shown["mean_rgb"], want);
            expectNear(poseOf(shown["pose"]), head * eyes[e].eyeInHead, 1e-5, "layer view pose");
        }
        ASSERT_TRUE(f.controllers[0].valid && f.controllers[1].valid);
        expectNear(f.controllers[0].pose, poseOf(t["left_aim"]), 1e-5, "left aim");
        expectNear(f.controllers[1].pose, poseOf(t["right_aim"]), 1e-5, "right aim");
    }
}

TEST(OpenXrWindow, GlxSessionMirrorsTheLeftEyeInTheWindow) {
    std::string why;
    if (!test::ensureXDisplay(why)) GTEST_SKIP() << why;
    auto ctx = render::GlContext::createWindow(256, 128, "pcvr openxr test");
    if (!ctx) GTEST_SKIP() << ctx.error().message();
    RuntimeEnv env("openxr_glx");
    OpenXrOptions options;
    options.frameLimit = 3;
    auto hmd = createOpenXrHmd((*ctx)->window(), options);
    ASSERT_TRUE(hmd.ok()) << hmd.error().message();
    const float red[4] = {1, 0, 0, 1};
    const float green[4] = {0, 1, 0, 1};
    GLuint textures[2];
    glCreateTextures(GL_TEXTURE_2D, 2, textures);
    for (int i = 0; i < 2; ++i) {
        glTextureStorage2D(textures[i], 1, GL_RGBA8, 160, 120);
        glClearTexImage(textures[i], 0, GL_RGBA, GL_FLOAT, i == 0 ? red : green);
    }
    FrameInput in;
    int frames = 0;
    while ((*hmd)->waitFrame(in)) {
        ASSERT_TRUE((*hmd)->submit(textures[0], textures[1]).ok());
        ++frames;
        // From the second frame (the first is not rendered) the window shows the left eye,
        // letterboxed (4:3 in 2:1): red in the middle, black at the sides.
        const unsigned mirror = (*hmd)->mirrorTexture();
        if (frames == 1) continue;
        ASSERT_NE(mirror, 0u);
        std::vector<unsigned char> px(256 * 128 * 4);
        glGetTextureImage(mirror, 0, GL_RGBA, GL_UNSIGNED_BYTE, static_cast<GLsizei>(px.size()),
                          px.data());
        const auto pixel = [&](int x, int y) {
            const unsigned char* p = &px[(static_cast<std::size_t>(y) * 256 + x) * 4];
            return glm::ivec3(p[0], p[1], p[2]);
        };
        EXPECT_EQ(pixel(128, 64), glm::ivec3(255, 0, 0));
        EXPECT_EQ(pixel(5, 64), glm::ivec3(0, 0, 0));
    }
    EXPECT_EQ(frames, 3);
    hmd->reset();
    glDeleteTextures(2, textures);
    const json r = env.report();
    EXPECT_EQ(r["binding"], "xlib");
    EXPECT_EQ(r["violations"], json::array()) << r["violations"].dump(1);
    EXPECT_TRUE(r["session_ended"].get<bool>());
}

/** What pcvr's bindings should make of the runtime's raw inputs, per profile. */
ControllerState expectedButtons(const std::string& profile, const json& inputs, int hand) {
    const std::string side = hand == 0 ? "left/" : "right/";
    const auto in = [&](const std::string& name) {
        auto it = inputs.find(side + name);
        return it == inputs.end() ? 0.0 : it->get<double>();
    };
    const auto on = [&](const std::string& name) { return in(name) > 0.5; };
    ControllerState c;
    if (profile == kSimple) {
        c.trigger = static_cast<float>(in("select/click"));
        c.menu = on("menu/click");
        return c;
    }
    c.trigger = static_cast<float>(in("trigger/value"));
    const std::string pad = profile == kVive ? "trackpad/" : "thumbstick/";
    c.axis = glm::vec2(static_cast<float>(in(pad + "x")), static_cast<float>(in(pad + "y")));
    c.axisClicked = on(pad + "click");
    c.axisTouched = on(pad + "touch") || c.axisClicked;
    if (profile == kVive) {
        c.grip = on("squeeze/click");
        c.menu = on("menu/click");
    } else {
        c.grip = on("squeeze/value");
        c.a = on("a/click") || on("x/click");
        c.b = on("b/click") || on("y/click");
        if (profile == kTouch) c.menu = on("menu/click");
    }
    return c;
}

class OpenXrProfiles : public OpenXrRuntime, public ::testing::WithParamInterface<const char*> {};

TEST_P(OpenXrProfiles, ControllersComeThroughTheBindings) {
    const std::string profile = GetParam();
    RuntimeEnv env("openxr_profile");
    env.set("PCVR_TEST_XR_PROFILE", profile.c_str());
    env.set("PCVR_TEST_XR_HZ", "90");  // the script is in frames: a faster clock, same frames
    const std::vector<FrameInput> frames = runSession(10, nullptr, nullptr);
    ASSERT_EQ(frames.size(), 10u);
    const json r = env.report();
    ASSERT_FALSE(r.is_null());
    EXPECT_EQ(r["violations"], json::array()) << r["violations"].dump(1);
    EXPECT_EQ(r["profile"], profile);
    int pressed = 0;
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const json& t = r["frames"][i];
        const json inputs = t.contains("inputs") ? t["inputs"] : json::object();
        for (int h = 0; h < 2; ++h) {
            const ControllerState want = expectedButtons(profile, inputs, h);
            EXPECT_EQ(frames[i].buttons[h], want) << "frame " << i << " hand " << h;
            if (!(want == ControllerState{})) ++pressed;
        }
    }
    // The runtime's script presses something on most frames: the comparison above means
    // something for every control the profile has.
    EXPECT_GE(pressed, profile == kSimple ? 4 : 6);
}

INSTANTIATE_TEST_SUITE_P(Profiles, OpenXrProfiles,
                         ::testing::Values(kSimple, kVive, kTouch, kIndex));

// While the headset is out of the trackers' view the runtime says so: pcvr keeps the last pose
// (updating the orientation where the runtime still has it), flagged invalid, and never hands
// the compositor the undefined (here NaN) values of the lost parts.
TEST_F(OpenXrRuntime, LostHeadTrackingKeepsTheLastPoseFlaggedInvalid) {
    for (const bool keepsOrientation : {true, false}) {
        SCOPED_TRACE(keepsOrientation ? "orientation kept" : "all lost");
        RuntimeEnv env("openxr_head_lost");
        env.set("PCVR_TEST_XR_HEAD_LOST", keepsOrientation ? "3:5:orientation" : "3:5");
        env.set("PCVR_TEST_XR_HZ", "90");
        std::array<EyeInfo, 2> eyes;
        const std::vector<FrameInput> frames = runSession(8, &eyes, nullptr);
        ASSERT_EQ(frames.size(), 8u);
        const json r = env.report();
        EXPECT_EQ(r["violations"], json::array()) << r["violations"].dump(1);
        EXPECT_EQ(r["frames_with_layers"], 7);
        const Pose before = poseOf(r["frames"][2]["head"]);
        for (std::size_t i = 0; i < frames.size(); ++i) {
            const bool lost = i == 3 || i == 4;
            const Pose truth = poseOf(r["frames"][i]["head"]);
            EXPECT_EQ(frames[i].head.valid, !lost) << "frame " << i;
            EXPECT_EQ(r["frames"][i]["head_validity"], lost ? (keepsOrientation ? 2 : 0) : 3);
            if (!lost) {
                expectNear(frames[i].head.pose, truth, 1e-5, "tracked head");
                continue;
            }
            EXPECT_LT(glm::length(frames[i].head.pose.position - before.position), 1e-5);
            const glm::dquat want = keepsOrientation ? truth.orientation : before.orientation;
            EXPECT_GT(std::abs(glm::dot(frames[i].head.pose.orientation, want)), 1.0 - 1e-5);
            // What the compositor got for the frame: the pose it was rendered from.
            expectNear(poseOf(r["frames"][i]["shown"][0]["pose"]),
                       frames[i].head.pose * eyes[0].eyeInHead, 1e-5, "layer pose");
        }
        EXPECT_NEAR(eyes[0].eyeInHead.position.x, -0.0315, 1e-6);
    }
}

// The user quits from the runtime (its own menu, monado-ctl, SteamVR's close): STOPPING arrives
// unasked; pcvr ends the session, sees EXITING and returns from waitFrame for good.
TEST_F(OpenXrRuntime, TheRuntimeEndingTheSessionEndsItCleanly) {
    RuntimeEnv env("openxr_runtime_stops");
    env.set("PCVR_TEST_XR_STOP_AT", "5");
    env.set("PCVR_TEST_XR_HZ", "90");
    const std::vector<FrameInput> frames = runSession(0, nullptr, nullptr);
    EXPECT_EQ(frames.size(), 5u);
    const json r = env.report();
    EXPECT_EQ(r["violations"], json::array()) << r["violations"].dump(1);
    EXPECT_FALSE(r["exit_requested"].get<bool>());
    EXPECT_TRUE(r["runtime_stopped"].get<bool>());
    EXPECT_TRUE(r["session_ended"].get<bool>());
    EXPECT_EQ(r["state_at_destroy"], "XR_SESSION_STATE_EXITING");
    EXPECT_EQ(r["frames_ended"], r["frames_begun"]);
}

// Without a stage the local space is all there is, with its origin at the head: pcvr tracks from
// an assumed standing eye height (1.6 m) below it, so the head is not at floor level. The test
// runtime's local origin is 1.6 m above its stage, so the poses come out as on the stage.
TEST_F(OpenXrRuntime, WithoutAStageTheFloorIsAnEyeHeightBelowTheStartingHead) {
    RuntimeEnv env("openxr_no_stage");
    env.set("PCVR_TEST_XR_NO_STAGE", "1");
    env.set("PCVR_TEST_XR_HZ", "90");
    const std::vector<FrameInput> frames = runSession(4, nullptr, nullptr);
    ASSERT_EQ(frames.size(), 4u);
    const json r = env.report();
    EXPECT_EQ(r["violations"], json::array()) << r["violations"].dump(1);
    for (std::size_t i = 0; i < frames.size(); ++i) {
        ASSERT_TRUE(frames[i].head.valid);
        expectNear(frames[i].head.pose, poseOf(r["frames"][i]["head"]), 1e-5, "head");
        EXPECT_GT(frames[i].head.pose.position.y, 1.5);
    }
}

TEST_F(OpenXrRuntime, WithoutTheEglExtensionAHeadlessSessionSaysWhatIsMissing) {
    RuntimeEnv env("openxr_no_egl");
    env.set("PCVR_TEST_XR_EXTENSIONS", "XR_KHR_opengl_enable");
    auto hmd = createOpenXrHmd(nullptr);
    ASSERT_FALSE(hmd.ok());
    EXPECT_EQ(hmd.error().exitCode(), 3);
    EXPECT_NE(hmd.error().message().find("XR_MNDX_egl_enable"), std::string::npos)
        << hmd.error().message();
}

TEST_F(OpenXrRuntime, WithoutAVisibilityMaskEveryPixelIsShown) {
    RuntimeEnv env("openxr_no_mask");
    env.set("PCVR_TEST_XR_EXTENSIONS", "XR_KHR_opengl_enable,XR_MNDX_egl_enable");
    std::array<EyeInfo, 2> eyes;
    ASSERT_EQ(runSession(3, &eyes, nullptr).size(), 3u);
    EXPECT_TRUE(eyes[0].hiddenArea.vertices.empty());
    EXPECT_TRUE(eyes[1].hiddenArea.vertices.empty());
    const json r = env.report();
    EXPECT_EQ(r["violations"], json::array()) << r["violations"].dump(1);
    EXPECT_EQ(r["visibility_mask_calls"], 0);
}

// The runtime's checks are what make the tests above worth something: calls out of order are
// refused with the errors the specification names, and reported.
TEST_F(OpenXrRuntime, TheTestRuntimeRefusesCallsOutOfOrder) {
    RuntimeEnv env("openxr_strict");
    const char* extensions[] = {XR_KHR_OPENGL_ENABLE_EXTENSION_NAME, "XR_MNDX_egl_enable"};
    XrInstanceCreateInfo ici{XR_TYPE_INSTANCE_CREATE_INFO};
    std::strcpy(ici.applicationInfo.applicationName, "strict");
    ici.applicationInfo.apiVersion = XR_MAKE_VERSION(1, 0, 0);
    ici.enabledExtensionCount = 2;
    ici.enabledExtensionNames = extensions;
    XrInstance instance = XR_NULL_HANDLE;
    ASSERT_EQ(xrCreateInstance(&ici, &instance), XR_SUCCESS);
    XrSystemGetInfo sgi{XR_TYPE_SYSTEM_GET_INFO};
    sgi.formFactor = XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY;
    XrSystemId system = XR_NULL_SYSTEM_ID;
    ASSERT_EQ(xrGetSystem(instance, &sgi, &system), XR_SUCCESS);

    XrGraphicsBindingEGLMNDX egl{XR_TYPE_GRAPHICS_BINDING_EGL_MNDX};
    egl.getProcAddress = eglGetProcAddress;
    egl.display = eglGetCurrentDisplay();
    egl.context = eglGetCurrentContext();
    XrSessionCreateInfo sci{XR_TYPE_SESSION_CREATE_INFO, &egl};
    sci.systemId = system;
    XrSession session = XR_NULL_HANDLE;
    EXPECT_EQ(xrCreateSession(instance, &sci, &session),
              XR_ERROR_GRAPHICS_REQUIREMENTS_CALL_MISSING);
    PFN_xrGetOpenGLGraphicsRequirementsKHR requirements = nullptr;
    xrGetInstanceProcAddr(instance, "xrGetOpenGLGraphicsRequirementsKHR",
                          reinterpret_cast<PFN_xrVoidFunction*>(&requirements));
    ASSERT_NE(requirements, nullptr);
    XrGraphicsRequirementsOpenGLKHR req{XR_TYPE_GRAPHICS_REQUIREMENTS_OPENGL_KHR};
    ASSERT_EQ(requirements(instance, system, &req), XR_SUCCESS);
    ASSERT_EQ(xrCreateSession(instance, &sci, &session), XR_SUCCESS);

    XrFrameEndInfo end{XR_TYPE_FRAME_END_INFO};
    end.environmentBlendMode = XR_ENVIRONMENT_BLEND_MODE_OPAQUE;
    EXPECT_EQ(xrEndFrame(session, &end), XR_ERROR_SESSION_NOT_RUNNING);
    XrSessionBeginInfo begin{XR_TYPE_SESSION_BEGIN_INFO};
    begin.primaryViewConfigurationType = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO;
    ASSERT_EQ(xrBeginSession(session, &begin), XR_SUCCESS);
    EXPECT_EQ(xrEndFrame(session, &end), XR_ERROR_CALL_ORDER_INVALID);
    EXPECT_EQ(xrEndSession(session), XR_ERROR_SESSION_NOT_STOPPING);
    ASSERT_EQ(xrRequestExitSession(session), XR_SUCCESS);
    EXPECT_EQ(xrEndSession(session), XR_SUCCESS);
    EXPECT_EQ(xrDestroySession(session), XR_SUCCESS);
    EXPECT_EQ(xrDestroyInstance(instance), XR_SUCCESS);

    const json r = env.report();
    ASSERT_EQ(r["violations"].size(), 4u) << r["violations"].dump(1);
    EXPECT_NE(r["violations"][0].get<std::string>().find("xrGetOpenGLGraphicsRequirementsKHR"),
              std::string::npos);
    EXPECT_NE(r["violations"][2].get<std::string>().find("no xrBeginFrame"), std::string::npos);
}

}  // namespace
}  // namespace pcvr::hmd

#endif
