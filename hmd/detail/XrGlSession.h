#pragma once
// The OpenGL binding of an OpenXR session, kept in its own translation unit: Xlib's headers
// define macros (Status, None, Bool) that must not reach the rest of hmd/.

#include <openxr/openxr.h>

#include <string>

struct GLFWwindow;

namespace pcvr::hmd::detail {

/** Creates a session bound to the window's GL context, which must be current: through EGL
 *  (XR_MNDX_egl_enable) when the runtime offers it (eglOffered) and the context is an EGL one,
 *  else through Xlib/GLX. On failure returns the runtime's result and says why. */
XrResult createGlSession(XrInstance instance, XrSystemId system, GLFWwindow* window,
                         bool eglOffered, XrSession* session, std::string& why);

}  // namespace pcvr::hmd::detail
