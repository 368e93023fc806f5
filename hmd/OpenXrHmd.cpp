#include "hmd/OpenXrHmd.h"

#include <cstdlib>

#ifdef PCVR_HAVE_OPENXR

#include "core/Log.h"
#include "hmd/Profiles.h"
#include "hmd/detail/WindowMirror.h"
#include "hmd/detail/XrConvert.h"
#include "hmd/detail/XrGlSession.h"
#include "render/gl/Gl.h"

#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#define XR_USE_GRAPHICS_API_OPENGL
#include <openxr/openxr_platform.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

#endif

namespace pcvr::hmd {

std::string openXrMissingRuntimeHelp() {
    const char* json = std::getenv("XR_RUNTIME_JSON");
    return std::string(
               "no OpenXR runtime: install one and make it the active runtime (Monado: "
               "monado-service and libopenxr1-monado where the distribution packages them, "
               "then start monado-service; or SteamVR), or set XR_RUNTIME_JSON to a runtime's "
               "manifest (XR_RUNTIME_JSON is ") +
           (json ? std::string("'") + json + "'" : std::string("unset")) + ")";
}

#ifndef PCVR_HAVE_OPENXR

Status probeOpenXrRuntime() {
    return Error{ErrorKind::MissingRuntime, "", "openxr",
                 "this build has no OpenXR (install libopenxr-dev and rebuild)"};
}

Result<std::unique_ptr<Hmd>> createOpenXrHmd(GLFWwindow*, const OpenXrOptions&) {
    return probeOpenXrRuntime().error();
}

#else

namespace {

/** XR_MNDX_egl_enable's name; its header section needs EGL's types, which stay in
 *  detail/XrGlSession.cpp. */
constexpr const char* kMndxEgl = "XR_MNDX_egl_enable";

std::string resultName(XrInstance instance, XrResult r) {
    char buf[XR_MAX_RESULT_STRING_SIZE] = {};
    if (instance != XR_NULL_HANDLE && XR_SUCCEEDED(xrResultToString(instance, r, buf))) return buf;
    return "XrResult " + std::to_string(static_cast<int>(r));
}

/** Where a runtime has no stage space: the eyes' height above the floor when the session begins. */
constexpr double kAssumedEyeHeightM = 1.6;

/** Runtime failures that mean "there is no usable runtime or headset here". */
bool meansMissing(XrResult r) {
    return r == XR_ERROR_RUNTIME_UNAVAILABLE || r == XR_ERROR_RUNTIME_FAILURE ||
           r == XR_ERROR_FORM_FACTOR_UNAVAILABLE || r == XR_ERROR_EXTENSION_NOT_PRESENT ||
           r == XR_ERROR_API_VERSION_UNSUPPORTED || r == XR_ERROR_INSTANCE_LOST;
}

struct Swapchain {
    XrSwapchain handle = XR_NULL_HANDLE;
    int width = 0;
    int height = 0;
    std::vector<XrSwapchainImageOpenGLKHR> images;
};

enum Action { kTrigger, kGrip, kAxis, kAxisClick, kAxisTouch, kMenu, kA, kB, kAim, kActionCount };

class OpenXrHmd final : public Hmd {
  public:
    ~OpenXrHmd() override;
    Status init(GLFWwindow* window, const OpenXrOptions& options);

    std::string name() const override { return "openxr:" + mSystemName; }
    const EyeInfo& eye(Eye e) const override { return mEyes[static_cast<int>(e)]; }
    double refreshHz() const override { return mRefreshHz; }
    bool waitFrame(FrameInput& out) override;
    Status submit(unsigned leftTexture, unsigned rightTexture) override;
    unsigned mirrorTexture() const override { return mMirror.texture(); }

  private:
    Error fail(XrResult r, const std::string& what) const {
        return Error{meansMissing(r) ? ErrorKind::MissingRuntime : ErrorKind::Other, "", "openxr",
                     what + ": " + resultName(mInstance, r)};
    }
    Status createActions();
    Status createSwapchains();
    void loadVisibilityMask(int eye);
    /** Handles queued events; false once the session is over. */
    bool pollEvents();
    /** Asks the runtime to end the session; false when it cannot (not running). */
    bool requestExit(const char* why);
    void endFrameWithoutLayers();
    void mirror(unsigned leftTexture);
    void readControllers(FrameInput& out);

