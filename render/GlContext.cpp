#include "render/GlContext.h"

#include "core/Log.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <cstdio>
#include <map>
#include <mutex>
#include <string_view>

namespace pcvr::render {

namespace {

struct EglHandles {
    EGLDisplay display = EGL_NO_DISPLAY;
    EGLContext context = EGL_NO_CONTEXT;
    EGLSurface surface = EGL_NO_SURFACE;
};

// eglTerminate ends a display for every context on it, and one process may hold several contexts
// on the same display (tests, an app with a mirror), so displays are reference-counted here.
std::mutex gDisplayMutex;
std::map<EGLDisplay, int> gDisplayRefs;

bool acquireDisplay(EGLDisplay display) {
    std::lock_guard lock(gDisplayMutex);
    int& refs = gDisplayRefs[display];
    if (refs == 0) {
        EGLint major = 0;
        EGLint minor = 0;
        if (!eglInitialize(display, &major, &minor)) {
            gDisplayRefs.erase(display);
            return false;
        }
    }
    ++refs;
    return true;
}

void releaseDisplay(EGLDisplay display) {
    std::lock_guard lock(gDisplayMutex);
    auto it = gDisplayRefs.find(display);
    if (it == gDisplayRefs.end()) return;
    if (--it->second == 0) {
        eglTerminate(display);
        gDisplayRefs.erase(it);
    }
}

// GLFW has one global state; the last window to go terminates it.
std::mutex gGlfwMutex;
int gGlfwRefs = 0;
std::string gGlfwLastError;

void glfwErrorCallback(int code, const char* description) {
    gGlfwLastError = "GLFW error " + std::to_string(code) + ": " + (description ? description : "");
}

bool acquireGlfw() {
    std::lock_guard lock(gGlfwMutex);
    if (gGlfwRefs == 0) {
        glfwSetErrorCallback(glfwErrorCallback);
        if (!glfwInit()) return false;
    }
    ++gGlfwRefs;
    return true;
}

void releaseGlfw() {
    std::lock_guard lock(gGlfwMutex);
    if (gGlfwRefs > 0 && --gGlfwRefs == 0) glfwTerminate();
}

bool hasToken(const char* list, std::string_view name) {
    if (!list) return false;
    std::string_view rest(list);
    while (!rest.empty()) {
        const std::size_t end = rest.find(' ');
        if (rest.substr(0, end) == name) return true;
        if (end == std::string_view::npos) break;
        rest.remove_prefix(end + 1);
    }
    return false;
}

std::string eglErrorText() {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "EGL error 0x%04x", static_cast<unsigned>(eglGetError()));
    return buffer;
}

Error missingRuntime(std::string what) {
    return Error{ErrorKind::MissingRuntime, "OpenGL", "", std::move(what)};
}

void GLAPIENTRY debugCallback(GLenum source, GLenum type, GLuint /*id*/, GLenum severity,
                              GLsizei /*length*/, const GLchar* message, const void* user) {
    static_cast<GlContext*>(const_cast<void*>(user))
        ->onDebugMessage(source, type, severity, message);
}

// Tries one EGL display: config, GL 4.5 core context, drawable (none when the display supports
// surfaceless contexts, else a 1x1 pbuffer), made current. On failure everything is released.
bool tryEglDisplay(EGLDisplay display, bool debug, EglHandles& out, std::string& why) {
    if (display == EGL_NO_DISPLAY) {
        why = "no display (" + eglErrorText() + ")";
        return false;
    }
    if (!acquireDisplay(display)) {
        why = "eglInitialize failed (" + eglErrorText() + ")";
        return false;
    }
    const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
    const bool surfaceless = hasToken(extensions, "EGL_KHR_surfaceless_context");
    if (!eglBindAPI(EGL_OPENGL_API)) {
        why = "no desktop OpenGL on this display";
        releaseDisplay(display);
        return false;
    }
    const EGLint configAttribs[] = {EGL_SURFACE_TYPE, surfaceless ? EGL_DONT_CARE : EGL_PBUFFER_BIT,
                                    EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint configCount = 0;
    if (!eglChooseConfig(display, configAttribs, &config, 1, &configCount) || configCount < 1) {
        if (surfaceless && hasToken(extensions, "EGL_KHR_no_config_context")) {
            config = EGL_NO_CONFIG_KHR;
        } else {
            why = "no OpenGL config";
            releaseDisplay(display);
            return false;
        }
    }
    EGLContext context = EGL_NO_CONTEXT;
    // A driver may refuse a debug context while offering a plain one: try debug first, then plain.
    for (bool withDebug : {debug, false}) {
        const EGLint contextAttribs[] = {EGL_CONTEXT_MAJOR_VERSION_KHR,
                                         4,
                                         EGL_CONTEXT_MINOR_VERSION_KHR,
                                         5,
                                         EGL_CONTEXT_OPENGL_PROFILE_MASK_KHR,
                                         EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT_KHR,
                                         EGL_CONTEXT_FLAGS_KHR,
                                         withDebug ? EGL_CONTEXT_OPENGL_DEBUG_BIT_KHR : 0,
                                         EGL_NONE};
        context = eglCreateContext(display, config, EGL_NO_CONTEXT, contextAttribs);
        if (context != EGL_NO_CONTEXT || !withDebug) break;
    }
    if (context == EGL_NO_CONTEXT) {
        why = "no OpenGL 4.5 core context (" + eglErrorText() + ")";
        releaseDisplay(display);
        return false;
    }
    EGLSurface surface = EGL_NO_SURFACE;
    if (!surfaceless) {
        const EGLint pbufferAttribs[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
        surface = eglCreatePbufferSurface(display, config, pbufferAttribs);
        if (surface == EGL_NO_SURFACE) {
            why = "no pbuffer (" + eglErrorText() + ")";
            eglDestroyContext(display, context);
            releaseDisplay(display);
            return false;
        }
    }
    if (!eglMakeCurrent(display, surface, surface, context)) {
        why = "eglMakeCurrent failed (" + eglErrorText() + ")";
        if (surface != EGL_NO_SURFACE) eglDestroySurface(display, surface);
        eglDestroyContext(display, context);
        releaseDisplay(display);
        return false;
    }
    out.display = display;
    out.context = context;
    out.surface = surface;
    return true;
}

}  // namespace

struct GlContext::Egl : EglHandles {};

Result<std::unique_ptr<GlContext>> GlContext::createHeadless(const ContextOptions& options) {
    std::unique_ptr<GlContext> ctx(new GlContext());
    ctx->mEgl = std::make_unique<Egl>();
    std::string tried;
    auto note = [&tried](const std::string& platform, const std::string& why) {
        tried += (tried.empty() ? "" : "; ") + platform + ": " + why;
    };
    // Each candidate display must give GL 4.5 core; one that gives less (an old driver behind a
    // device) is released and the next one is tried.
    auto attempt = [&](EGLDisplay display, const char* platform) -> bool {
        std::string why;
        if (!tryEglDisplay(display, options.debug, *ctx->mEgl, why)) {
            note(platform, why);
            return false;
        }
        ctx->mPlatform = platform;
        const Status setup = ctx->finishSetup(options);
        if (setup.ok()) return true;
        note(platform, setup.error().what);
        ctx->destroy();
        ctx->mEgl = std::make_unique<Egl>();
        return false;
    };

    const char* clientExtensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (hasToken(clientExtensions, "EGL_EXT_device_enumeration") &&
        hasToken(clientExtensions, "EGL_EXT_platform_device")) {
        EGLDeviceEXT devices[16];
        EGLint deviceCount = 0;
        if (eglQueryDevicesEXT(16, devices, &deviceCount)) {
            for (EGLint i = 0; i < deviceCount; ++i) {
                EGLDisplay display =
                    eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
                if (attempt(display, "egl-device")) return ctx;
            }
        } else {
            note("egl-device", "eglQueryDevicesEXT failed (" + eglErrorText() + ")");
        }
    }
    if (hasToken(clientExtensions, "EGL_MESA_platform_surfaceless")) {
        EGLDisplay display =
            eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        if (attempt(display, "egl-surfaceless")) return ctx;
    }
    if (attempt(eglGetDisplay(EGL_DEFAULT_DISPLAY), "egl-pbuffer")) return ctx;
    return missingRuntime("no headless OpenGL 4.5 core context (" + tried + ")");
}

Result<std::unique_ptr<GlContext>> GlContext::createWindow(int width, int height,
                                                           const std::string& title,
                                                           const ContextOptions& options) {
    if (width <= 0 || height <= 0)
        return Error{ErrorKind::Other, "window", "", "size must be positive"};
    if (!acquireGlfw()) return missingRuntime("GLFW cannot start (" + gGlfwLastError + ")");
    glfwDefaultWindowHints();
    glfwWindowHint(GLFW_CLIENT_API, GLFW_OPENGL_API);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_OPENGL_DEBUG_CONTEXT, options.debug ? GLFW_TRUE : GLFW_FALSE);
    GLFWwindow* window = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
    if (!window) {
        const std::string why = gGlfwLastError;
        releaseGlfw();
        return missingRuntime("no window with an OpenGL 4.5 core context (" + why + ")");
    }
    std::unique_ptr<GlContext> ctx(new GlContext());
    ctx->mWindow = window;
    ctx->mPlatform = "glfw";
    glfwMakeContextCurrent(window);
    PCVR_TRY(ctx->finishSetup(options));
    return ctx;
}

Status GlContext::finishSetup(const ContextOptions& options) {
    // epoxy reports the version of whatever context is current, which is this one.
    const int version = epoxy_gl_version();
    GLint profile = 0;
    if (version >= 32) glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &profile);
    const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    mRenderer = renderer ? renderer : "";
    if (version < 45 || !(profile & GL_CONTEXT_CORE_PROFILE_BIT)) {
        return missingRuntime("OpenGL 4.5 core is required; " + mRenderer + " gives " +
                              std::to_string(version / 10) + "." + std::to_string(version % 10) +
                              ((profile & GL_CONTEXT_CORE_PROFILE_BIT) ? " core" : ""));
    }
    if (options.debug && epoxy_has_gl_extension("GL_KHR_debug")) {
        glEnable(GL_DEBUG_OUTPUT);
        // Synchronous so that an error is reported inside the call that caused it (and inside
        // the test that made that call).
        glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
        glDebugMessageCallback(debugCallback, this);
        glDebugMessageControl(GL_DONT_CARE, GL_DONT_CARE, GL_DONT_CARE, 0, nullptr, GL_TRUE);
        glDebugMessageControl(GL_DONT_CARE, GL_DEBUG_TYPE_PUSH_GROUP, GL_DONT_CARE, 0, nullptr,
                              GL_FALSE);
        glDebugMessageControl(GL_DONT_CARE, GL_DEBUG_TYPE_POP_GROUP, GL_DONT_CARE, 0, nullptr,
                              GL_FALSE);
        mDebugOutput = true;
    }
    return Ok{};
}

