#pragma once
// What a headset with a window shows there: eye images side by side, letterboxed, drawn into a
// mirror texture of the window's size (which can be read back; a swapped window's buffers
// cannot) and from there into the window. Used by DesktopHmd and OpenXrHmd.

#include "render/gl/Gl.h"

#include <glm/glm.hpp>

struct GLFWwindow;

namespace pcvr::hmd::detail {

/** Where eye `eye` of `shown` is drawn in a window of size px: equal slots side by side, the
 *  image centred in its slot at its own aspect. x, y of the lower left corner, then w, h. */
glm::dvec4 eyeRect(int eye, int shown, glm::dvec2 px, glm::dvec2 image);

class WindowMirror {
  public:
    WindowMirror() = default;
    WindowMirror(const WindowMirror&) = delete;
    WindowMirror& operator=(const WindowMirror&) = delete;
    /** Frees its GL objects (unless forget() let go of them); the window's context must be
     *  current. */
    ~WindowMirror() = default;

    /** Shows textures[0..count) (GL names; 0 leaves its slot black) in the window, whose context
     *  must be current, and swaps its buffers. False when the window has no size (minimised). */
    bool show(GLFWwindow* window, const unsigned* textures, int count);
    /** Lets go of the GL objects without freeing them (their context is gone or not current; they
     *  go with it). */
    void forget();
    /** An RGBA8 texture of the window's framebuffer size holding what the last show() drew
     *  (rows bottom to top); 0 before the first. */
    unsigned texture() const { return mMirror.id(); }

  private:
    gl::Framebuffer mEyes[2];  ///< read framebuffers for the left and right eye's texture
    gl::Framebuffer mTarget;   ///< draws into mMirror
    gl::Texture mMirror;
};

}  // namespace pcvr::hmd::detail