    GLFWwindow* mWindow = nullptr;
    XrInstance mInstance = XR_NULL_HANDLE;
    XrSystemId mSystem = XR_NULL_SYSTEM_ID;
    XrSession mSession = XR_NULL_HANDLE;
    XrSpace mStage = XR_NULL_HANDLE;
    XrSpace mViewSpace = XR_NULL_HANDLE;
    XrActionSet mActionSet = XR_NULL_HANDLE;
    std::array<XrAction, kActionCount> mActions{};
    std::array<XrPath, 2> mHands{};
    std::array<XrSpace, 2> mAimSpaces{};
    TrackedPose mHead;                        ///< last located, stage space
    std::array<TrackedPose, 2> mControllers;  ///< last located aim poses, stage space
    std::array<Swapchain, 2> mSwapchains;
    std::array<EyeInfo, 2> mEyes;
    std::array<XrView, 2> mViews{XrView{XR_TYPE_VIEW}, XrView{XR_TYPE_VIEW}};
    std::array<bool, 2> mMaskLoaded{};
    bool mHasVisibilityMask = false;
    PFN_xrGetVisibilityMaskKHR mGetVisibilityMask = nullptr;
    std::string mSystemName;
    double mRefreshHz = 90.0;
    std::int64_t mFrameLimit = 0;
    std::int64_t mFrames = 0;
    bool mRunning = false;
    bool mExitRequested = false;
    bool mOver = false;
    bool mFrameBegun = false;
    std::chrono::steady_clock::time_point mExitDeadline;
    std::chrono::steady_clock::time_point mWaitingSince;  ///< since when the session is not running
    bool mSaidWaiting = false;
    XrFrameState mFrameState{XR_TYPE_FRAME_STATE};
    gl::Framebuffer mEyeSource;  ///< reads the renderer's eye texture
    gl::Framebuffer mSwapImage;  ///< draws into the acquired swapchain image
    detail::WindowMirror mMirror;
    std::string mBinding;
};

/** Monado closes file descriptor 0 when a swapchain is destroyed. Whatever opened next would
 *  get descriptor 0 and be closed by the next teardown (the X connection, a file being
 *  written); /dev/null takes the place instead. */
void keepDescriptorZeroHarmless() {
    if (::fcntl(0, F_GETFD) == -1 && errno == EBADF) {
        const int fd = ::open("/dev/null", O_RDONLY);
        if (fd > 0) ::close(fd);  // 0 was taken meanwhile: nothing to guard
    }
}

OpenXrHmd::~OpenXrHmd() {
    // The framebuffers go first: one still holds a swapchain image, which goes with its swapchain.
    mEyeSource = gl::Framebuffer();
    mSwapImage = gl::Framebuffer();
    for (Swapchain& s : mSwapchains)
        if (s.handle != XR_NULL_HANDLE) {
            xrDestroySwapchain(s.handle);
            keepDescriptorZeroHarmless();
        }
    for (XrSpace s : mAimSpaces)
        if (s != XR_NULL_HANDLE) xrDestroySpace(s);
    if (mViewSpace != XR_NULL_HANDLE) xrDestroySpace(mViewSpace);
    if (mStage != XR_NULL_HANDLE) xrDestroySpace(mStage);
    if (mActionSet != XR_NULL_HANDLE) xrDestroyActionSet(mActionSet);
    if (mSession != XR_NULL_HANDLE) xrDestroySession(mSession);
    if (mInstance != XR_NULL_HANDLE) xrDestroyInstance(mInstance);
}

Status OpenXrHmd::init(GLFWwindow* window, const OpenXrOptions& options) {
    mFrameLimit = options.frameLimit;
    mWindow = window;
    // Which extensions the runtime offers; with no runtime this fails already.
    std::uint32_t count = 0;
    XrResult r = xrEnumerateInstanceExtensionProperties(nullptr, 0, &count, nullptr);
    if (XR_FAILED(r))
        return Error{ErrorKind::MissingRuntime, "", "openxr",
                     openXrMissingRuntimeHelp() + " [" + resultName(XR_NULL_HANDLE, r) + "]"};
    std::vector<XrExtensionProperties> props(count,
                                             XrExtensionProperties{XR_TYPE_EXTENSION_PROPERTIES});
    xrEnumerateInstanceExtensionProperties(nullptr, count, &count, props.data());
    const auto offered = [&](const char* name) {
        return std::any_of(props.begin(), props.end(), [&](const XrExtensionProperties& p) {
            return std::strcmp(p.extensionName, name) == 0;
        });
    };
    if (!offered(XR_KHR_OPENGL_ENABLE_EXTENSION_NAME))
        return Error{ErrorKind::MissingRuntime, "", "openxr",
                     "the OpenXR runtime does not support OpenGL (XR_KHR_opengl_enable)"};
    std::vector<const char*> extensions = {XR_KHR_OPENGL_ENABLE_EXTENSION_NAME};
    mHasVisibilityMask = offered(XR_KHR_VISIBILITY_MASK_EXTENSION_NAME);
    if (mHasVisibilityMask) extensions.push_back(XR_KHR_VISIBILITY_MASK_EXTENSION_NAME);
    const bool egl = offered(kMndxEgl);
    if (egl) extensions.push_back(kMndxEgl);

    XrInstanceCreateInfo ici{XR_TYPE_INSTANCE_CREATE_INFO};
    std::strncpy(ici.applicationInfo.applicationName, options.appName.c_str(),
                 XR_MAX_APPLICATION_NAME_SIZE - 1);
    std::strncpy(ici.applicationInfo.engineName, "pcvr", XR_MAX_ENGINE_NAME_SIZE - 1);
    ici.applicationInfo.apiVersion = XR_MAKE_VERSION(1, 0, 0);
    ici.enabledExtensionCount = static_cast<std::uint32_t>(extensions.size());
    ici.enabledExtensionNames = extensions.data();
    r = xrCreateInstance(&ici, &mInstance);
    if (XR_FAILED(r)) {
        mInstance = XR_NULL_HANDLE;
        return Error{ErrorKind::MissingRuntime, "", "openxr",
                     openXrMissingRuntimeHelp() + " [" + resultName(XR_NULL_HANDLE, r) + "]"};
    }
    XrSystemGetInfo sgi{XR_TYPE_SYSTEM_GET_INFO};
    sgi.formFactor = XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY;
    r = xrGetSystem(mInstance, &sgi, &mSystem);
    if (XR_FAILED(r)) {
        return Error{ErrorKind::MissingRuntime, "", "openxr",
                     "the OpenXR runtime has no headset (connect and switch on one): " +
                         resultName(mInstance, r)};
    }
    XrSystemProperties sp{XR_TYPE_SYSTEM_PROPERTIES};
    if (XR_SUCCEEDED(xrGetSystemProperties(mInstance, mSystem, &sp))) mSystemName = sp.systemName;

    PFN_xrGetOpenGLGraphicsRequirementsKHR requirements = nullptr;
    xrGetInstanceProcAddr(mInstance, "xrGetOpenGLGraphicsRequirementsKHR",
                          reinterpret_cast<PFN_xrVoidFunction*>(&requirements));
    XrGraphicsRequirementsOpenGLKHR req{XR_TYPE_GRAPHICS_REQUIREMENTS_OPENGL_KHR};
    if (!requirements || XR_FAILED(r = requirements(mInstance, mSystem, &req)))
        return fail(r, "cannot query the OpenGL requirements");
    const XrVersion have = XR_MAKE_VERSION(4, 5, 0);
    if (have < req.minApiVersionSupported)
        return Error{ErrorKind::MissingRuntime, "", "openxr",
                     "the runtime needs a newer OpenGL than 4.5"};
    if (mHasVisibilityMask)
        xrGetInstanceProcAddr(mInstance, "xrGetVisibilityMaskKHR",
                              reinterpret_cast<PFN_xrVoidFunction*>(&mGetVisibilityMask));

    if (!window && !egl)
        return Error{ErrorKind::MissingRuntime, "", "openxr",
                     "no display to open a window on (DISPLAY is unset) and the OpenXR runtime "
                     "does not offer XR_MNDX_egl_enable for a headless session: run pcvr on an X "
                     "display"};
    std::string why;
    r = detail::createGlSession(mInstance, mSystem, window, egl, &mSession, mBinding, why);
    if (XR_FAILED(r)) {
        mSession = XR_NULL_HANDLE;
        return fail(r, why);
    }
    XrReferenceSpaceCreateInfo rs{XR_TYPE_REFERENCE_SPACE_CREATE_INFO};
    rs.poseInReferenceSpace.orientation.w = 1.0f;
    rs.referenceSpaceType = XR_REFERENCE_SPACE_TYPE_STAGE;
    if (XR_FAILED(xrCreateReferenceSpace(mSession, &rs, &mStage))) {
        // Seated setups have no stage. The local space has its origin at the head where the
        // session began; the tracking space goes a standing eye height below it, so that the
        // viewer stands on the ground rather than has the eyes in it.
        logWarn(
            "openxr: no stage space: tracking from the local space, the floor assumed 1.6 m "
            "below the head at the start");
        rs.referenceSpaceType = XR_REFERENCE_SPACE_TYPE_LOCAL;
        rs.poseInReferenceSpace.position.y = -static_cast<float>(kAssumedEyeHeightM);
        if (XR_FAILED(r = xrCreateReferenceSpace(mSession, &rs, &mStage)))
            return fail(r, "cannot create a reference space");
        rs.poseInReferenceSpace.position.y = 0.0f;
    }
    rs.referenceSpaceType = XR_REFERENCE_SPACE_TYPE_VIEW;
    if (XR_FAILED(r = xrCreateReferenceSpace(mSession, &rs, &mViewSpace)))
        return fail(r, "cannot create the view space");
    PCVR_TRY(createActions());
    PCVR_TRY(createSwapchains());
    mEyeSource = gl::Framebuffer::create();
    mSwapImage = gl::Framebuffer::create();
    // The window mirrors the left eye; the headset, not the monitor, paces the frames.
    if (mWindow) glfwSwapInterval(0);
    logInfo("openxr: " + mSystemName + ", " + std::to_string(mEyes[0].width) + "x" +
            std::to_string(mEyes[0].height) + " per eye, " + mBinding + " binding");
    return Ok{};
}

Status OpenXrHmd::createActions() {
    XrActionSetCreateInfo asi{XR_TYPE_ACTION_SET_CREATE_INFO};
    std::snprintf(asi.actionSetName, sizeof asi.actionSetName, "pcvr");
    std::snprintf(asi.localizedActionSetName, sizeof asi.localizedActionSetName, "pcvr");
    XrResult r = xrCreateActionSet(mInstance, &asi, &mActionSet);
    if (XR_FAILED(r)) return fail(r, "cannot create the action set");
    xrStringToPath(mInstance, "/user/hand/left", &mHands[0]);
    xrStringToPath(mInstance, "/user/hand/right", &mHands[1]);
    struct Def {
        const char* name;
        XrActionType type;
    };
    const Def defs[kActionCount] = {{"trigger", XR_ACTION_TYPE_FLOAT_INPUT},
                                    {"grip", XR_ACTION_TYPE_FLOAT_INPUT},
                                    {"axis", XR_ACTION_TYPE_VECTOR2F_INPUT},
                                    {"axis_click", XR_ACTION_TYPE_BOOLEAN_INPUT},
                                    {"axis_touch", XR_ACTION_TYPE_BOOLEAN_INPUT},
                                    {"menu", XR_ACTION_TYPE_BOOLEAN_INPUT},
                                    {"a", XR_ACTION_TYPE_BOOLEAN_INPUT},
                                    {"b", XR_ACTION_TYPE_BOOLEAN_INPUT},
                                    {"aim", XR_ACTION_TYPE_POSE_INPUT}};
    for (int a = 0; a < kActionCount; ++a) {
        XrActionCreateInfo ai{XR_TYPE_ACTION_CREATE_INFO};
        std::snprintf(ai.actionName, sizeof ai.actionName, "%s", defs[a].name);
        std::snprintf(ai.localizedActionName, sizeof ai.localizedActionName, "%s", defs[a].name);
        ai.actionType = defs[a].type;
        ai.countSubactionPaths = 2;
        ai.subactionPaths = mHands.data();
        if (XR_FAILED(r = xrCreateAction(mActionSet, &ai, &mActions[a])))
            return fail(r, std::string("cannot create action ") + defs[a].name);
    }

    // Per profile: (action, path below /user/hand/<side>/input/, sides: 1 left, 2 right, 3 both).
    struct Binding {
        Action action;
        const char* input;
        int sides;
    };
    const auto both = [](Action a, const char* in) { return Binding{a, in, 3}; };
    const std::vector<std::pair<const char*, std::vector<Binding>>> profiles = {
        {"/interaction_profiles/khr/simple_controller",
         {both(kTrigger, "select/click"), both(kMenu, "menu/click"), both(kAim, "aim/pose")}},
        {"/interaction_profiles/htc/vive_controller",
         {both(kTrigger, "trigger/value"), both(kGrip, "squeeze/click"), both(kAxis, "trackpad"),
          both(kAxisClick, "trackpad/click"), both(kAxisTouch, "trackpad/touch"),
          both(kMenu, "menu/click"), both(kAim, "aim/pose")}},
        {"/interaction_profiles/oculus/touch_controller",
         {both(kTrigger, "trigger/value"),
          both(kGrip, "squeeze/value"),
          both(kAxis, "thumbstick"),
          both(kAxisClick, "thumbstick/click"),
          both(kAxisTouch, "thumbstick/touch"),
          {kMenu, "menu/click", 1},
          {kA, "x/click", 1},
          {kB, "y/click", 1},
          {kA, "a/click", 2},
          {kB, "b/click", 2},
          both(kAim, "aim/pose")}},
        {"/interaction_profiles/valve/index_controller",
         {both(kTrigger, "trigger/value"), both(kGrip, "squeeze/value"), both(kAxis, "thumbstick"),
          both(kAxisClick, "thumbstick/click"), both(kAxisTouch, "thumbstick/touch"),
          both(kA, "a/click"), both(kB, "b/click"), both(kAim, "aim/pose")}},
    };
    for (const auto& [profile, bindings] : profiles) {
        std::vector<XrActionSuggestedBinding> suggested;
        for (const Binding& b : bindings)
            for (int side = 0; side < 2; ++side) {
                if (!(b.sides & (1 << side))) continue;
                const std::string path =
                    std::string(side == 0 ? "/user/hand/left/input/" : "/user/hand/right/input/") +
                    b.input;
                XrPath p = XR_NULL_PATH;
                xrStringToPath(mInstance, path.c_str(), &p);
                suggested.push_back({mActions[b.action], p});
            }
        XrInteractionProfileSuggestedBinding sb{XR_TYPE_INTERACTION_PROFILE_SUGGESTED_BINDING};
        xrStringToPath(mInstance, profile, &sb.interactionProfile);
        sb.countSuggestedBindings = static_cast<std::uint32_t>(suggested.size());
        sb.suggestedBindings = suggested.data();
        if (XR_FAILED(r = xrSuggestInteractionProfileBindings(mInstance, &sb)))
            logWarn(std::string("openxr: bindings for ") + profile +
                    " refused: " + resultName(mInstance, r));
    }
    XrSessionActionSetsAttachInfo attach{XR_TYPE_SESSION_ACTION_SETS_ATTACH_INFO};
    attach.countActionSets = 1;
    attach.actionSets = &mActionSet;
    if (XR_FAILED(r = xrAttachSessionActionSets(mSession, &attach)))
        return fail(r, "cannot attach the actions");
    for (int h = 0; h < 2; ++h) {
        XrActionSpaceCreateInfo si{XR_TYPE_ACTION_SPACE_CREATE_INFO};
        si.action = mActions[kAim];
        si.subactionPath = mHands[h];
        si.poseInActionSpace.orientation.w = 1.0f;
        if (XR_FAILED(r = xrCreateActionSpace(mSession, &si, &mAimSpaces[h])))
            return fail(r, "cannot create the controller spaces");
    }
    return Ok{};
}

Status OpenXrHmd::createSwapchains() {
    std::uint32_t n = 0;
    XrResult r = xrEnumerateViewConfigurationViews(
        mInstance, mSystem, XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO, 0, &n, nullptr);
    if (XR_FAILED(r) || n != 2) return fail(r, "the headset has no stereo view configuration");
    std::array<XrViewConfigurationView, 2> views{
        XrViewConfigurationView{XR_TYPE_VIEW_CONFIGURATION_VIEW},
        XrViewConfigurationView{XR_TYPE_VIEW_CONFIGURATION_VIEW}};
    xrEnumerateViewConfigurationViews(mInstance, mSystem, XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO,
                                      2, &n, views.data());
    std::uint32_t formatCount = 0;
    xrEnumerateSwapchainFormats(mSession, 0, &formatCount, nullptr);
    std::vector<std::int64_t> formats(formatCount);
    xrEnumerateSwapchainFormats(mSession, formatCount, &formatCount, formats.data());
    // Plain RGBA8 first: the renderer's textures hold display-ready values and a blit into an
    // sRGB image (GL_FRAMEBUFFER_SRGB off) copies them unchanged either way.
    std::int64_t format = 0;
    for (std::int64_t want : {std::int64_t{GL_RGBA8}, std::int64_t{GL_SRGB8_ALPHA8}})
        if (format == 0 && std::find(formats.begin(), formats.end(), want) != formats.end())
            format = want;
    if (format == 0)
        return fail(XR_ERROR_SWAPCHAIN_FORMAT_UNSUPPORTED, "no RGBA8 swapchain format");

    // Until the first frame locates the views, the eyes look like a Vive's.
    auto vive = profileByName("vive");
    for (int e = 0; e < 2; ++e) {
        Swapchain& s = mSwapchains[e];
        s.width = static_cast<int>(views[e].recommendedImageRectWidth);
        s.height = static_cast<int>(views[e].recommendedImageRectHeight);
        XrSwapchainCreateInfo ci{XR_TYPE_SWAPCHAIN_CREATE_INFO};
        ci.usageFlags =
            XR_SWAPCHAIN_USAGE_COLOR_ATTACHMENT_BIT | XR_SWAPCHAIN_USAGE_TRANSFER_DST_BIT;
        ci.format = format;
        ci.sampleCount = 1;
        ci.width = views[e].recommendedImageRectWidth;
        ci.height = views[e].recommendedImageRectHeight;
        ci.faceCount = 1;
        ci.arraySize = 1;
        ci.mipCount = 1;
        if (XR_FAILED(r = xrCreateSwapchain(mSession, &ci, &s.handle)))
            return fail(r, "cannot create a swapchain");
        std::uint32_t images = 0;
        xrEnumerateSwapchainImages(s.handle, 0, &images, nullptr);
        s.images.assign(images, XrSwapchainImageOpenGLKHR{XR_TYPE_SWAPCHAIN_IMAGE_OPENGL_KHR});
        xrEnumerateSwapchainImages(s.handle, images, &images,
                                   reinterpret_cast<XrSwapchainImageBaseHeader*>(s.images.data()));
        mEyes[e] = vive->eyes[e];
        mEyes[e].width = s.width;
        mEyes[e].height = s.height;
    }
    return Ok{};
}

void OpenXrHmd::loadVisibilityMask(int eye) {
    if (!mGetVisibilityMask) return;
    XrVisibilityMaskKHR mask{XR_TYPE_VISIBILITY_MASK_KHR};
    const auto get = [&] {
        return mGetVisibilityMask(mSession, XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO,
                                  static_cast<std::uint32_t>(eye),
                                  XR_VISIBILITY_MASK_TYPE_HIDDEN_TRIANGLE_MESH_KHR, &mask);
    };
    if (XR_FAILED(get())) return;
    std::vector<XrVector2f> vertices(mask.vertexCountOutput);
    std::vector<std::uint32_t> indices(mask.indexCountOutput);
    mask.vertexCapacityInput = mask.vertexCountOutput;
    mask.indexCapacityInput = mask.indexCountOutput;
    mask.vertices = vertices.data();
    mask.indices = indices.data();
    if (XR_FAILED(get())) return;
    auto mesh = detail::hiddenAreaFromXrMask(vertices, indices, mViews[eye].fov);
    if (!mesh) {
        logWarn("openxr: visibility mask ignored: " + mesh.error().what);
        return;
    }
    mEyes[eye].hiddenArea = std::move(*mesh);
    mMaskLoaded[eye] = true;
}

bool OpenXrHmd::pollEvents() {
    XrEventDataBuffer event{XR_TYPE_EVENT_DATA_BUFFER};
    while (xrPollEvent(mInstance, &event) == XR_SUCCESS) {
        switch (event.type) {
            case XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED: {
                const auto& e = reinterpret_cast<const XrEventDataSessionStateChanged&>(event);
                const XrSessionState state = e.state;
                if (state == XR_SESSION_STATE_READY) {
                    XrSessionBeginInfo bi{XR_TYPE_SESSION_BEGIN_INFO};
                    bi.primaryViewConfigurationType = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO;
                    mRunning = XR_SUCCEEDED(xrBeginSession(mSession, &bi));
                } else if (state == XR_SESSION_STATE_STOPPING) {
                    xrEndSession(mSession);
                    mRunning = false;
                    if (mExitRequested) mOver = true;
                } else if (state == XR_SESSION_STATE_EXITING ||
                           state == XR_SESSION_STATE_LOSS_PENDING) {
                    mOver = true;
                }
                break;
            }
            case XR_TYPE_EVENT_DATA_INSTANCE_LOSS_PENDING:
                mOver = true;
                break;
            case XR_TYPE_EVENT_DATA_VISIBILITY_MASK_CHANGED_KHR:
                mMaskLoaded = {false, false};
                break;
            default:
                break;
        }
        event = XrEventDataBuffer{XR_TYPE_EVENT_DATA_BUFFER};
    }
    return !mOver;
}

void OpenXrHmd::endFrameWithoutLayers() {
    XrFrameEndInfo ei{XR_TYPE_FRAME_END_INFO};
    ei.displayTime = mFrameState.predictedDisplayTime;
    ei.environmentBlendMode = XR_ENVIRONMENT_BLEND_MODE_OPAQUE;
    xrEndFrame(mSession, &ei);
    mFrameBegun = false;
}

bool OpenXrHmd::requestExit(const char* why) {
    mExitRequested = true;
    mExitDeadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    logInfo(std::string("openxr: ending the session (") + why + ")");
    return mRunning && XR_SUCCEEDED(xrRequestExitSession(mSession));
}

bool OpenXrHmd::waitFrame(FrameInput& out) {
    if (mFrameBegun) endFrameWithoutLayers();
    for (;;) {
        if (!pollEvents()) return false;
        if (!mExitRequested) {
            const bool closed = mWindow && glfwWindowShouldClose(mWindow);
            const bool done = mFrameLimit > 0 && mFrames >= mFrameLimit;
            // Ending cleanly: ask, keep the frame loop going until the runtime says STOPPING,
            // then end the session (pollEvents) and wait for EXITING.
            if ((closed || done) && !requestExit(closed ? "window closed" : "frame limit"))
                return false;
        } else if (std::chrono::steady_clock::now() > mExitDeadline) {
            logWarn("openxr: the runtime did not end the session within 10 s");
            return false;
        }
        if (!mRunning) {
            // A runtime starts the session when the headset is ready (worn, awake); say so
            // once rather than wait in silence.
            const auto now = std::chrono::steady_clock::now();
            if (mWaitingSince == std::chrono::steady_clock::time_point{}) mWaitingSince = now;
            if (!mSaidWaiting && !mExitRequested && now - mWaitingSince > std::chrono::seconds(3)) {
                logInfo(
                    "openxr: waiting for the runtime to start the session (is the headset "
                    "on and awake?)");
                mSaidWaiting = true;
            }
            if (mWindow) glfwPollEvents();
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
            continue;
        }
        mWaitingSince = {};
        XrFrameWaitInfo wi{XR_TYPE_FRAME_WAIT_INFO};
        mFrameState = XrFrameState{XR_TYPE_FRAME_STATE};
        if (XR_FAILED(xrWaitFrame(mSession, &wi, &mFrameState))) return false;
        XrFrameBeginInfo bi{XR_TYPE_FRAME_BEGIN_INFO};
        if (XR_FAILED(xrBeginFrame(mSession, &bi))) return false;
        mFrameBegun = true;
        if (mExitRequested) {  // frames between the request and STOPPING show nothing new
            endFrameWithoutLayers();
            continue;
        }
        break;
    }
    const XrTime t = mFrameState.predictedDisplayTime;
    if (mFrameState.predictedDisplayPeriod > 0)
        mRefreshHz = 1e9 / static_cast<double>(mFrameState.predictedDisplayPeriod);

    out = FrameInput{};
    out.frameIndex = mFrames++;
    out.displayTimeNs = t;
    // Poses the runtime cannot give keep their last value, flagged invalid.
    XrSpaceLocation head{XR_TYPE_SPACE_LOCATION};
    mHead.valid = false;
    if (XR_SUCCEEDED(xrLocateSpace(mViewSpace, mStage, t, &head)))
        mHead = detail::trackedFromXr(head, mHead);
    out.head = mHead;

    // The eyes relative to the head: the renderer composes them with the head pose.
    XrViewLocateInfo li{XR_TYPE_VIEW_LOCATE_INFO};
    li.viewConfigurationType = XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO;
    li.displayTime = t;
    li.space = mViewSpace;
    XrViewState vs{XR_TYPE_VIEW_STATE};
    std::uint32_t n = 0;
    constexpr XrViewStateFlags kViewsValid =
        XR_VIEW_STATE_POSITION_VALID_BIT | XR_VIEW_STATE_ORIENTATION_VALID_BIT;
    if (XR_SUCCEEDED(xrLocateViews(mSession, &li, &vs, 2, &n, mViews.data())) && n == 2 &&
        (vs.viewStateFlags & kViewsValid) == kViewsValid)
        for (int e = 0; e < 2; ++e) {
            mEyes[e].fov = detail::fovFromXr(mViews[e].fov);
            mEyes[e].eyeInHead = detail::poseFromXr(mViews[e].pose);
            if (!mMaskLoaded[e]) loadVisibilityMask(e);
        }
    readControllers(out);
    return true;
}

void OpenXrHmd::readControllers(FrameInput& out) {
    XrActiveActionSet active{mActionSet, XR_NULL_PATH};
    XrActionsSyncInfo si{XR_TYPE_ACTIONS_SYNC_INFO};
    si.countActiveActionSets = 1;
    si.activeActionSets = &active;
    if (XR_FAILED(xrSyncActions(mSession, &si))) {
        for (TrackedPose& c : mControllers) c.valid = false;
        out.controllers = mControllers;
        return;
    }
    for (int h = 0; h < 2; ++h) {
        XrActionStateGetInfo gi{XR_TYPE_ACTION_STATE_GET_INFO};
        gi.subactionPath = mHands[h];
        const auto floatOf = [&](Action a) {
            gi.action = mActions[a];
            XrActionStateFloat s{XR_TYPE_ACTION_STATE_FLOAT};
            return XR_SUCCEEDED(xrGetActionStateFloat(mSession, &gi, &s)) && s.isActive
                       ? s.currentState
                       : 0.0f;
        };
        const auto boolOf = [&](Action a) {
            gi.action = mActions[a];
            XrActionStateBoolean s{XR_TYPE_ACTION_STATE_BOOLEAN};
            return XR_SUCCEEDED(xrGetActionStateBoolean(mSession, &gi, &s)) && s.isActive &&
                   s.currentState;
        };
        ControllerState& b = out.buttons[h];
        b.trigger = std::clamp(floatOf(kTrigger), 0.0f, 1.0f);
        b.grip = floatOf(kGrip) > 0.5f;
        gi.action = mActions[kAxis];
        XrActionStateVector2f v{XR_TYPE_ACTION_STATE_VECTOR2F};
        if (XR_SUCCEEDED(xrGetActionStateVector2f(mSession, &gi, &v)) && v.isActive)
            b.axis = glm::clamp(glm::vec2(v.currentState.x, v.currentState.y), -1.0f, 1.0f);
        b.axisClicked = boolOf(kAxisClick);
        b.axisTouched = boolOf(kAxisTouch) || b.axisClicked;
        b.menu = boolOf(kMenu);
        b.a = boolOf(kA);
        b.b = boolOf(kB);
        XrSpaceLocation loc{XR_TYPE_SPACE_LOCATION};
        mControllers[h].valid = false;
        if (XR_SUCCEEDED(xrLocateSpace(mAimSpaces[h], mStage, out.displayTimeNs, &loc)))
            mControllers[h] = detail::trackedFromXr(loc, mControllers[h]);
        out.controllers[h] = mControllers[h];
    }
}

Status OpenXrHmd::submit(unsigned leftTexture, unsigned rightTexture) {
    if (!mFrameBegun) return Ok{};
    if (!mFrameState.shouldRender) {
        endFrameWithoutLayers();
        return Ok{};
    }
    // The projection views are where the eyes were rendered from: the head pose this frame
    // delivered (the last known one while tracking is lost), in stage space.
    const Pose headPose = mHead.pose;
    std::array<XrCompositionLayerProjectionView, 2> views{};
    const unsigned textures[2] = {leftTexture, rightTexture};
    for (int e = 0; e < 2; ++e) {
        Swapchain& s = mSwapchains[e];
        std::uint32_t index = 0;
        XrSwapchainImageAcquireInfo ai{XR_TYPE_SWAPCHAIN_IMAGE_ACQUIRE_INFO};
        XrResult r = xrAcquireSwapchainImage(s.handle, &ai, &index);
        if (XR_FAILED(r)) return fail(r, "cannot acquire a swapchain image");
        XrSwapchainImageWaitInfo wi{XR_TYPE_SWAPCHAIN_IMAGE_WAIT_INFO};
        wi.timeout = XR_INFINITE_DURATION;
        if (XR_FAILED(r = xrWaitSwapchainImage(s.handle, &wi)))
            return fail(r, "cannot wait for a swapchain image");
        mSwapImage.attach(GL_COLOR_ATTACHMENT0, s.images[index].image);
        if (textures[e] != 0) {
            int tw = 0;
            int th = 0;
            glGetTextureLevelParameteriv(textures[e], 0, GL_TEXTURE_WIDTH, &tw);
            glGetTextureLevelParameteriv(textures[e], 0, GL_TEXTURE_HEIGHT, &th);
            mEyeSource.attach(GL_COLOR_ATTACHMENT0, textures[e]);
            glBlitNamedFramebuffer(mEyeSource.id(), mSwapImage.id(), 0, 0, tw, th, 0, 0, s.width,
                                   s.height, GL_COLOR_BUFFER_BIT, GL_LINEAR);
        }
        XrSwapchainImageReleaseInfo ri{XR_TYPE_SWAPCHAIN_IMAGE_RELEASE_INFO};
        xrReleaseSwapchainImage(s.handle, &ri);

        views[e] = XrCompositionLayerProjectionView{XR_TYPE_COMPOSITION_LAYER_PROJECTION_VIEW};
        views[e].pose = detail::poseToXr(headPose * mEyes[e].eyeInHead);
        views[e].fov = mViews[e].fov;
        views[e].subImage.swapchain = s.handle;
        views[e].subImage.imageRect = {{0, 0}, {s.width, s.height}};
    }
    XrCompositionLayerProjection layer{XR_TYPE_COMPOSITION_LAYER_PROJECTION};
    layer.space = mStage;
    layer.viewCount = 2;
    layer.views = views.data();
    const XrCompositionLayerBaseHeader* layers[1] = {
        reinterpret_cast<const XrCompositionLayerBaseHeader*>(&layer)};
    XrFrameEndInfo ei{XR_TYPE_FRAME_END_INFO};
    ei.displayTime = mFrameState.predictedDisplayTime;
    ei.environmentBlendMode = XR_ENVIRONMENT_BLEND_MODE_OPAQUE;
    ei.layerCount = 1;
    ei.layers = layers;
    mFrameBegun = false;
    const XrResult r = xrEndFrame(mSession, &ei);
    if (XR_FAILED(r)) return fail(r, "xrEndFrame failed");
    mirror(leftTexture);
    return Ok{};
}

void OpenXrHmd::mirror(unsigned leftTexture) {
    if (!mWindow) return;
    mMirror.show(mWindow, &leftTexture, 1);
    glfwPollEvents();
}

}  // namespace

Status probeOpenXrRuntime() {
    XrInstanceCreateInfo ici{XR_TYPE_INSTANCE_CREATE_INFO};
    std::strncpy(ici.applicationInfo.applicationName, "pcvr-probe",
                 XR_MAX_APPLICATION_NAME_SIZE - 1);
    ici.applicationInfo.apiVersion = XR_MAKE_VERSION(1, 0, 0);
    XrInstance instance = XR_NULL_HANDLE;
    const XrResult r = xrCreateInstance(&ici, &instance);
    if (XR_FAILED(r))
        return Error{ErrorKind::MissingRuntime, "", "openxr",
                     openXrMissingRuntimeHelp() + " [" + resultName(XR_NULL_HANDLE, r) + "]"};
    xrDestroyInstance(instance);
    return Ok{};
}

Result<std::unique_ptr<Hmd>> createOpenXrHmd(GLFWwindow* window, const OpenXrOptions& options) {
    auto hmd = std::make_unique<OpenXrHmd>();
    PCVR_TRY(hmd->init(window, options));
    return std::unique_ptr<Hmd>(std::move(hmd));
}

#endif

}  // namespace pcvr::hmd
