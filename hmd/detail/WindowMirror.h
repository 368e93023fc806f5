#pragma once
// What a headset with a window shows there: eye images side by side, letterboxed, drawn into a
// mirror texture of the window's size (which can be read back; a swapped window's buffers
// cannot) and from there into the window. Used by DesktopHmd and OpenXrHmd.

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
    /** Frees its GL objects; the window's context must be current. */
    ~WindowMirror();

    /** Shows textures[0..count) (GL names; 0 leaves its slot black) in the window, whose context
     *  must be current, and swaps its buffers. False when the window has no size (minimised). */
    bool show(GLFWwindow* window, const unsigned* textures, int count);
    /** Lets go of the GL objects without freeing them (their context is gone or not current; they
     *  go with it). */
    void forget() {
        mFramebuffers[0] = mFramebuffers[1] = mFramebuffers[2] = 0;
        mMirror = 0;
    }
    /** An RGBA8 texture of the window's framebuffer size holding what the last show() drew
     *  (rows bottom to top); 0 before the first. */
    unsigned texture() const { return mMirror; }

  private:
    unsigned mFramebuffers[3] = {0, 0, 0};  ///< left eye, right eye, mirror
    unsigned mMirror = 0;
    glm::ivec2 mSize{0};
};

}  // namespace pcvr::hmd::detail
