#pragma once
// An OpenGL 4.5 core context: headless through EGL, or in a GLFW window.

#include "core/Result.h"

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

struct GLFWwindow;

namespace pcvr::render {

/** How a context is created. */
struct ContextOptions {
#ifdef NDEBUG
    bool debug = false;  ///< request a debug context and log GL errors through KHR_debug
#else
    bool debug = true;
#endif
};

/** Owns one GL 4.5 core context (and its drawable, if any). Every GL object made while it is
 *  current must be destroyed before it, with it current. Not thread-safe: use it from one thread.
 */
class GlContext {
  public:
    /** A context without a window, for replay, tests and benchmarks. Tries, in order: the EGL
     * device platform (EGL_EXT_device_enumeration; each device until one gives GL 4.5 core, e.g.
     * NVIDIA), Mesa's surfaceless platform, the default EGL display with a 1x1 pbuffer. The context
     * is current on return. Error kind MissingRuntime when none of them gives GL 4.5 core. */
    static Result<std::unique_ptr<GlContext>> createHeadless(const ContextOptions& options = {});

    /** A GLFW window of width x height pixels with a GL 4.5 core context, current on return; works
     *  under Xvfb. Error kind MissingRuntime when GLFW cannot start (no display) or gives no
     * GL 4.5. */
    static Result<std::unique_ptr<GlContext>> createWindow(int width, int height,
                                                           const std::string& title,
                                                           const ContextOptions& options = {});

    ~GlContext();
    GlContext(const GlContext&) = delete;
    GlContext& operator=(const GlContext&) = delete;

    /** Makes this context current on the calling thread. */
    Status makeCurrent();
    /** GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)". */
    const std::string& rendererName() const { return mRenderer; }
    /** How the context was made: "egl-device", "egl-surfaceless", "egl-pbuffer" or "glfw". */
    const std::string& platformName() const { return mPlatform; }
    /** The window, or nullptr for a headless context. Owned by this context. */
    GLFWwindow* window() const { return mWindow; }
    /** Presents the window's back buffer; does nothing when headless. */
    void swapBuffers();

    /** True when a KHR_debug callback is installed (options.debug and the extension present). */
    bool debugOutput() const { return mDebugOutput; }
    /** GL messages of type error (or high severity) reported by the debug callback since the last
     *  call (shader compiler messages excluded: Program returns them in its Error), oldest first,
     * at most kMaxKeptErrors of them; also logged as they arrive. Tests use this to fail on GL
     * errors. */
    std::vector<std::string> takeDebugErrors();
    /** How many error messages arrived since creation (including those no longer kept). */
    std::size_t debugErrorCount() const { return mErrorCount; }

    static constexpr std::size_t kMaxKeptErrors = 64;

    /** Called by the debug callback; public only so that the C callback can reach it. */
    void onDebugMessage(unsigned source, unsigned type, unsigned severity, const char* message);

  private:
    GlContext() = default;
    Status finishSetup(const ContextOptions& options);
    void destroy();

    struct Egl;
    std::unique_ptr<Egl> mEgl;
    GLFWwindow* mWindow = nullptr;
    std::string mRenderer;
    std::string mPlatform;
    bool mDebugOutput = false;
    std::vector<std::string> mErrors;
    std::size_t mErrorCount = 0;
};

}  // namespace pcvr::render
