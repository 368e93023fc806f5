// pcvr's test OpenXR runtime: the library the Khronos loader loads when XR_RUNTIME_JSON names
// the manifest built beside the tests (pcvr_test_xr_runtime.json). It stands in for Monado's
// simulated headset with its null compositor, which Debian 12 does not package, and behaves as
// that runtime does where it matters to an application:
//   - frames paced at 20 Hz, 320x240 recommended views, an asymmetric field of view per eye;
//   - XR_KHR_opengl_enable (Xlib/GLX), XR_MNDX_egl_enable and XR_KHR_visibility_mask offered;
//   - session states IDLE, READY, then SYNCHRONIZED, VISIBLE, FOCUSED after the first frame;
//   - file descriptor 0 closed when a swapchain is destroyed.
// Unlike a production runtime it is strict: every call is checked against the OpenXR 1.0 rules
// (structure types, call order of the frame loop and of swapchain images, session states,
// interaction profile paths, layer contents) and each breach is both returned as the error the
// specification names and recorded. At xrDestroyInstance it writes a JSON report (frames waited,
// begun and ended, the session's states, what each frame showed, every breach, and per frame
// the head, controller and button truth it served) for the tests to compare with what pcvr saw.
//
// Environment, read at xrCreateInstance:
//   PCVR_TEST_XR_REPORT      where to write the report (nothing written when unset)
//   PCVR_TEST_XR_EXTENSIONS  comma-separated extensions offered (default: all three above)
//   PCVR_TEST_XR_PROFILE     the simulated controllers' interaction profile
//                            (default /interaction_profiles/khr/simple_controller)
//   PCVR_TEST_XR_HZ          refresh rate (default 20)
//   PCVR_TEST_XR_NO_STAGE    set: no stage space (a seated setup)
//   PCVR_TEST_XR_STOP_AT     N: after frame N - 1 the runtime ends the session itself
//   PCVR_TEST_XR_HEAD_LOST   FROM:TO[:orientation]: head tracking lost in frames [FROM, TO)
//                            (position and orientation, or position only); invalid parts NaN

#define XR_USE_PLATFORM_XLIB
#define XR_USE_PLATFORM_EGL
#define XR_USE_GRAPHICS_API_OPENGL
#include <epoxy/egl.h>
#include <epoxy/gl.h>
#include <epoxy/glx.h>
#include <openxr/openxr.h>
#include <openxr/openxr_platform.h>
#include <openxr/openxr_reflection.h>

#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include <time.h>
#include <unistd.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

// The loader's side of the negotiation (loader_interfaces.h, which the SDK does not install).
extern "C" {
enum XrLoaderInterfaceStructs {
    XR_LOADER_INTERFACE_STRUCT_UNINTIALIZED = 0,
    XR_LOADER_INTERFACE_STRUCT_LOADER_INFO,
    XR_LOADER_INTERFACE_STRUCT_API_LAYER_REQUEST,
    XR_LOADER_INTERFACE_STRUCT_RUNTIME_REQUEST,
};
struct XrNegotiateLoaderInfo {
    XrLoaderInterfaceStructs structType;
    uint32_t structVersion;
    size_t structSize;
    uint32_t minInterfaceVersion;
    uint32_t maxInterfaceVersion;
    XrVersion minApiVersion;
    XrVersion maxApiVersion;
};
struct XrNegotiateRuntimeRequest {
    XrLoaderInterfaceStructs structType;
    uint32_t structVersion;
    size_t structSize;
    uint32_t runtimeInterfaceVersion;
    XrVersion runtimeApiVersion;
    PFN_xrGetInstanceProcAddr getInstanceProcAddr;
};
}

