#pragma once
// A real headset through OpenXR (the Khronos loader and whichever runtime it finds: Monado,
// SteamVR...). OpenGL session on the GLFW window's GLX context (or, where the runtime offers
// XR_MNDX_egl_enable and the context is EGL, on EGL); one swapchain per eye; actions bound for
// khr/simple_controller, htc/vive_controller, oculus/touch_controller and
// valve/index_controller; the runtime's visibility mask as the eyes' hidden-area meshes.

#include "hmd/Hmd.h"

#include <memory>

struct GLFWwindow;

namespace pcvr::hmd {

struct OpenXrOptions {
    std::int64_t frameLimit = 0;  ///< > 0: after that many frames, ask the runtime to end
    std::string appName = "pcvr";
};

/** The message for a missing runtime: what to install or set. */
std::string openXrMissingRuntimeHelp();

/** Ok when an OpenXR runtime answers (an instance can be made); else MissingRuntime with
 *  openXrMissingRuntimeHelp(). Needs no window: run it before opening one. */
Status probeOpenXrRuntime();

/** Creates an OpenXR headset on the current GL context, which must stay current on this thread:
 *  a window's (the session binds it through Xlib/GLX, or EGL for a window made through EGL; the
 *  window then mirrors the left eye and closing it ends the session) or, with window null, a
 *  headless EGL context (bound through XR_MNDX_egl_enable; needs a runtime that offers it). The
 *  window must outlive the headset. Errors: MissingRuntime (exit code 3) when no runtime is
 *  installed or reachable (XR_RUNTIME_JSON naming a missing file, say), when the runtime has no
 *  headset or no OpenGL support; Other for runtime failures. Never reads stdin (Monado closes
 *  it). Without OpenXR at build time, always MissingRuntime. */
Result<std::unique_ptr<Hmd>> createOpenXrHmd(GLFWwindow* window, const OpenXrOptions& options = {});

}  // namespace pcvr::hmd
