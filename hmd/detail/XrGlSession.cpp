#ifdef PCVR_HAVE_OPENXR

#include "hmd/detail/XrGlSession.h"

#include <epoxy/egl.h>
#include <epoxy/glx.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#define XR_USE_PLATFORM_XLIB
#define XR_USE_PLATFORM_EGL
#define XR_USE_GRAPHICS_API_OPENGL
#include <openxr/openxr_platform.h>

// GLFW's native accessors, declared here rather than through glfw3native.h, whose GL/glx.h
// would clash with epoxy's.
extern "C" {
Display* glfwGetX11Display(void);
GLXContext glfwGetGLXContext(GLFWwindow* window);
GLXWindow glfwGetGLXWindow(GLFWwindow* window);
}

namespace pcvr::hmd::detail {

XrResult createGlSession(XrInstance instance, XrSystemId system, GLFWwindow* window,
                         bool eglEnabled, XrSession* session, std::string& binding,
                         std::string& why) {
    XrSessionCreateInfo info{XR_TYPE_SESSION_CREATE_INFO};
    info.systemId = system;

    // An EGL context is current when the window was made through EGL (Wayland, or GLFW told
    // to) or when there is no window at all (a headless EGL context); else the window's is GLX.
    const EGLContext eglContext = eglEnabled ? eglGetCurrentContext() : EGL_NO_CONTEXT;
    XrGraphicsBindingEGLMNDX egl{XR_TYPE_GRAPHICS_BINDING_EGL_MNDX};
    XrGraphicsBindingOpenGLXlibKHR glx{XR_TYPE_GRAPHICS_BINDING_OPENGL_XLIB_KHR};
    if (eglContext != EGL_NO_CONTEXT) {
        egl.getProcAddress = eglGetProcAddress;
        egl.display = eglGetCurrentDisplay();
        egl.context = eglContext;
        EGLint configId = 0;
        eglQueryContext(egl.display, eglContext, EGL_CONFIG_ID, &configId);
        egl.config = EGL_NO_CONFIG_KHR;  // a context made without a config (surfaceless)
        if (configId != 0) {
            const EGLint attribs[] = {EGL_CONFIG_ID, configId, EGL_NONE};
            EGLint count = 0;
            eglChooseConfig(egl.display, attribs, &egl.config, 1, &count);
            if (count != 1) {
                why = "cannot find the EGL config of the current context";
                return XR_ERROR_GRAPHICS_DEVICE_INVALID;
            }
        }
        info.next = &egl;
        binding = "EGL (XR_MNDX_egl_enable)";
    } else {
        // GLFW reports an error (and returns null) for a window whose context is not GLX.
        glx.xDisplay = window ? glfwGetX11Display() : nullptr;
        glx.glxContext = window ? glfwGetGLXContext(window) : nullptr;
        glx.glxDrawable = window ? glfwGetGLXWindow(window) : 0;
        if (!glx.xDisplay || !glx.glxContext) {
            why = window ? "the window has neither a GLX context nor (the runtime lacking "
                           "XR_MNDX_egl_enable) a usable EGL one"
                         : "no window for the Xlib/GLX binding and the runtime does not offer "
                           "XR_MNDX_egl_enable for a headless EGL context";
            return XR_ERROR_GRAPHICS_DEVICE_INVALID;
        }
        int fbConfigId = 0;
        glXQueryContext(glx.xDisplay, glx.glxContext, GLX_FBCONFIG_ID, &fbConfigId);
        const int attribs[] = {GLX_FBCONFIG_ID, fbConfigId, 0};
        int count = 0;
        GLXFBConfig* configs =
            glXChooseFBConfig(glx.xDisplay, DefaultScreen(glx.xDisplay), attribs, &count);
        if (configs && count > 0) {
            glx.glxFBConfig = configs[0];
            if (XVisualInfo* vi = glXGetVisualFromFBConfig(glx.xDisplay, configs[0])) {
                glx.visualid = static_cast<uint32_t>(vi->visualid);
                XFree(vi);
            }
        }
        if (configs) XFree(configs);
        info.next = &glx;
        binding = "Xlib/GLX";
    }
    const XrResult r = xrCreateSession(instance, &info, session);
    if (XR_FAILED(r)) why = "xrCreateSession with the " + binding + " binding failed";
    return r;
}

}  // namespace pcvr::hmd::detail

#endif