namespace {

using nlohmann::json;

constexpr const char* kOpenGl = XR_KHR_OPENGL_ENABLE_EXTENSION_NAME;
constexpr const char* kMndxEgl = "XR_MNDX_egl_enable";
constexpr const char* kMask = XR_KHR_VISIBILITY_MASK_EXTENSION_NAME;
constexpr const char* kSimple = "/interaction_profiles/khr/simple_controller";
constexpr std::uint32_t kViewWidth = 320;
constexpr std::uint32_t kViewHeight = 240;
constexpr std::uint32_t kMaxSize = 2048;
constexpr std::uint32_t kImagesPerSwapchain = 3;
constexpr double kIpd = 0.063;

std::int64_t monotonicNs() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// ---- Objects and handles -------------------------------------------------------------------

enum class Kind { Instance, Session, Space, ActionSet, Action, Swapchain };

struct Object {
    explicit Object(Kind k) : kind(k) {}
    virtual ~Object() = default;
    Kind kind;
};

struct ActionSetObj;

struct ActionObj : Object {
    ActionObj() : Object(Kind::Action) {}
    ActionSetObj* set = nullptr;
    std::string name;
    XrActionType type = XR_ACTION_TYPE_BOOLEAN_INPUT;
    std::vector<XrPath> subactions;
};

struct ActionSetObj : Object {
    ActionSetObj() : Object(Kind::ActionSet) {}
    std::string name;
    bool attached = false;
    std::vector<ActionObj*> actions;
};

struct SessionObj;

struct SpaceObj : Object {
    SpaceObj() : Object(Kind::Space) {}
    SessionObj* session = nullptr;
    XrReferenceSpaceType reference = XR_REFERENCE_SPACE_TYPE_MAX_ENUM;  // or an action space:
    ActionObj* action = nullptr;
    XrPath subaction = XR_NULL_PATH;
    glm::dquat offsetRotation{1, 0, 0, 0};
    glm::dvec3 offsetPosition{0.0};
};

struct SwapchainObj : Object {
    SwapchainObj() : Object(Kind::Swapchain) {}
    SessionObj* session = nullptr;
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    std::uint32_t arraySize = 1;
    std::int64_t format = 0;
    std::array<GLuint, kImagesPerSwapchain> textures{};
    std::deque<std::uint32_t> acquired;  // acquired, oldest first; the front may be waited
    bool frontWaited = false;
    std::uint32_t nextImage = 0;
    std::int64_t lastReleased = -1;
};

struct SessionObj : Object {
    SessionObj() : Object(Kind::Session) {}
    std::string binding;  // "xlib" or "egl"
    XrSessionState state = XR_SESSION_STATE_IDLE;
    bool running = false;
    bool exitRequested = false;
    bool runtimeStopped = false;  // the runtime ended the session on its own
    bool ended = false;
    std::int64_t waits = 0;          // xrWaitFrame calls since xrBeginSession
    std::int64_t waitedFrame = -1;   // the frame xrWaitFrame returned and xrBeginFrame may take
    std::int64_t begunFrame = -1;    // the frame between xrBeginFrame and xrEndFrame
    std::int64_t lastDisplayNs = 0;  // predicted display time of the last waited frame
    std::int64_t begunDisplayNs = 0;
    std::map<std::int64_t, std::int64_t> frameOfDisplay;  // display time -> frame, recent ones
    std::size_t reportBase = 0;  // where this run's frame 0 stands in the report's frames
    std::string profile;         // the interaction profile in use, empty before attaching
    bool actionsSynced = false;
    std::int64_t syncedFrame = -1;
};

std::set<Object*>& live() {
    static std::set<Object*> objects;
    return objects;
}

template <class T>
T* lookup(void* handle, Kind kind) {
    auto* o = static_cast<Object*>(handle);
    if (!o || !live().count(o) || o->kind != kind) return nullptr;
    return static_cast<T*>(o);
}

template <class T, class H>
H handleOf(T* object) {
    live().insert(object);
    return reinterpret_cast<H>(object);
}

void destroyObject(Object* o) {
    live().erase(o);
    delete o;
}

// ---- The runtime's state: one instance at a time ----------------------------------------------

struct Runtime {
    bool instance = false;
    std::set<std::string> offered;
    std::set<std::string> enabled;
    std::string profileOfDevice = kSimple;
    std::int64_t periodNs = 50'000'000;
    std::string reportPath;
    // Frames [headLostFrom, headLostTo) lose head tracking: position (and, unless
    // headKeepsOrientation, orientation) invalid, as when the headset leaves the trackers' view.
    std::int64_t headLostFrom = -1;
    std::int64_t headLostTo = -1;
    bool headKeepsOrientation = false;
    // > 0: at this frame the runtime ends the session itself, as when the user quits from the
    // runtime's own interface (STOPPING without a request, EXITING after xrEndSession).
    std::int64_t stopAtFrame = -1;
    bool noStage = false;  // a seated setup: no stage space
    bool requirementsQueried = false;
    std::int64_t epochNs = 0;
    SessionObj* session = nullptr;
    std::deque<XrEventDataBuffer> events;
    std::vector<std::string> paths;  // XrPath n is paths[n - 1]
    std::map<std::string, XrPath> pathIds;
    std::map<std::string, std::vector<std::pair<ActionObj*, XrPath>>> suggested;
    std::vector<ActionSetObj*> sets;
    json report;
};

Runtime& rt() {
    static Runtime r;
    return r;
}

void resetRuntime() {
    for (Object* o : std::set<Object*>(live())) destroyObject(o);
    rt() = Runtime{};
}

XrResult breach(XrResult r, const std::string& function, const std::string& what) {
    rt().report["violations"].push_back(function + ": " + what);
    std::fprintf(stderr, "pcvr test runtime: %s: %s\n", function.c_str(), what.c_str());
    return r;
}

#define CHECK_TYPE(fn, ptr, t)                                                       \
    do {                                                                             \
        if (!(ptr)) return breach(XR_ERROR_VALIDATION_FAILURE, fn, #ptr " is null"); \
        if ((ptr)->type != (t))                                                      \
            return breach(XR_ERROR_VALIDATION_FAILURE, fn, #ptr "->type is wrong");  \
    } while (0)

const char* stateName(XrSessionState s) {
    switch (s) {
#define PCVR_STATE_NAME(name, value) \
    case name:                       \
        return #name;
        XR_LIST_ENUM_XrSessionState(PCVR_STATE_NAME)
#undef PCVR_STATE_NAME
    }
    return "?";
}

void pushState(SessionObj* s, XrSessionState state) {
    s->state = state;
    XrEventDataBuffer b{XR_TYPE_EVENT_DATA_BUFFER};
    auto& e = reinterpret_cast<XrEventDataSessionStateChanged&>(b);
    e.type = XR_TYPE_EVENT_DATA_SESSION_STATE_CHANGED;
    e.next = nullptr;
    e.session = reinterpret_cast<XrSession>(s);
    e.state = state;
    e.time = monotonicNs();
    rt().events.push_back(b);
    rt().report["states"].push_back(stateName(state));
}

void writeReport() {
    Runtime& r = rt();
    if (r.reportPath.empty()) return;
    const std::string partial = r.reportPath + ".partial";
    {
        std::ofstream out(partial);
        out << r.report.dump(1) << "\n";
    }
    std::rename(partial.c_str(), r.reportPath.c_str());
}

// ---- Paths and interaction profiles ----------------------------------------------------------

bool wellFormedPath(const std::string& p) {
    if (p.size() < 2 || p[0] != '/' || p.back() == '/') return false;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const char c = p[i];
        const bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_' ||
                        c == '.' || c == '/';
        if (!ok) return false;
        if (c == '/' && i + 1 < p.size() && p[i + 1] == '/') return false;
    }
    return true;
}

bool wellFormedName(const char* name, std::size_t max) {
    const std::size_t n = strnlen(name, max);
    if (n == 0 || n == max) return false;
    for (std::size_t i = 0; i < n; ++i) {
        const char c = name[i];
        if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_' || c == '.'))
            return false;
    }
    return true;
}

std::string pathString(XrPath p) {
    if (p == XR_NULL_PATH || p > rt().paths.size()) return "";
    return rt().paths[p - 1];
}

/** The inputs (below /user/hand/<side>/input/) each profile has, per hand. */
const std::vector<std::string>& profileInputs(const std::string& profile, int hand) {
    static const std::map<std::string, std::array<std::vector<std::string>, 2>> table = [] {
        std::map<std::string, std::array<std::vector<std::string>, 2>> t;
        const auto both = [&](const std::string& p, const std::vector<std::string>& in) {
            t[p][0].insert(t[p][0].end(), in.begin(), in.end());
            t[p][1].insert(t[p][1].end(), in.begin(), in.end());
        };
        both(kSimple, {"select/click", "menu/click", "grip/pose", "aim/pose"});
        both("/interaction_profiles/htc/vive_controller",
             {"system/click", "squeeze/click", "menu/click", "trigger/click", "trigger/value",
              "trackpad", "trackpad/x", "trackpad/y", "trackpad/click", "trackpad/touch",
              "grip/pose", "aim/pose"});
        const std::string touch = "/interaction_profiles/oculus/touch_controller";
        t[touch][0] = {"x/click", "x/touch", "y/click", "y/touch", "menu/click"};
        t[touch][1] = {"a/click", "a/touch", "b/click", "b/touch", "system/click"};
        both(touch, {"squeeze/value", "trigger/value", "trigger/touch", "thumbstick",
                     "thumbstick/x", "thumbstick/y", "thumbstick/click", "thumbstick/touch",
                     "thumbrest/touch", "grip/pose", "aim/pose"});
        both("/interaction_profiles/valve/index_controller",
             {"system/click",   "system/touch",  "a/click",          "a/touch",
              "b/click",        "b/touch",       "squeeze/value",    "squeeze/force",
              "trigger/click",  "trigger/value", "trigger/touch",    "thumbstick",
              "thumbstick/x",   "thumbstick/y",  "thumbstick/click", "thumbstick/touch",
              "trackpad",       "trackpad/x",    "trackpad/y",       "trackpad/force",
              "trackpad/touch", "grip/pose",     "aim/pose"});
        return t;
    }();
    static const std::vector<std::string> none;
    auto it = table.find(profile);
    return it == table.end() ? none : it->second[hand];
}

bool knownProfile(const std::string& p) {
    return !profileInputs(p, 0).empty();
}

/** -1 unless the path is /user/hand/left or /user/hand/right. */
int handOfUserPath(const std::string& p) {
    if (p == "/user/hand/left") return 0;
    if (p == "/user/hand/right") return 1;
    return -1;
}

bool endsWith(const std::string& s, const std::string& tail) {
    return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

/** Whether an action of this type may bind to the input (a component or a parent). */
bool typeFits(XrActionType type, const std::string& input) {
    const bool pose = endsWith(input, "/pose");
    const bool parent = input == "trackpad" || input == "thumbstick";
    switch (type) {
        case XR_ACTION_TYPE_POSE_INPUT:
            return pose;
        case XR_ACTION_TYPE_VECTOR2F_INPUT:
            return parent;
        case XR_ACTION_TYPE_BOOLEAN_INPUT:
        case XR_ACTION_TYPE_FLOAT_INPUT:
            // A parent with a click or value component stands for it; x and y are floats.
            return !pose && !parent;
        default:
            return false;
    }
}

// ---- The simulated device ----------------------------------------------------------------------

double secondsSinceEpoch(std::int64_t t) {
    return static_cast<double>(t - rt().epochNs) * 1e-9;
}

/** The head in stage space at time t: standing 1.6 m tall, swaying and turning slowly. */
void headAt(std::int64_t t, glm::dvec3& p, glm::dquat& q) {
    const double s = secondsSinceEpoch(t);
    p = glm::dvec3(0.1 * std::sin(2.0 * M_PI * 0.25 * s), 1.6 + 0.02 * std::sin(2.0 * M_PI * s),
                   -0.05 * s);
    q = glm::angleAxis(0.3 * std::sin(2.0 * M_PI * 0.2 * s), glm::dvec3(0, 1, 0)) *
        glm::angleAxis(-0.1, glm::dvec3(1, 0, 0));
}

/** A controller's aim pose in stage space at time t, held in front of the body. */
void controllerAt(int hand, std::int64_t t, glm::dvec3& p, glm::dquat& q) {
    const double s = secondsSinceEpoch(t);
    const double side = hand == 0 ? -1.0 : 1.0;
    p = glm::dvec3(side * 0.2, 1.2 + 0.05 * std::sin(2.0 * M_PI * 0.5 * s), -0.3 - 0.05 * s);
    q = glm::angleAxis(side * 0.2, glm::dvec3(0, 1, 0)) *
        glm::angleAxis(-0.3 + 0.1 * s, glm::dvec3(1, 0, 0));
}

/** What the simulated hands press at a frame (frames count from xrBeginSession): a scalar per
 *  input component, 0 when released. A scripted sequence so that every control is seen. */
double inputAt(int hand, const std::string& input, std::int64_t frame) {
    const auto during = [&](std::int64_t from, std::int64_t to) {
        return frame >= from && frame < to;
    };
    const bool right = hand == 1;
    if (input == "select/click") return right && during(2, 5) ? 1.0 : 0.0;
    if (input == "trigger/value") {
        if (right && during(2, 5)) return 0.75;
        if (!right && during(5, 6)) return 0.25;
        return 0.0;
    }
    if (input == "trigger/click") return inputAt(hand, "trigger/value", frame) > 0.7 ? 1.0 : 0.0;
    if (input == "trigger/touch") return inputAt(hand, "trigger/value", frame) > 0.0 ? 1.0 : 0.0;
    if (input == "squeeze/value" || input == "squeeze/force")
        return !right && during(3, 6) ? 1.0 : 0.0;
    if (input == "squeeze/click") return inputAt(hand, "squeeze/value", frame) > 0.5 ? 1.0 : 0.0;
    const bool axis = input.rfind("trackpad/", 0) == 0 || input.rfind("thumbstick/", 0) == 0;
    if (axis) {
        const std::string c = input.substr(input.find('/') + 1);
        if (!right || !during(4, 7)) return 0.0;
        if (c == "x") return 0.25;
        if (c == "y") return -0.5;
        if (c == "touch") return 1.0;
        if (c == "click") return during(5, 6) ? 1.0 : 0.0;
        return 0.0;
    }
    if (input == "menu/click") return !right && during(6, 7) ? 1.0 : 0.0;
    if (input == "a/click" || input == "a/touch") return right && during(7, 8) ? 1.0 : 0.0;
    if (input == "b/click" || input == "b/touch") return right && during(8, 9) ? 1.0 : 0.0;
    if (input == "x/click" || input == "x/touch") return !right && during(7, 8) ? 1.0 : 0.0;
    if (input == "y/click" || input == "y/touch") return !right && during(8, 9) ? 1.0 : 0.0;
    return 0.0;
}

/** Field of view of an eye: wider outwards (towards the temple) than inwards, as in headsets. */
XrFovf fovOf(std::uint32_t eye) {
    const float outward = -0.95f;
    const float inward = 0.80f;
    return eye == 0 ? XrFovf{outward, inward, 0.85f, -0.90f}
                    : XrFovf{-inward, -outward, 0.85f, -0.90f};
}

XrPosef toXr(const glm::dvec3& p, const glm::dquat& q) {
    XrPosef out;
    out.position = {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
    out.orientation = {static_cast<float>(q.x), static_cast<float>(q.y), static_cast<float>(q.z),
                       static_cast<float>(q.w)};
    return out;
}

json poseJson(const glm::dvec3& p, const glm::dquat& q) {
    return json::array({p.x, p.y, p.z, q.w, q.x, q.y, q.z});
}

constexpr int kPositionValid = 1;
constexpr int kOrientationValid = 2;
constexpr int kBothValid = kPositionValid | kOrientationValid;

/** The frame whose display time t is (or the latest before it); -1 before the first. */
std::int64_t frameAt(const SessionObj* s, std::int64_t t) {
    const auto after = s->frameOfDisplay.upper_bound(t);
    return after == s->frameOfDisplay.begin() ? -1 : std::prev(after)->second;
}

/** The report's record of a frame of the running session; null when frames are not recorded
 *  (no report asked for: a long session by hand would grow it without end). */
json* reportFrame(const SessionObj* s, std::int64_t frame) {
    json& frames = rt().report["frames"];
    const std::size_t i = s->reportBase + static_cast<std::size_t>(frame);
    return frame >= 0 && i < frames.size() ? &frames[i] : nullptr;
}

/** What of the head is tracked at time t: kBothValid, or less in the lost frames. */
int headValidity(const SessionObj* s, std::int64_t t) {
    const Runtime& r = rt();
    const std::int64_t f = frameAt(s, t);
    if (f < r.headLostFrom || f >= r.headLostTo) return kBothValid;
    return r.headKeepsOrientation ? kOrientationValid : 0;
}

/** The pose of a space in stage space at time t and which of its parts are valid (0: not
 *  located, e.g. an action space with no active controller). */
int spaceInStage(const SpaceObj* s, std::int64_t t, glm::dvec3& p, glm::dquat& q) {
    glm::dvec3 base(0.0);
    glm::dquat rot(1, 0, 0, 0);
    int valid = kBothValid;
    if (s->action) {
        const int hand = handOfUserPath(pathString(s->subaction));
        const SessionObj* session = s->session;
        if (hand < 0 || session->profile.empty() || session->state != XR_SESSION_STATE_FOCUSED)
            return 0;
        controllerAt(hand, t, base, rot);
    } else if (s->reference == XR_REFERENCE_SPACE_TYPE_VIEW) {
        headAt(t, base, rot);
        valid = headValidity(s->session, t);
    } else if (s->reference == XR_REFERENCE_SPACE_TYPE_LOCAL) {
        base = glm::dvec3(0.0, 1.6, 0.0);  // where the head was when the session began
    }
    p = base + rot * s->offsetPosition;
    q = rot * s->offsetRotation;
    return valid;
}

/** Which parts of a's pose in b are valid: both spaces' valid parts, except that two spaces
 *  fixed to the head are always known relative to each other. */
int relativeValidity(const SpaceObj* a, int va, const SpaceObj* b, int vb) {
    const auto onHead = [](const SpaceObj* x) {
        return !x->action && x->reference == XR_REFERENCE_SPACE_TYPE_VIEW;
    };
    if (onHead(a) && onHead(b)) return kBothValid;
    return va & vb;
}

/** a's pose in b's space; the invalid parts are NaN, so that an application using them shows. */
XrPosef relativePose(const glm::dvec3& pa, const glm::dquat& qa, const glm::dvec3& pb,
                     const glm::dquat& qb, int valid) {
    const glm::dquat inv = glm::inverse(qb);
    XrPosef out = toXr(inv * (pa - pb), inv * qa);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    if (!(valid & kPositionValid)) out.position = {nan, nan, nan};
    if (!(valid & kOrientationValid)) out.orientation = {nan, nan, nan, nan};
    return out;
}

/** The two-call idiom for a fixed list: the count, then the values once there is room. */
template <class T, std::size_t N>
XrResult twoCall(const T (&values)[N], uint32_t capacity, uint32_t* count, T* out) {
    if (!count) return XR_ERROR_VALIDATION_FAILURE;
    *count = static_cast<uint32_t>(N);
    if (capacity == 0) return XR_SUCCESS;
    if (capacity < N) return XR_ERROR_SIZE_INSUFFICIENT;
    std::copy(values, values + N, out);
    return XR_SUCCESS;
}

// ---- Instance ----------------------------------------------------------------------------------

XRAPI_ATTR XrResult XRAPI_CALL rtEnumerateInstanceExtensionProperties(
    const char* layerName, uint32_t capacity, uint32_t* count, XrExtensionProperties* props) {
    if (layerName) return XR_ERROR_API_LAYER_NOT_PRESENT;
    if (!count) return XR_ERROR_VALIDATION_FAILURE;
    std::set<std::string> offered = rt().offered;
    if (!rt().instance) {  // before an instance exists, the environment decides
        offered = {kOpenGl, kMndxEgl, kMask};
        if (const char* e = std::getenv("PCVR_TEST_XR_EXTENSIONS")) {
            offered.clear();
            std::string list = e;
            for (std::size_t at = 0; at <= list.size();) {
                const std::size_t comma = std::min(list.find(',', at), list.size());
                if (comma > at) offered.insert(list.substr(at, comma - at));
                at = comma + 1;
            }
        }
        rt().offered = offered;
    }
    *count = static_cast<uint32_t>(offered.size());
    if (capacity == 0) return XR_SUCCESS;
    if (capacity < offered.size()) return XR_ERROR_SIZE_INSUFFICIENT;
    uint32_t i = 0;
    for (const std::string& name : offered) {
        if (props[i].type != XR_TYPE_EXTENSION_PROPERTIES)
            return breach(XR_ERROR_VALIDATION_FAILURE, "xrEnumerateInstanceExtensionProperties",
                          "properties[" + std::to_string(i) + "].type is wrong");
        std::strncpy(props[i].extensionName, name.c_str(), XR_MAX_EXTENSION_NAME_SIZE - 1);
        props[i].extensionVersion = 1;
        ++i;
    }
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtEnumerateApiLayerProperties(uint32_t, uint32_t* count,
                                                             XrApiLayerProperties*) {
    if (!count) return XR_ERROR_VALIDATION_FAILURE;
    *count = 0;
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtCreateInstance(const XrInstanceCreateInfo* info,
                                                XrInstance* instance) {
    const char* fn = "xrCreateInstance";
    CHECK_TYPE(fn, info, XR_TYPE_INSTANCE_CREATE_INFO);
    if (!instance) return breach(XR_ERROR_VALIDATION_FAILURE, fn, "instance is null");
    if (rt().instance) return XR_ERROR_LIMIT_REACHED;
    uint32_t n = 0;
    rtEnumerateInstanceExtensionProperties(nullptr, 0, &n, nullptr);  // reads the environment
    const std::set<std::string> offered = rt().offered;
    resetRuntime();
    Runtime& r = rt();
    r.offered = offered;
    if (strnlen(info->applicationInfo.applicationName, XR_MAX_APPLICATION_NAME_SIZE) == 0)
        return breach(XR_ERROR_NAME_INVALID, fn, "empty application name");
    if (XR_VERSION_MAJOR(info->applicationInfo.apiVersion) != 1)
        return XR_ERROR_API_VERSION_UNSUPPORTED;
    for (uint32_t i = 0; i < info->enabledExtensionCount; ++i) {
        const std::string e = info->enabledExtensionNames[i];
        if (!offered.count(e)) return XR_ERROR_EXTENSION_NOT_PRESENT;
        r.enabled.insert(e);
    }
    if (r.enabled.count(kMndxEgl) && !r.enabled.count(kOpenGl))
        return breach(XR_ERROR_VALIDATION_FAILURE, fn,
                      "XR_MNDX_egl_enable enabled without XR_KHR_opengl_enable");
    if (const char* p = std::getenv("PCVR_TEST_XR_PROFILE")) r.profileOfDevice = p;
    if (const char* hz = std::getenv("PCVR_TEST_XR_HZ"))
        r.periodNs = static_cast<std::int64_t>(1e9 / std::max(1.0, std::atof(hz)));
    if (const char* path = std::getenv("PCVR_TEST_XR_REPORT")) r.reportPath = path;
    if (const char* stop = std::getenv("PCVR_TEST_XR_STOP_AT")) r.stopAtFrame = std::atoll(stop);
    r.noStage = std::getenv("PCVR_TEST_XR_NO_STAGE") != nullptr;
    if (const char* lost = std::getenv("PCVR_TEST_XR_HEAD_LOST")) {
        long long from = -1;
        long long to = -1;
        char mode[16] = {};
        if (std::sscanf(lost, "%lld:%lld:%15s", &from, &to, mode) >= 2) {
            r.headLostFrom = from;
            r.headLostTo = to;
            r.headKeepsOrientation = std::strcmp(mode, "orientation") == 0;
        }
    }
    r.epochNs = monotonicNs();
    r.instance = true;
    r.report = json{{"application", info->applicationInfo.applicationName},
                    {"extensions", std::vector<std::string>(r.enabled.begin(), r.enabled.end())},
                    {"violations", json::array()},
                    {"states", json::array()},
                    {"frames", json::array()},
                    {"frames_waited", 0},
                    {"frames_begun", 0},
                    {"frames_ended", 0},
                    {"frames_with_layers", 0},
                    {"frames_discarded", 0},
                    {"swapchains_created", 0},
                    {"swapchains_destroyed", 0},
                    {"visibility_mask_calls", 0},
                    {"session_created", false},
                    {"session_begun", false},
                    {"exit_requested", false},
                    {"session_ended", false},
                    {"session_destroyed", false},
                    {"period_ns", r.periodNs}};
    *instance = reinterpret_cast<XrInstance>(&rt());
    return XR_SUCCESS;
}

bool validInstance(XrInstance instance) {
    return rt().instance && reinterpret_cast<Runtime*>(instance) == &rt();
}

XRAPI_ATTR XrResult XRAPI_CALL rtDestroyInstance(XrInstance instance) {
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    if (rt().session)
        breach(XR_SUCCESS, "xrDestroyInstance", "the session was not destroyed first");
    writeReport();
    resetRuntime();
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetInstanceProperties(XrInstance instance,
                                                       XrInstanceProperties* props) {
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE("xrGetInstanceProperties", props, XR_TYPE_INSTANCE_PROPERTIES);
    props->runtimeVersion = XR_MAKE_VERSION(0, 1, 0);
    std::strncpy(props->runtimeName, "pcvr test runtime", XR_MAX_RUNTIME_NAME_SIZE - 1);
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtResultToString(XrInstance instance, XrResult value,
                                                char buffer[XR_MAX_RESULT_STRING_SIZE]) {
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    const char* name = nullptr;
    switch (value) {
#define PCVR_RESULT_NAME(n, v) \
    case n:                    \
        name = #n;             \
        break;
        XR_LIST_ENUM_XrResult(PCVR_RESULT_NAME)
#undef PCVR_RESULT_NAME
            default : break;
    }
    std::snprintf(buffer, XR_MAX_RESULT_STRING_SIZE, "%s",
                  name ? name : (value < 0 ? "XR_UNKNOWN_FAILURE" : "XR_UNKNOWN_SUCCESS"));
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtStructureTypeToString(XrInstance instance, XrStructureType value,
                                                       char buffer[XR_MAX_STRUCTURE_NAME_SIZE]) {
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    std::snprintf(buffer, XR_MAX_STRUCTURE_NAME_SIZE, "XR_STRUCTURE_TYPE_%d",
                  static_cast<int>(value));
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtPollEvent(XrInstance instance, XrEventDataBuffer* event) {
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE("xrPollEvent", event, XR_TYPE_EVENT_DATA_BUFFER);
    if (rt().events.empty()) return XR_EVENT_UNAVAILABLE;
    *event = rt().events.front();
    rt().events.pop_front();
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtStringToPath(XrInstance instance, const char* string,
                                              XrPath* path) {
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    if (!string || !path) return XR_ERROR_VALIDATION_FAILURE;
    const std::string s = string;
    if (!wellFormedPath(s))
        return breach(XR_ERROR_PATH_FORMAT_INVALID, "xrStringToPath", "'" + s + "' is malformed");
    Runtime& r = rt();
    auto it = r.pathIds.find(s);
    if (it == r.pathIds.end()) {
        r.paths.push_back(s);
        it = r.pathIds.emplace(s, static_cast<XrPath>(r.paths.size())).first;
    }
    *path = it->second;
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtPathToString(XrInstance instance, XrPath path, uint32_t capacity,
                                              uint32_t* count, char* buffer) {
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    const std::string s = pathString(path);
    if (s.empty()) return XR_ERROR_PATH_INVALID;
    *count = static_cast<uint32_t>(s.size() + 1);
    if (capacity == 0) return XR_SUCCESS;
    if (capacity < *count) return XR_ERROR_SIZE_INSUFFICIENT;
    std::memcpy(buffer, s.c_str(), s.size() + 1);
    return XR_SUCCESS;
}

// ---- System -----------------------------------------------------------------------------------

constexpr XrSystemId kSystem = 1;

XRAPI_ATTR XrResult XRAPI_CALL rtGetSystem(XrInstance instance, const XrSystemGetInfo* info,
                                           XrSystemId* system) {
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE("xrGetSystem", info, XR_TYPE_SYSTEM_GET_INFO);
    if (info->formFactor != XR_FORM_FACTOR_HEAD_MOUNTED_DISPLAY)
        return XR_ERROR_FORM_FACTOR_UNSUPPORTED;
    *system = kSystem;
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetSystemProperties(XrInstance instance, XrSystemId system,
                                                     XrSystemProperties* props) {
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    if (system != kSystem) return XR_ERROR_SYSTEM_INVALID;
    CHECK_TYPE("xrGetSystemProperties", props, XR_TYPE_SYSTEM_PROPERTIES);
    props->systemId = kSystem;
    props->vendorId = 0;
    std::strncpy(props->systemName, "pcvr test HMD", XR_MAX_SYSTEM_NAME_SIZE - 1);
    props->graphicsProperties = {kMaxSize, kMaxSize, 16};
    props->trackingProperties = {XR_TRUE, XR_TRUE};
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtEnumerateViewConfigurations(XrInstance instance, XrSystemId system,
                                                             uint32_t capacity, uint32_t* count,
                                                             XrViewConfigurationType* types) {
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    if (system != kSystem) return XR_ERROR_SYSTEM_INVALID;
    const XrViewConfigurationType all[] = {XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO};
    return twoCall(all, capacity, count, types);
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetViewConfigurationProperties(
    XrInstance instance, XrSystemId system, XrViewConfigurationType type,
    XrViewConfigurationProperties* props) {
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    if (system != kSystem) return XR_ERROR_SYSTEM_INVALID;
    if (type != XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO)
        return XR_ERROR_VIEW_CONFIGURATION_TYPE_UNSUPPORTED;
    CHECK_TYPE("xrGetViewConfigurationProperties", props, XR_TYPE_VIEW_CONFIGURATION_PROPERTIES);
    props->viewConfigurationType = type;
    props->fovMutable = XR_FALSE;
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtEnumerateViewConfigurationViews(XrInstance instance,
                                                                 XrSystemId system,
                                                                 XrViewConfigurationType type,
                                                                 uint32_t capacity, uint32_t* count,
                                                                 XrViewConfigurationView* views) {
    const char* fn = "xrEnumerateViewConfigurationViews";
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    if (system != kSystem) return XR_ERROR_SYSTEM_INVALID;
    if (type != XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO)
        return XR_ERROR_VIEW_CONFIGURATION_TYPE_UNSUPPORTED;
    *count = 2;
    if (capacity == 0) return XR_SUCCESS;
    if (capacity < 2) return XR_ERROR_SIZE_INSUFFICIENT;
    for (int i = 0; i < 2; ++i) {
        CHECK_TYPE(fn, &views[i], XR_TYPE_VIEW_CONFIGURATION_VIEW);
        views[i].recommendedImageRectWidth = kViewWidth;
        views[i].recommendedImageRectHeight = kViewHeight;
        views[i].maxImageRectWidth = kMaxSize;
        views[i].maxImageRectHeight = kMaxSize;
        views[i].recommendedSwapchainSampleCount = 1;
        views[i].maxSwapchainSampleCount = 1;
    }
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtEnumerateEnvironmentBlendModes(XrInstance instance,
                                                                XrSystemId system,
                                                                XrViewConfigurationType,
                                                                uint32_t capacity, uint32_t* count,
                                                                XrEnvironmentBlendMode* modes) {
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    if (system != kSystem) return XR_ERROR_SYSTEM_INVALID;
    const XrEnvironmentBlendMode all[] = {XR_ENVIRONMENT_BLEND_MODE_OPAQUE};
    return twoCall(all, capacity, count, modes);
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetOpenGLGraphicsRequirementsKHR(
    XrInstance instance, XrSystemId system, XrGraphicsRequirementsOpenGLKHR* req) {
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    if (system != kSystem) return XR_ERROR_SYSTEM_INVALID;
    CHECK_TYPE("xrGetOpenGLGraphicsRequirementsKHR", req, XR_TYPE_GRAPHICS_REQUIREMENTS_OPENGL_KHR);
    req->minApiVersionSupported = XR_MAKE_VERSION(4, 5, 0);
    req->maxApiVersionSupported = XR_MAKE_VERSION(4, 6, 0);
    rt().requirementsQueried = true;
    return XR_SUCCESS;
}

// ---- Session ----------------------------------------------------------------------------------

SessionObj* sessionOf(XrSession handle) {
    return lookup<SessionObj>(handle, Kind::Session);
}

XRAPI_ATTR XrResult XRAPI_CALL rtCreateSession(XrInstance instance, const XrSessionCreateInfo* info,
                                               XrSession* session) {
    const char* fn = "xrCreateSession";
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, info, XR_TYPE_SESSION_CREATE_INFO);
    if (info->systemId != kSystem) return XR_ERROR_SYSTEM_INVALID;
    if (!rt().requirementsQueried)
        return breach(XR_ERROR_GRAPHICS_REQUIREMENTS_CALL_MISSING, fn,
                      "xrGetOpenGLGraphicsRequirementsKHR was not called");
    if (rt().session) return XR_ERROR_LIMIT_REACHED;
    std::string binding;
    for (auto* b = static_cast<const XrBaseInStructure*>(info->next); b; b = b->next) {
        if (b->type == XR_TYPE_GRAPHICS_BINDING_OPENGL_XLIB_KHR) {
            const auto* x = reinterpret_cast<const XrGraphicsBindingOpenGLXlibKHR*>(b);
            if (!x->xDisplay || !x->glxContext || !x->glxDrawable)
                return breach(XR_ERROR_GRAPHICS_DEVICE_INVALID, fn, "incomplete Xlib binding");
            if (glXGetCurrentContext() != x->glxContext)
                return breach(XR_ERROR_GRAPHICS_DEVICE_INVALID, fn,
                              "the bound GLX context is not current");
            binding = "xlib";
        } else if (b->type == XR_TYPE_GRAPHICS_BINDING_EGL_MNDX) {
            if (!rt().enabled.count(kMndxEgl))
                return breach(XR_ERROR_VALIDATION_FAILURE, fn,
                              "EGL binding without XR_MNDX_egl_enable enabled");
            const auto* e = reinterpret_cast<const XrGraphicsBindingEGLMNDX*>(b);
            if (!e->getProcAddress || e->display == EGL_NO_DISPLAY || e->context == EGL_NO_CONTEXT)
                return breach(XR_ERROR_GRAPHICS_DEVICE_INVALID, fn, "incomplete EGL binding");
            if (eglGetCurrentContext() != e->context)
                return breach(XR_ERROR_GRAPHICS_DEVICE_INVALID, fn,
                              "the bound EGL context is not current");
            if (!e->getProcAddress("glCreateTextures"))
                return breach(XR_ERROR_GRAPHICS_DEVICE_INVALID, fn,
                              "getProcAddress finds no glCreateTextures");
            binding = "egl";
        }
    }
    if (binding.empty())
        return breach(XR_ERROR_GRAPHICS_DEVICE_INVALID, fn, "no OpenGL graphics binding");
    auto* s = new SessionObj;
    s->binding = binding;
    rt().session = s;
    rt().report["session_created"] = true;
    rt().report["binding"] = binding;
    *session = handleOf<SessionObj, XrSession>(s);
    pushState(s, XR_SESSION_STATE_IDLE);
    pushState(s, XR_SESSION_STATE_READY);
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtDestroySession(XrSession session) {
    SessionObj* s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    // Everything the session made goes with it.
    for (Object* o : std::set<Object*>(live())) {
        if (o->kind == Kind::Space && static_cast<SpaceObj*>(o)->session == s) destroyObject(o);
        if (o->kind == Kind::Swapchain && static_cast<SwapchainObj*>(o)->session == s)
            destroyObject(o);
    }
    rt().report["session_destroyed"] = true;
    rt().report["state_at_destroy"] = stateName(s->state);
    rt().session = nullptr;
    destroyObject(s);
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtBeginSession(XrSession session, const XrSessionBeginInfo* info) {
    const char* fn = "xrBeginSession";
    SessionObj* s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, info, XR_TYPE_SESSION_BEGIN_INFO);
    if (s->running) return breach(XR_ERROR_SESSION_RUNNING, fn, "already running");
    if (s->state != XR_SESSION_STATE_READY)
        return breach(XR_ERROR_SESSION_NOT_READY, fn,
                      std::string("state is ") + stateName(s->state));
    if (info->primaryViewConfigurationType != XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO)
        return XR_ERROR_VIEW_CONFIGURATION_TYPE_UNSUPPORTED;
    s->running = true;
    s->waits = 0;
    s->frameOfDisplay.clear();
    s->reportBase = rt().report["frames"].size();
    rt().report["session_begun"] = true;
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtRequestExitSession(XrSession session) {
    SessionObj* s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    if (!s->running)
        return breach(XR_ERROR_SESSION_NOT_RUNNING, "xrRequestExitSession", "not running");
    s->exitRequested = true;
    rt().report["exit_requested"] = true;
    if (s->state == XR_SESSION_STATE_FOCUSED) pushState(s, XR_SESSION_STATE_VISIBLE);
    if (s->state == XR_SESSION_STATE_VISIBLE) pushState(s, XR_SESSION_STATE_SYNCHRONIZED);
    pushState(s, XR_SESSION_STATE_STOPPING);
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtEndSession(XrSession session) {
    const char* fn = "xrEndSession";
    SessionObj* s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    if (!s->running) return breach(XR_ERROR_SESSION_NOT_RUNNING, fn, "not running");
    if (s->state != XR_SESSION_STATE_STOPPING)
        return breach(XR_ERROR_SESSION_NOT_STOPPING, fn,
                      std::string("state is ") + stateName(s->state));
    s->running = false;
    s->ended = true;
    rt().report["session_ended"] = true;
    pushState(s, XR_SESSION_STATE_IDLE);
    if (s->exitRequested || s->runtimeStopped) pushState(s, XR_SESSION_STATE_EXITING);
    return XR_SUCCESS;
}

// ---- Spaces -------------------------------------------------------------------------------------

XRAPI_ATTR XrResult XRAPI_CALL rtEnumerateReferenceSpaces(XrSession session, uint32_t capacity,
                                                          uint32_t* count,
                                                          XrReferenceSpaceType* spaces) {
    if (!sessionOf(session)) return XR_ERROR_HANDLE_INVALID;
    const XrReferenceSpaceType all[] = {XR_REFERENCE_SPACE_TYPE_VIEW, XR_REFERENCE_SPACE_TYPE_LOCAL,
                                        XR_REFERENCE_SPACE_TYPE_STAGE};
    const XrReferenceSpaceType seated[] = {XR_REFERENCE_SPACE_TYPE_VIEW,
                                           XR_REFERENCE_SPACE_TYPE_LOCAL};
    return rt().noStage ? twoCall(seated, capacity, count, spaces)
                        : twoCall(all, capacity, count, spaces);
}

bool validPose(const XrPosef& p) {
    const double n =
        std::sqrt(p.orientation.x * p.orientation.x + p.orientation.y * p.orientation.y +
                  p.orientation.z * p.orientation.z + p.orientation.w * p.orientation.w);
    return std::abs(n - 1.0) < 1e-3 && std::isfinite(p.position.x) && std::isfinite(p.position.y) &&
           std::isfinite(p.position.z);
}

void setOffset(SpaceObj* s, const XrPosef& p) {
    s->offsetPosition = glm::dvec3(p.position.x, p.position.y, p.position.z);
    s->offsetRotation = glm::normalize(
        glm::dquat(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z));
}

XRAPI_ATTR XrResult XRAPI_CALL rtCreateReferenceSpace(XrSession session,
                                                      const XrReferenceSpaceCreateInfo* info,
                                                      XrSpace* space) {
    const char* fn = "xrCreateReferenceSpace";
    SessionObj* s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, info, XR_TYPE_REFERENCE_SPACE_CREATE_INFO);
    const XrReferenceSpaceType type = info->referenceSpaceType;
    const bool offered = type == XR_REFERENCE_SPACE_TYPE_VIEW ||
                         type == XR_REFERENCE_SPACE_TYPE_LOCAL ||
                         (type == XR_REFERENCE_SPACE_TYPE_STAGE && !rt().noStage);
    if (!offered) return XR_ERROR_REFERENCE_SPACE_UNSUPPORTED;
    if (!validPose(info->poseInReferenceSpace))
        return breach(XR_ERROR_POSE_INVALID, fn, "poseInReferenceSpace is not a unit pose");
    auto* sp = new SpaceObj;
    sp->session = s;
    sp->reference = info->referenceSpaceType;
    setOffset(sp, info->poseInReferenceSpace);
    *space = handleOf<SpaceObj, XrSpace>(sp);
    return XR_SUCCESS;
}

ActionObj* actionOf(XrAction a) {
    return lookup<ActionObj>(a, Kind::Action);
}

XRAPI_ATTR XrResult XRAPI_CALL rtCreateActionSpace(XrSession session,
                                                   const XrActionSpaceCreateInfo* info,
                                                   XrSpace* space) {
    const char* fn = "xrCreateActionSpace";
    SessionObj* s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, info, XR_TYPE_ACTION_SPACE_CREATE_INFO);
    ActionObj* a = actionOf(info->action);
    if (!a) return XR_ERROR_HANDLE_INVALID;
    if (a->type != XR_ACTION_TYPE_POSE_INPUT)
        return breach(XR_ERROR_ACTION_TYPE_MISMATCH, fn, "'" + a->name + "' is not a pose action");
    if (!a->set->attached)
        return breach(XR_ERROR_ACTIONSET_NOT_ATTACHED, fn, "the action set is not attached");
    if (info->subactionPath != XR_NULL_PATH &&
        std::find(a->subactions.begin(), a->subactions.end(), info->subactionPath) ==
            a->subactions.end())
        return breach(XR_ERROR_PATH_UNSUPPORTED, fn, "subaction path not declared on the action");
    if (!validPose(info->poseInActionSpace))
        return breach(XR_ERROR_POSE_INVALID, fn, "poseInActionSpace is not a unit pose");
    auto* sp = new SpaceObj;
    sp->session = s;
    sp->action = a;
    sp->subaction = info->subactionPath;
    setOffset(sp, info->poseInActionSpace);
    *space = handleOf<SpaceObj, XrSpace>(sp);
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtDestroySpace(XrSpace space) {
    auto* sp = lookup<SpaceObj>(space, Kind::Space);
    if (!sp) return XR_ERROR_HANDLE_INVALID;
    destroyObject(sp);
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtLocateSpace(XrSpace space, XrSpace baseSpace, XrTime time,
                                             XrSpaceLocation* location) {
    const char* fn = "xrLocateSpace";
    auto* a = lookup<SpaceObj>(space, Kind::Space);
    auto* b = lookup<SpaceObj>(baseSpace, Kind::Space);
    if (!a || !b) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, location, XR_TYPE_SPACE_LOCATION);
    if (time <= 0) return breach(XR_ERROR_TIME_INVALID, fn, "time <= 0");
    glm::dvec3 pa, pb;
    glm::dquat qa, qb;
    const int valid =
        relativeValidity(a, spaceInStage(a, time, pa, qa), b, spaceInStage(b, time, pb, qb));
    location->pose = relativePose(pa, qa, pb, qb, valid);
    location->locationFlags = 0;
    if (valid & kPositionValid)
        location->locationFlags |=
            XR_SPACE_LOCATION_POSITION_VALID_BIT | XR_SPACE_LOCATION_POSITION_TRACKED_BIT;
    if (valid & kOrientationValid)
        location->locationFlags |=
            XR_SPACE_LOCATION_ORIENTATION_VALID_BIT | XR_SPACE_LOCATION_ORIENTATION_TRACKED_BIT;
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtLocateViews(XrSession session, const XrViewLocateInfo* info,
                                             XrViewState* state, uint32_t capacity, uint32_t* count,
                                             XrView* views) {
    const char* fn = "xrLocateViews";
    SessionObj* s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, info, XR_TYPE_VIEW_LOCATE_INFO);
    CHECK_TYPE(fn, state, XR_TYPE_VIEW_STATE);
    if (info->viewConfigurationType != XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO)
        return XR_ERROR_VIEW_CONFIGURATION_TYPE_UNSUPPORTED;
    auto* base = lookup<SpaceObj>(info->space, Kind::Space);
    if (!base) return XR_ERROR_HANDLE_INVALID;
    if (info->displayTime <= 0) return breach(XR_ERROR_TIME_INVALID, fn, "displayTime <= 0");
    *count = 2;
    if (capacity == 0) return XR_SUCCESS;
    if (capacity < 2) return XR_ERROR_SIZE_INSUFFICIENT;
    // The views ride on the head: located like a space fixed to the view space.
    SpaceObj viewSpace;
    viewSpace.session = s;
    viewSpace.reference = XR_REFERENCE_SPACE_TYPE_VIEW;
    glm::dvec3 head, pb;
    glm::dquat headQ, qb;
    const int valid =
        relativeValidity(&viewSpace, spaceInStage(&viewSpace, info->displayTime, head, headQ), base,
                         spaceInStage(base, info->displayTime, pb, qb));
    for (uint32_t e = 0; e < 2; ++e) {
        CHECK_TYPE(fn, &views[e], XR_TYPE_VIEW);
        const glm::dvec3 eye = head + headQ * glm::dvec3(e == 0 ? -kIpd / 2 : kIpd / 2, 0, 0);
        views[e].pose = relativePose(eye, headQ, pb, qb, valid);
        views[e].fov = fovOf(e);
    }
    state->viewStateFlags = 0;
    if (valid & kPositionValid)
        state->viewStateFlags |=
            XR_VIEW_STATE_POSITION_VALID_BIT | XR_VIEW_STATE_POSITION_TRACKED_BIT;
    if (valid & kOrientationValid)
        state->viewStateFlags |=
            XR_VIEW_STATE_ORIENTATION_VALID_BIT | XR_VIEW_STATE_ORIENTATION_TRACKED_BIT;
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetVisibilityMaskKHR(XrSession session,
                                                      XrViewConfigurationType type, uint32_t eye,
                                                      XrVisibilityMaskTypeKHR maskType,
                                                      XrVisibilityMaskKHR* mask) {
    const char* fn = "xrGetVisibilityMaskKHR";
    if (!sessionOf(session)) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, mask, XR_TYPE_VISIBILITY_MASK_KHR);
    if (type != XR_VIEW_CONFIGURATION_TYPE_PRIMARY_STEREO)
        return XR_ERROR_VIEW_CONFIGURATION_TYPE_UNSUPPORTED;
    if (eye > 1) return breach(XR_ERROR_VALIDATION_FAILURE, fn, "view index > 1");
    rt().report["visibility_mask_calls"] = rt().report["visibility_mask_calls"].get<int>() + 1;
    // Hidden: a triangle in each corner, each leg 30 % of the view, counter-clockwise as seen by
    // the user, on the z = -1 plane (tangents of the angles).
    std::vector<XrVector2f> v;
    std::vector<uint32_t> idx;
    if (maskType == XR_VISIBILITY_MASK_TYPE_HIDDEN_TRIANGLE_MESH_KHR) {
        const XrFovf f = fovOf(eye);
        const float l = std::tan(f.angleLeft), r = std::tan(f.angleRight);
        const float u = std::tan(f.angleUp), d = std::tan(f.angleDown);
        const float w = 0.3f * (r - l), h = 0.3f * (u - d);
        v = {{l, d}, {l + w, d}, {l, d + h}, {r, d}, {r, d + h}, {r - w, d},
             {r, u}, {r - w, u}, {r, u - h}, {l, u}, {l, u - h}, {l + w, u}};
        for (uint32_t i = 0; i < 12; ++i) idx.push_back(i);
    }
    mask->vertexCountOutput = static_cast<uint32_t>(v.size());
    mask->indexCountOutput = static_cast<uint32_t>(idx.size());
    if (mask->vertexCapacityInput == 0 || mask->indexCapacityInput == 0) return XR_SUCCESS;
    if (mask->vertexCapacityInput < v.size() || mask->indexCapacityInput < idx.size())
        return XR_ERROR_SIZE_INSUFFICIENT;
    std::copy(v.begin(), v.end(), mask->vertices);
    std::copy(idx.begin(), idx.end(), mask->indices);
    return XR_SUCCESS;
}

// ---- Swapchains ---------------------------------------------------------------------------------

SwapchainObj* swapchainOf(XrSwapchain h) {
    return lookup<SwapchainObj>(h, Kind::Swapchain);
}

bool contextCurrent() {
    const SessionObj* s = rt().session;
    if (!s) return false;
    return s->binding == "egl" ? eglGetCurrentContext() != EGL_NO_CONTEXT
                               : glXGetCurrentContext() != nullptr;
}

XRAPI_ATTR XrResult XRAPI_CALL rtEnumerateSwapchainFormats(XrSession session, uint32_t capacity,
                                                           uint32_t* count, int64_t* formats) {
    if (!sessionOf(session)) return XR_ERROR_HANDLE_INVALID;
    const int64_t all[] = {GL_SRGB8_ALPHA8, GL_RGBA8, GL_DEPTH_COMPONENT16};
    return twoCall(all, capacity, count, formats);
}

XRAPI_ATTR XrResult XRAPI_CALL rtCreateSwapchain(XrSession session,
                                                 const XrSwapchainCreateInfo* info,
                                                 XrSwapchain* swapchain) {
    const char* fn = "xrCreateSwapchain";
    SessionObj* s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, info, XR_TYPE_SWAPCHAIN_CREATE_INFO);
    if (info->format != GL_SRGB8_ALPHA8 && info->format != GL_RGBA8 &&
        info->format != GL_DEPTH_COMPONENT16)
        return breach(XR_ERROR_SWAPCHAIN_FORMAT_UNSUPPORTED, fn, "format not enumerated");
    if (info->sampleCount != 1 || info->faceCount != 1 || info->mipCount != 1 ||
        info->arraySize < 1 || info->width == 0 || info->height == 0 || info->width > kMaxSize ||
        info->height > kMaxSize)
        return breach(XR_ERROR_FEATURE_UNSUPPORTED, fn, "unsupported size, samples or layout");
    if (!contextCurrent())
        return breach(XR_ERROR_GRAPHICS_DEVICE_INVALID, fn, "no GL context is current");
    auto* sc = new SwapchainObj;
    sc->session = s;
    sc->width = info->width;
    sc->height = info->height;
    sc->arraySize = info->arraySize;
    sc->format = info->format;
    const GLenum target = info->arraySize > 1 ? GL_TEXTURE_2D_ARRAY : GL_TEXTURE_2D;
    glCreateTextures(target, kImagesPerSwapchain, sc->textures.data());
    for (GLuint t : sc->textures) {
        if (info->arraySize > 1)
            glTextureStorage3D(t, 1, static_cast<GLenum>(info->format), info->width, info->height,
                               info->arraySize);
        else
            glTextureStorage2D(t, 1, static_cast<GLenum>(info->format), info->width, info->height);
    }
    rt().report["swapchains_created"] = rt().report["swapchains_created"].get<int>() + 1;
    *swapchain = handleOf<SwapchainObj, XrSwapchain>(sc);
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtDestroySwapchain(XrSwapchain swapchain) {
    SwapchainObj* sc = swapchainOf(swapchain);
    if (!sc) return XR_ERROR_HANDLE_INVALID;
    if (contextCurrent()) glDeleteTextures(kImagesPerSwapchain, sc->textures.data());
    rt().report["swapchains_destroyed"] = rt().report["swapchains_destroyed"].get<int>() + 1;
    destroyObject(sc);
    // What Monado's null compositor does on swapchain teardown: an application that reads
    // stdin afterwards finds it gone.
    ::close(0);
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtEnumerateSwapchainImages(XrSwapchain swapchain, uint32_t capacity,
                                                          uint32_t* count,
                                                          XrSwapchainImageBaseHeader* images) {
    const char* fn = "xrEnumerateSwapchainImages";
    SwapchainObj* sc = swapchainOf(swapchain);
    if (!sc) return XR_ERROR_HANDLE_INVALID;
    *count = kImagesPerSwapchain;
    if (capacity == 0) return XR_SUCCESS;
    if (capacity < kImagesPerSwapchain) return XR_ERROR_SIZE_INSUFFICIENT;
    auto* gl = reinterpret_cast<XrSwapchainImageOpenGLKHR*>(images);
    for (uint32_t i = 0; i < kImagesPerSwapchain; ++i) {
        CHECK_TYPE(fn, &gl[i], XR_TYPE_SWAPCHAIN_IMAGE_OPENGL_KHR);
        gl[i].image = sc->textures[i];
    }
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtAcquireSwapchainImage(XrSwapchain swapchain,
                                                       const XrSwapchainImageAcquireInfo* info,
                                                       uint32_t* index) {
    const char* fn = "xrAcquireSwapchainImage";
    SwapchainObj* sc = swapchainOf(swapchain);
    if (!sc) return XR_ERROR_HANDLE_INVALID;
    if (info) CHECK_TYPE(fn, info, XR_TYPE_SWAPCHAIN_IMAGE_ACQUIRE_INFO);
    if (sc->acquired.size() == kImagesPerSwapchain)
        return breach(XR_ERROR_CALL_ORDER_INVALID, fn, "every image is already acquired");
    *index = sc->nextImage;
    sc->acquired.push_back(sc->nextImage);
    sc->nextImage = (sc->nextImage + 1) % kImagesPerSwapchain;
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtWaitSwapchainImage(XrSwapchain swapchain,
                                                    const XrSwapchainImageWaitInfo* info) {
    const char* fn = "xrWaitSwapchainImage";
    SwapchainObj* sc = swapchainOf(swapchain);
    if (!sc) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, info, XR_TYPE_SWAPCHAIN_IMAGE_WAIT_INFO);
    if (sc->acquired.empty() || sc->frontWaited)
        return breach(XR_ERROR_CALL_ORDER_INVALID, fn, "no acquired image left to wait for");
    sc->frontWaited = true;
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtReleaseSwapchainImage(XrSwapchain swapchain,
                                                       const XrSwapchainImageReleaseInfo* info) {
    const char* fn = "xrReleaseSwapchainImage";
    SwapchainObj* sc = swapchainOf(swapchain);
    if (!sc) return XR_ERROR_HANDLE_INVALID;
    if (info) CHECK_TYPE(fn, info, XR_TYPE_SWAPCHAIN_IMAGE_RELEASE_INFO);
    if (sc->acquired.empty() || !sc->frontWaited)
        return breach(XR_ERROR_CALL_ORDER_INVALID, fn, "the image was not waited for");
    sc->lastReleased = sc->acquired.front();
    sc->acquired.pop_front();
    sc->frontWaited = false;
    return XR_SUCCESS;
}

// ---- Frame loop ---------------------------------------------------------------------------------

XRAPI_ATTR XrResult XRAPI_CALL rtWaitFrame(XrSession session, const XrFrameWaitInfo* info,
                                           XrFrameState* state) {
    const char* fn = "xrWaitFrame";
    SessionObj* s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    if (info) CHECK_TYPE(fn, info, XR_TYPE_FRAME_WAIT_INFO);
    CHECK_TYPE(fn, state, XR_TYPE_FRAME_STATE);
    if (!s->running) return breach(XR_ERROR_SESSION_NOT_RUNNING, fn, "not running");
    if (s->waitedFrame >= 0)
        return breach(XR_ERROR_CALL_ORDER_INVALID, fn,
                      "the previous xrWaitFrame was not followed by xrBeginFrame");
    // Pace like a compositor: the frame is displayed one period after the next refresh.
    const std::int64_t period = rt().periodNs;
    const std::int64_t now = monotonicNs();
    std::int64_t refresh = rt().epochNs + ((now - rt().epochNs) / period + 1) * period;
    struct timespec until {};
    until.tv_sec = static_cast<time_t>(refresh / 1'000'000'000);
    until.tv_nsec = static_cast<long>(refresh % 1'000'000'000);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &until, nullptr);
    const std::int64_t display = std::max(refresh + period, s->lastDisplayNs + period);
    s->lastDisplayNs = display;
    const std::int64_t frame = s->waits++;
    s->waitedFrame = frame;
    s->frameOfDisplay[display] = frame;
    if (s->frameOfDisplay.size() > 256) s->frameOfDisplay.erase(s->frameOfDisplay.begin());
    state->predictedDisplayTime = display;
    state->predictedDisplayPeriod = period;
    state->shouldRender =
        s->state == XR_SESSION_STATE_VISIBLE || s->state == XR_SESSION_STATE_FOCUSED ? XR_TRUE
                                                                                     : XR_FALSE;
    json& r = rt().report;
    r["frames_waited"] = r["frames_waited"].get<int>() + 1;
    if (rt().reportPath.empty()) return XR_SUCCESS;
    glm::dvec3 p;
    glm::dquat q;
    headAt(display, p, q);
    r["frames"].push_back(json{{"frame", frame},
                               {"display_ns", display},
                               {"should_render", state->shouldRender == XR_TRUE},
                               {"state", stateName(s->state)},
                               {"head", poseJson(p, q)},
                               {"head_validity", headValidity(s, display)}});
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtBeginFrame(XrSession session, const XrFrameBeginInfo* info) {
    const char* fn = "xrBeginFrame";
    SessionObj* s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    if (info) CHECK_TYPE(fn, info, XR_TYPE_FRAME_BEGIN_INFO);
    if (!s->running) return breach(XR_ERROR_SESSION_NOT_RUNNING, fn, "not running");
    if (s->waitedFrame < 0)
        return breach(XR_ERROR_CALL_ORDER_INVALID, fn, "no xrWaitFrame before xrBeginFrame");
    const bool discarded = s->begunFrame >= 0;
    s->begunFrame = s->waitedFrame;
    s->begunDisplayNs = s->lastDisplayNs;  // the waited frame is the last one waited
    s->waitedFrame = -1;
    json& r = rt().report;
    r["frames_begun"] = r["frames_begun"].get<int>() + 1;
    if (discarded) {
        r["frames_discarded"] = r["frames_discarded"].get<int>() + 1;
        return XR_FRAME_DISCARDED;
    }
    return XR_SUCCESS;
}

/** Mean RGB (0..255) of an image and the share of its pixels unlike its first pixel. */
json imageSummary(GLuint texture, std::uint32_t w, std::uint32_t h) {
    GLint pack = 0;
    glGetIntegerv(GL_PIXEL_PACK_BUFFER_BINDING, &pack);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    std::vector<unsigned char> px(static_cast<std::size_t>(w) * h * 4);
    glGetTextureImage(texture, 0, GL_RGBA, GL_UNSIGNED_BYTE, static_cast<GLsizei>(px.size()),
                      px.data());
    glBindBuffer(GL_PIXEL_PACK_BUFFER, static_cast<GLuint>(pack));
    double sum[3] = {0, 0, 0};
    std::size_t differing = 0;
    for (std::size_t i = 0; i < px.size(); i += 4) {
        for (int c = 0; c < 3; ++c) sum[c] += px[i + c];
        if (std::memcmp(&px[i], px.data(), 3) != 0) ++differing;
    }
    const double n = static_cast<double>(w) * h;
    return json{{"mean_rgb", {sum[0] / n, sum[1] / n, sum[2] / n}},
                {"differing_fraction", static_cast<double>(differing) / n}};
}

XrResult checkProjectionLayer(SessionObj* s, const XrCompositionLayerProjection* layer,
                              json& shown) {
    const char* fn = "xrEndFrame";
    auto* space = lookup<SpaceObj>(layer->space, Kind::Space);
    if (!space || space->session != s)
        return breach(XR_ERROR_HANDLE_INVALID, fn, "projection layer space is not the session's");
    if (layer->viewCount != 2 || !layer->views)
        return breach(XR_ERROR_VALIDATION_FAILURE, fn, "projection layer needs 2 views");
    for (uint32_t e = 0; e < 2; ++e) {
        const XrCompositionLayerProjectionView& v = layer->views[e];
        if (v.type != XR_TYPE_COMPOSITION_LAYER_PROJECTION_VIEW)
            return breach(XR_ERROR_VALIDATION_FAILURE, fn, "projection view type is wrong");
        SwapchainObj* sc = swapchainOf(v.subImage.swapchain);
        if (!sc || sc->session != s)
            return breach(XR_ERROR_HANDLE_INVALID, fn, "projection view swapchain is invalid");
        if (sc->lastReleased < 0)
            return breach(XR_ERROR_LAYER_INVALID, fn, "swapchain has no released image");
        if (!sc->acquired.empty())
            return breach(XR_ERROR_LAYER_INVALID, fn, "swapchain still has an acquired image");
        const XrRect2Di& r = v.subImage.imageRect;
        if (r.offset.x < 0 || r.offset.y < 0 || r.extent.width <= 0 || r.extent.height <= 0 ||
            static_cast<std::uint32_t>(r.offset.x + r.extent.width) > sc->width ||
            static_cast<std::uint32_t>(r.offset.y + r.extent.height) > sc->height)
            return breach(XR_ERROR_SWAPCHAIN_RECT_INVALID, fn, "image rect outside the swapchain");
        if (v.subImage.imageArrayIndex >= sc->arraySize)
            return breach(XR_ERROR_VALIDATION_FAILURE, fn, "image array index out of range");
        if (!validPose(v.pose))
            return breach(XR_ERROR_POSE_INVALID, fn, "projection view pose is not a unit pose");
        if (!(v.fov.angleLeft < v.fov.angleRight && v.fov.angleDown < v.fov.angleUp))
            return breach(XR_ERROR_VALIDATION_FAILURE, fn, "projection view fov is inverted");
        json eye = imageSummary(sc->textures[static_cast<std::size_t>(sc->lastReleased)], sc->width,
                                sc->height);
        eye["rect"] = {r.offset.x, r.offset.y, r.extent.width, r.extent.height};
        eye["pose"] = {v.pose.position.x,    v.pose.position.y,    v.pose.position.z,
                       v.pose.orientation.w, v.pose.orientation.x, v.pose.orientation.y,
                       v.pose.orientation.z};
        eye["fov"] = {v.fov.angleLeft, v.fov.angleRight, v.fov.angleUp, v.fov.angleDown};
        eye["format"] = sc->format;
        shown.push_back(eye);
    }
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtEndFrame(XrSession session, const XrFrameEndInfo* info) {
    const char* fn = "xrEndFrame";
    SessionObj* s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, info, XR_TYPE_FRAME_END_INFO);
    if (!s->running) return breach(XR_ERROR_SESSION_NOT_RUNNING, fn, "not running");
    if (s->begunFrame < 0)
        return breach(XR_ERROR_CALL_ORDER_INVALID, fn, "no xrBeginFrame before xrEndFrame");
    const std::int64_t frame = s->begunFrame;
    s->begunFrame = -1;
    if (info->displayTime != s->begunDisplayNs)
        return breach(XR_ERROR_TIME_INVALID, fn,
                      "displayTime is not the frame's predicted display time");
    if (info->environmentBlendMode != XR_ENVIRONMENT_BLEND_MODE_OPAQUE)
        return breach(XR_ERROR_ENVIRONMENT_BLEND_MODE_UNSUPPORTED, fn, "blend mode not opaque");
    if (info->layerCount > 16) return breach(XR_ERROR_LAYER_LIMIT_EXCEEDED, fn, "> 16 layers");
    json shown = json::array();
    for (uint32_t i = 0; i < info->layerCount; ++i) {
        const XrCompositionLayerBaseHeader* l = info->layers ? info->layers[i] : nullptr;
        if (!l) return breach(XR_ERROR_LAYER_INVALID, fn, "null layer");
        if (l->type != XR_TYPE_COMPOSITION_LAYER_PROJECTION)
            return breach(XR_ERROR_LAYER_INVALID, fn, "only projection layers are composited");
        const XrResult r = checkProjectionLayer(
            s, reinterpret_cast<const XrCompositionLayerProjection*>(l), shown);
        if (XR_FAILED(r)) return r;
    }
    json& rep = rt().report;
    rep["frames_ended"] = rep["frames_ended"].get<int>() + 1;
    if (info->layerCount > 0) rep["frames_with_layers"] = rep["frames_with_layers"].get<int>() + 1;
    if (json* f = reportFrame(s, frame)) (*f)["shown"] = shown;
    // Like Monado: once the application has run a frame, the session becomes visible and focused.
    if (s->state == XR_SESSION_STATE_READY) {
        pushState(s, XR_SESSION_STATE_SYNCHRONIZED);
        pushState(s, XR_SESSION_STATE_VISIBLE);
        pushState(s, XR_SESSION_STATE_FOCUSED);
    }
    if (frame + 1 == rt().stopAtFrame && !s->exitRequested && !s->runtimeStopped) {
        s->runtimeStopped = true;
        rt().report["runtime_stopped"] = true;
        if (s->state == XR_SESSION_STATE_FOCUSED) pushState(s, XR_SESSION_STATE_VISIBLE);
        if (s->state == XR_SESSION_STATE_VISIBLE) pushState(s, XR_SESSION_STATE_SYNCHRONIZED);
        pushState(s, XR_SESSION_STATE_STOPPING);
    }
    return XR_SUCCESS;
}

// ---- Actions ------------------------------------------------------------------------------------

XRAPI_ATTR XrResult XRAPI_CALL rtCreateActionSet(XrInstance instance,
                                                 const XrActionSetCreateInfo* info,
                                                 XrActionSet* set) {
    const char* fn = "xrCreateActionSet";
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, info, XR_TYPE_ACTION_SET_CREATE_INFO);
    if (!wellFormedName(info->actionSetName, XR_MAX_ACTION_SET_NAME_SIZE))
        return breach(XR_ERROR_PATH_FORMAT_INVALID, fn, "malformed action set name");
    if (strnlen(info->localizedActionSetName, XR_MAX_LOCALIZED_ACTION_SET_NAME_SIZE) == 0)
        return breach(XR_ERROR_LOCALIZED_NAME_INVALID, fn, "empty localized name");
    for (ActionSetObj* other : rt().sets)
        if (other->name == info->actionSetName)
            return breach(XR_ERROR_NAME_DUPLICATED, fn, "duplicate action set name");
    auto* a = new ActionSetObj;
    a->name = info->actionSetName;
    rt().sets.push_back(a);
    *set = handleOf<ActionSetObj, XrActionSet>(a);
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtDestroyActionSet(XrActionSet set) {
    auto* a = lookup<ActionSetObj>(set, Kind::ActionSet);
    if (!a) return XR_ERROR_HANDLE_INVALID;
    for (ActionObj* action : a->actions) destroyObject(action);
    auto& sets = rt().sets;
    sets.erase(std::remove(sets.begin(), sets.end(), a), sets.end());
    destroyObject(a);
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtCreateAction(XrActionSet set, const XrActionCreateInfo* info,
                                              XrAction* action) {
    const char* fn = "xrCreateAction";
    auto* as = lookup<ActionSetObj>(set, Kind::ActionSet);
    if (!as) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, info, XR_TYPE_ACTION_CREATE_INFO);
    if (as->attached) return breach(XR_ERROR_ACTIONSETS_ALREADY_ATTACHED, fn, "set is attached");
    if (!wellFormedName(info->actionName, XR_MAX_ACTION_NAME_SIZE))
        return breach(XR_ERROR_PATH_FORMAT_INVALID, fn, "malformed action name");
    if (strnlen(info->localizedActionName, XR_MAX_LOCALIZED_ACTION_NAME_SIZE) == 0)
        return breach(XR_ERROR_LOCALIZED_NAME_INVALID, fn, "empty localized name");
    for (ActionObj* other : as->actions)
        if (other->name == info->actionName)
            return breach(XR_ERROR_NAME_DUPLICATED, fn, "duplicate action name");
    auto* a = new ActionObj;
    a->set = as;
    a->name = info->actionName;
    a->type = info->actionType;
    for (uint32_t i = 0; i < info->countSubactionPaths; ++i) {
        const XrPath p = info->subactionPaths[i];
        if (handOfUserPath(pathString(p)) < 0 ||
            std::find(a->subactions.begin(), a->subactions.end(), p) != a->subactions.end()) {
            delete a;
            return breach(XR_ERROR_PATH_UNSUPPORTED, fn, "bad or repeated subaction path");
        }
        a->subactions.push_back(p);
    }
    as->actions.push_back(a);
    *action = handleOf<ActionObj, XrAction>(a);
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtDestroyAction(XrAction action) {
    ActionObj* a = actionOf(action);
    if (!a) return XR_ERROR_HANDLE_INVALID;
    auto& list = a->set->actions;
    list.erase(std::remove(list.begin(), list.end(), a), list.end());
    destroyObject(a);
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtSuggestInteractionProfileBindings(
    XrInstance instance, const XrInteractionProfileSuggestedBinding* info) {
    const char* fn = "xrSuggestInteractionProfileBindings";
    if (!validInstance(instance)) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, info, XR_TYPE_INTERACTION_PROFILE_SUGGESTED_BINDING);
    const std::string profile = pathString(info->interactionProfile);
    if (!knownProfile(profile))
        return breach(XR_ERROR_PATH_UNSUPPORTED, fn, "unknown profile '" + profile + "'");
    std::vector<std::pair<ActionObj*, XrPath>> list;
    for (uint32_t i = 0; i < info->countSuggestedBindings; ++i) {
        const XrActionSuggestedBinding& b = info->suggestedBindings[i];
        ActionObj* a = actionOf(b.action);
        if (!a) return XR_ERROR_HANDLE_INVALID;
        if (a->set->attached)
            return breach(XR_ERROR_ACTIONSETS_ALREADY_ATTACHED, fn, "set is attached");
        const std::string path = pathString(b.binding);
        const std::string left = "/user/hand/left/input/";
        const std::string right = "/user/hand/right/input/";
        const int hand = path.rfind(left, 0) == 0 ? 0 : path.rfind(right, 0) == 0 ? 1 : -1;
        const std::string input = hand < 0 ? "" : path.substr((hand == 0 ? left : right).size());
        const auto& inputs = profileInputs(profile, std::max(hand, 0));
        if (hand < 0 || std::find(inputs.begin(), inputs.end(), input) == inputs.end())
            return breach(XR_ERROR_PATH_UNSUPPORTED, fn, profile + " has no input '" + path + "'");
        if (!typeFits(a->type, input))
            return breach(XR_ERROR_PATH_UNSUPPORTED, fn,
                          "action '" + a->name + "' cannot bind to '" + path + "'");
        list.emplace_back(a, b.binding);
    }
    rt().suggested[profile] = list;  // a later suggestion for a profile replaces the earlier
    rt().report["suggested_profiles"].push_back(profile);
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL
rtAttachSessionActionSets(XrSession session, const XrSessionActionSetsAttachInfo* info) {
    const char* fn = "xrAttachSessionActionSets";
    SessionObj* s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, info, XR_TYPE_SESSION_ACTION_SETS_ATTACH_INFO);
    if (!s->profile.empty() || std::any_of(rt().sets.begin(), rt().sets.end(),
                                           [](ActionSetObj* a) { return a->attached; }))
        return breach(XR_ERROR_ACTIONSETS_ALREADY_ATTACHED, fn, "attached twice");
    for (uint32_t i = 0; i < info->countActionSets; ++i) {
        auto* as = lookup<ActionSetObj>(info->actionSets[i], Kind::ActionSet);
        if (!as) return XR_ERROR_HANDLE_INVALID;
        as->attached = true;
    }
    // The simulated controllers use the device's profile when the application suggested
    // bindings for it, else nothing is bound (the controllers stay inactive).
    if (rt().suggested.count(rt().profileOfDevice)) s->profile = rt().profileOfDevice;
    rt().report["profile"] = s->profile;
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtSyncActions(XrSession session, const XrActionsSyncInfo* info) {
    const char* fn = "xrSyncActions";
    SessionObj* s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, info, XR_TYPE_ACTIONS_SYNC_INFO);
    for (uint32_t i = 0; i < info->countActiveActionSets; ++i) {
        auto* as = lookup<ActionSetObj>(info->activeActionSets[i].actionSet, Kind::ActionSet);
        if (!as) return XR_ERROR_HANDLE_INVALID;
        if (!as->attached)
            return breach(XR_ERROR_ACTIONSET_NOT_ATTACHED, fn,
                          "set '" + as->name + "' not attached");
    }
    if (s->state != XR_SESSION_STATE_FOCUSED) {
        s->actionsSynced = false;
        return XR_SESSION_NOT_FOCUSED;
    }
    s->actionsSynced = true;
    s->syncedFrame = s->waits - 1;
    // The truth at this frame, for the tests: the aim poses and every pressed input.
    const std::int64_t frame = s->syncedFrame;
    if (json* f = reportFrame(s, frame)) {
        const std::int64_t t = s->lastDisplayNs;
        json inputs = json::object();
        for (int hand = 0; hand < 2; ++hand) {
            glm::dvec3 p;
            glm::dquat q;
            controllerAt(hand, t, p, q);
            (*f)[hand == 0 ? "left_aim" : "right_aim"] = poseJson(p, q);
            for (const std::string& in : profileInputs(s->profile, hand)) {
                const double v = inputAt(hand, in, frame);
                if (v != 0.0) inputs[(hand == 0 ? "left/" : "right/") + in] = v;
            }
        }
        (*f)["inputs"] = inputs;
    }
    return XR_SUCCESS;
}

/** The action's bound inputs for a hand in the session's profile. */
std::vector<std::string> boundInputs(const SessionObj* s, const ActionObj* a, int hand) {
    std::vector<std::string> out;
    auto it = rt().suggested.find(s->profile);
    if (it == rt().suggested.end()) return out;
    const std::string prefix = hand == 0 ? "/user/hand/left/input/" : "/user/hand/right/input/";
    for (const auto& [action, path] : it->second) {
        const std::string p = pathString(path);
        if (action == a && p.rfind(prefix, 0) == 0) out.push_back(p.substr(prefix.size()));
    }
    return out;
}

/** Checks a state query and finds the hands it covers; null result means ok. */
XrResult queryHands(const char* fn, XrSession session, const XrActionStateGetInfo* info,
                    XrActionType type, SessionObj*& s, ActionObj*& a, std::vector<int>& hands) {
    s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, info, XR_TYPE_ACTION_STATE_GET_INFO);
    a = actionOf(info->action);
    if (!a) return XR_ERROR_HANDLE_INVALID;
    if (a->type != type)
        return breach(XR_ERROR_ACTION_TYPE_MISMATCH, fn, "'" + a->name + "' has another type");
    if (!a->set->attached)
        return breach(XR_ERROR_ACTIONSET_NOT_ATTACHED, fn, "the action set is not attached");
    if (info->subactionPath == XR_NULL_PATH) {
        hands = {0, 1};
    } else {
        if (std::find(a->subactions.begin(), a->subactions.end(), info->subactionPath) ==
            a->subactions.end())
            return breach(XR_ERROR_PATH_UNSUPPORTED, fn,
                          "subaction path not declared on '" + a->name + "'");
        hands = {handOfUserPath(pathString(info->subactionPath))};
    }
    return XR_SUCCESS;
}

/** The value of an input as a scalar; a parent (trackpad) stands for its click. */
double scalarInput(int hand, const std::string& input, std::int64_t frame) {
    if (input == "trackpad" || input == "thumbstick") return inputAt(hand, input + "/click", frame);
    return inputAt(hand, input, frame);
}

/** The state of a value action: checks the query, then folds every input bound to the action
 *  on the hands asked for into the state (isActive once one is bound). */
template <class State, class Fold>
XrResult valueState(const char* fn, XrSession session, const XrActionStateGetInfo* info,
                    XrActionType type, XrStructureType stateType, State* state, Fold fold) {
    SessionObj* s;
    ActionObj* a;
    std::vector<int> hands;
    if (XrResult r = queryHands(fn, session, info, type, s, a, hands); XR_FAILED(r)) return r;
    CHECK_TYPE(fn, state, stateType);
    *state = State{stateType};
    if (!s->actionsSynced) return XR_SUCCESS;
    for (int h : hands)
        for (const std::string& in : boundInputs(s, a, h)) {
            state->isActive = XR_TRUE;
            fold(*state, h, in, s->syncedFrame);
        }
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetActionStateBoolean(XrSession session,
                                                       const XrActionStateGetInfo* info,
                                                       XrActionStateBoolean* state) {
    return valueState(
        "xrGetActionStateBoolean", session, info, XR_ACTION_TYPE_BOOLEAN_INPUT,
        XR_TYPE_ACTION_STATE_BOOLEAN, state,
        [](XrActionStateBoolean& st, int h, const std::string& in, std::int64_t frame) {
            if (scalarInput(h, in, frame) > 0.5) st.currentState = XR_TRUE;
        });
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetActionStateFloat(XrSession session,
                                                     const XrActionStateGetInfo* info,
                                                     XrActionStateFloat* state) {
    return valueState("xrGetActionStateFloat", session, info, XR_ACTION_TYPE_FLOAT_INPUT,
                      XR_TYPE_ACTION_STATE_FLOAT, state,
                      [](XrActionStateFloat& st, int h, const std::string& in, std::int64_t frame) {
                          st.currentState = std::max(st.currentState,
                                                     static_cast<float>(scalarInput(h, in, frame)));
                      });
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetActionStateVector2f(XrSession session,
                                                        const XrActionStateGetInfo* info,
                                                        XrActionStateVector2f* state) {
    return valueState(
        "xrGetActionStateVector2f", session, info, XR_ACTION_TYPE_VECTOR2F_INPUT,
        XR_TYPE_ACTION_STATE_VECTOR2F, state,
        [](XrActionStateVector2f& st, int h, const std::string& in, std::int64_t frame) {
            // The largest deflection of the bound sticks or pads wins.
            const float x = static_cast<float>(inputAt(h, in + "/x", frame));
            const float y = static_cast<float>(inputAt(h, in + "/y", frame));
            const XrVector2f& c = st.currentState;
            if (x * x + y * y > c.x * c.x + c.y * c.y) st.currentState = {x, y};
        });
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetActionStatePose(XrSession session,
                                                    const XrActionStateGetInfo* info,
                                                    XrActionStatePose* state) {
    const char* fn = "xrGetActionStatePose";
    SessionObj* s;
    ActionObj* a;
    std::vector<int> hands;
    if (XrResult r = queryHands(fn, session, info, XR_ACTION_TYPE_POSE_INPUT, s, a, hands);
        XR_FAILED(r))
        return r;
    CHECK_TYPE(fn, state, XR_TYPE_ACTION_STATE_POSE);
    state->isActive = XR_FALSE;
    if (!s->actionsSynced) return XR_SUCCESS;
    for (int h : hands)
        if (!boundInputs(s, a, h).empty()) state->isActive = XR_TRUE;
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtGetCurrentInteractionProfile(XrSession session, XrPath topLevel,
                                                              XrInteractionProfileState* state) {
    const char* fn = "xrGetCurrentInteractionProfile";
    SessionObj* s = sessionOf(session);
    if (!s) return XR_ERROR_HANDLE_INVALID;
    CHECK_TYPE(fn, state, XR_TYPE_INTERACTION_PROFILE_STATE);
    if (handOfUserPath(pathString(topLevel)) < 0)
        return breach(XR_ERROR_PATH_UNSUPPORTED, fn, "not a hand path");
    state->interactionProfile = XR_NULL_PATH;
    if (!s->profile.empty())
        rtStringToPath(reinterpret_cast<XrInstance>(&rt()), s->profile.c_str(),
                       &state->interactionProfile);
    return XR_SUCCESS;
}

XRAPI_ATTR XrResult XRAPI_CALL rtApplyHapticFeedback(XrSession session, const XrHapticActionInfo*,
                                                     const XrHapticBaseHeader*) {
    return sessionOf(session) ? XR_SUCCESS : XR_ERROR_HANDLE_INVALID;
}

XRAPI_ATTR XrResult XRAPI_CALL rtStopHapticFeedback(XrSession session, const XrHapticActionInfo*) {
    return sessionOf(session) ? XR_SUCCESS : XR_ERROR_HANDLE_INVALID;
}

// ---- Dispatch -----------------------------------------------------------------------------------

XRAPI_ATTR XrResult XRAPI_CALL rtGetInstanceProcAddr(XrInstance instance, const char* name,
                                                     PFN_xrVoidFunction* function) {
    if (!name || !function) return XR_ERROR_VALIDATION_FAILURE;
    *function = nullptr;
    struct Entry {
        const char* name;
        PFN_xrVoidFunction fn;
        const char* extension;  // null for core
    };
#define PCVR_ENTRY(n, ext) \
    { "xr" #n, reinterpret_cast<PFN_xrVoidFunction>(rt##n), ext }
    static const Entry entries[] = {
        PCVR_ENTRY(GetInstanceProcAddr, nullptr),
        PCVR_ENTRY(EnumerateInstanceExtensionProperties, nullptr),
        PCVR_ENTRY(EnumerateApiLayerProperties, nullptr),
        PCVR_ENTRY(CreateInstance, nullptr),
        PCVR_ENTRY(DestroyInstance, nullptr),
        PCVR_ENTRY(GetInstanceProperties, nullptr),
        PCVR_ENTRY(ResultToString, nullptr),
        PCVR_ENTRY(StructureTypeToString, nullptr),
        PCVR_ENTRY(PollEvent, nullptr),
        PCVR_ENTRY(StringToPath, nullptr),
        PCVR_ENTRY(PathToString, nullptr),
        PCVR_ENTRY(GetSystem, nullptr),
        PCVR_ENTRY(GetSystemProperties, nullptr),
        PCVR_ENTRY(EnumerateViewConfigurations, nullptr),
        PCVR_ENTRY(GetViewConfigurationProperties, nullptr),
        PCVR_ENTRY(EnumerateViewConfigurationViews, nullptr),
        PCVR_ENTRY(EnumerateEnvironmentBlendModes, nullptr),
        PCVR_ENTRY(CreateSession, nullptr),
        PCVR_ENTRY(DestroySession, nullptr),
        PCVR_ENTRY(BeginSession, nullptr),
        PCVR_ENTRY(EndSession, nullptr),
        PCVR_ENTRY(RequestExitSession, nullptr),
        PCVR_ENTRY(EnumerateReferenceSpaces, nullptr),
        PCVR_ENTRY(CreateReferenceSpace, nullptr),
        PCVR_ENTRY(CreateActionSpace, nullptr),
        PCVR_ENTRY(DestroySpace, nullptr),
        PCVR_ENTRY(LocateSpace, nullptr),
        PCVR_ENTRY(LocateViews, nullptr),
        PCVR_ENTRY(EnumerateSwapchainFormats, nullptr),
        PCVR_ENTRY(CreateSwapchain, nullptr),
        PCVR_ENTRY(DestroySwapchain, nullptr),
        PCVR_ENTRY(EnumerateSwapchainImages, nullptr),
        PCVR_ENTRY(AcquireSwapchainImage, nullptr),
        PCVR_ENTRY(WaitSwapchainImage, nullptr),
        PCVR_ENTRY(ReleaseSwapchainImage, nullptr),
        PCVR_ENTRY(WaitFrame, nullptr),
        PCVR_ENTRY(BeginFrame, nullptr),
        PCVR_ENTRY(EndFrame, nullptr),
        PCVR_ENTRY(CreateActionSet, nullptr),
        PCVR_ENTRY(DestroyActionSet, nullptr),
        PCVR_ENTRY(CreateAction, nullptr),
        PCVR_ENTRY(DestroyAction, nullptr),
        PCVR_ENTRY(SuggestInteractionProfileBindings, nullptr),
        PCVR_ENTRY(AttachSessionActionSets, nullptr),
        PCVR_ENTRY(SyncActions, nullptr),
        PCVR_ENTRY(GetActionStateBoolean, nullptr),
        PCVR_ENTRY(GetActionStateFloat, nullptr),
        PCVR_ENTRY(GetActionStateVector2f, nullptr),
        PCVR_ENTRY(GetActionStatePose, nullptr),
        PCVR_ENTRY(GetCurrentInteractionProfile, nullptr),
        PCVR_ENTRY(ApplyHapticFeedback, nullptr),
        PCVR_ENTRY(StopHapticFeedback, nullptr),
        PCVR_ENTRY(GetOpenGLGraphicsRequirementsKHR, kOpenGl),
        PCVR_ENTRY(GetVisibilityMaskKHR, kMask),
    };
#undef PCVR_ENTRY
    const std::string n = name;
    if (instance == XR_NULL_HANDLE) {
        // Before an instance only these may be asked for.
        if (n != "xrEnumerateInstanceExtensionProperties" && n != "xrCreateInstance" &&
            n != "xrEnumerateApiLayerProperties" && n != "xrGetInstanceProcAddr")
            return XR_ERROR_HANDLE_INVALID;
    } else if (!validInstance(instance)) {
        return XR_ERROR_HANDLE_INVALID;
    }
    for (const Entry& e : entries) {
        if (n != e.name) continue;
        if (e.extension && !rt().enabled.count(e.extension)) return XR_ERROR_FUNCTION_UNSUPPORTED;
        *function = e.fn;
        return XR_SUCCESS;
    }
    return XR_ERROR_FUNCTION_UNSUPPORTED;
}

}  // namespace

extern "C" __attribute__((visibility("default"))) XrResult xrNegotiateLoaderRuntimeInterface(
    const XrNegotiateLoaderInfo* loaderInfo, XrNegotiateRuntimeRequest* request) {
    if (!loaderInfo || !request ||
        loaderInfo->structType != XR_LOADER_INTERFACE_STRUCT_LOADER_INFO ||
        loaderInfo->structSize != sizeof(XrNegotiateLoaderInfo) ||
        request->structType != XR_LOADER_INTERFACE_STRUCT_RUNTIME_REQUEST ||
        request->structSize != sizeof(XrNegotiateRuntimeRequest) ||
        loaderInfo->minInterfaceVersion > 1 || loaderInfo->maxInterfaceVersion < 1)
        return XR_ERROR_INITIALIZATION_FAILED;
    request->runtimeInterfaceVersion = 1;
    request->runtimeApiVersion = XR_CURRENT_API_VERSION;
    request->getInstanceProcAddr = rtGetInstanceProcAddr;
    return XR_SUCCESS;
}
