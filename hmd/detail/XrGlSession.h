#pragma once
// The OpenGL binding of an OpenXR session, kept in its own translation unit: Xlib's headers
// define macros (Status, None, Bool) that must not reach the rest of hmd/.

#include <openxr/openxr.h>

#include <string>

struct GLFWwindow;

namespace pcvr::hmd::detail {

/** Creates a session bound to the current GL context: through EGL (XR_MNDX_egl_enable, enabled
 *  on the instance: eglEnabled) when the current context is an EGL one (a headless context, or a
 *  window made through EGL), else through Xlib/GLX on the window's context. binding names the
 *  one used. On failure returns the runtime's result and says why. */
XrResult createGlSession(XrInstance instance, XrSystemId system, GLFWwindow* window,
                         bool eglEnabled, XrSession* session, std::string& binding,
                         std::string& why);

}  // namespace pcvr::hmd::detail