void GlContext::onDebugMessage(unsigned source, unsigned type, unsigned severity,
                               const char* message) {
    const std::string text = message ? message : "";
    // A shader that fails to compile is reported by Program through its Error (with the whole
    // info log); some drivers also send each line here as an error, which would count twice.
    if (source == GL_DEBUG_SOURCE_SHADER_COMPILER) {
        logDebug("GL shader compiler: " + text);
    } else if (type == GL_DEBUG_TYPE_ERROR || severity == GL_DEBUG_SEVERITY_HIGH) {
        logError("GL: " + text);
        ++mErrorCount;
        if (mErrors.size() < kMaxKeptErrors) mErrors.push_back(text);
    } else if (severity != GL_DEBUG_SEVERITY_NOTIFICATION) {
        logWarn("GL: " + text);
    } else {
        logDebug("GL: " + text);
    }
}

std::vector<std::string> GlContext::takeDebugErrors() {
    std::vector<std::string> out;
    out.swap(mErrors);
    return out;
}

Status GlContext::makeCurrent() {
    if (mWindow) {
        glfwMakeContextCurrent(mWindow);
        return Ok{};
    }
    if (!eglMakeCurrent(mEgl->display, mEgl->surface, mEgl->surface, mEgl->context))
        return Error{ErrorKind::Other, "OpenGL", "",
                     "eglMakeCurrent failed (" + eglErrorText() + ")"};
    return Ok{};
}

void GlContext::swapBuffers() {
    if (mWindow) glfwSwapBuffers(mWindow);
}

void GlContext::destroy() {
    // The callback points at this object; unhook it while the context may still be used by a
    // pending destroy (EGL defers destruction of a context current elsewhere).
    const bool current = mWindow ? glfwGetCurrentContext() == mWindow
                                 : (mEgl && eglGetCurrentContext() == mEgl->context);
    if (mDebugOutput && current) glDebugMessageCallback(nullptr, nullptr);
    mDebugOutput = false;
    if (mWindow) {
        glfwDestroyWindow(mWindow);
        mWindow = nullptr;
        releaseGlfw();
    }
    if (mEgl && mEgl->context != EGL_NO_CONTEXT) {
        if (eglGetCurrentContext() == mEgl->context)
            eglMakeCurrent(mEgl->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(mEgl->display, mEgl->context);
        if (mEgl->surface != EGL_NO_SURFACE) eglDestroySurface(mEgl->display, mEgl->surface);
        releaseDisplay(mEgl->display);
        *mEgl = Egl{EglHandles{}};
    }
}

GlContext::~GlContext() {
    destroy();
}

}  // namespace pcvr::render
