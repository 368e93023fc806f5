#include "hmd/detail/WindowMirror.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>

namespace pcvr::hmd::detail {

glm::dvec4 eyeRect(int eye, int shown, glm::dvec2 px, glm::dvec2 image) {
    const double slotW = std::floor(px.x / shown);
    const double scale = std::min(slotW / image.x, px.y / image.y);
    const double w = std::floor(image.x * scale);
    const double h = std::floor(image.y * scale);
    return {eye * slotW + std::floor((slotW - w) / 2.0), std::floor((px.y - h) / 2.0), w, h};
}

void WindowMirror::forget() {
    for (gl::Framebuffer& f : mEyes) f.release();
    mTarget.release();
    mMirror.release();
}

bool WindowMirror::show(GLFWwindow* window, const unsigned* textures, int count) {
    int fbw = 0;
    int fbh = 0;
    glfwGetFramebufferSize(window, &fbw, &fbh);
    if (fbw <= 0 || fbh <= 0) return false;
    if (!mTarget) {
        for (gl::Framebuffer& f : mEyes) f = gl::Framebuffer::create();
        mTarget = gl::Framebuffer::create();
    }
    if (mMirror.width() != fbw || mMirror.height() != fbh) {
        mMirror = gl::Texture::create2D(GL_RGBA8, fbw, fbh);
        mTarget.attach(GL_COLOR_ATTACHMENT0, mMirror);
    }
    const float black[4] = {0.0f, 0.0f, 0.0f, 1.0f};
    glClearNamedFramebufferfv(mTarget.id(), GL_COLOR, 0, black);
    for (int e = 0; e < std::min(count, 2); ++e) {
        if (textures[e] == 0) continue;
        int tw = 0;
        int th = 0;
        glGetTextureLevelParameteriv(textures[e], 0, GL_TEXTURE_WIDTH, &tw);
        glGetTextureLevelParameteriv(textures[e], 0, GL_TEXTURE_HEIGHT, &th);
        if (tw <= 0 || th <= 0) continue;
        mEyes[e].attach(GL_COLOR_ATTACHMENT0, textures[e]);
        const glm::dvec4 r = eyeRect(e, count, glm::dvec2(fbw, fbh), glm::dvec2(tw, th));
        const int x0 = static_cast<int>(r.x);
        const int y0 = static_cast<int>(r.y);
        glBlitNamedFramebuffer(mEyes[e].id(), mTarget.id(), 0, 0, tw, th, x0, y0,
                               x0 + static_cast<int>(r.z), y0 + static_cast<int>(r.w),
                               GL_COLOR_BUFFER_BIT, GL_LINEAR);
    }
    glBlitNamedFramebuffer(mTarget.id(), 0, 0, 0, fbw, fbh, 0, 0, fbw, fbh, GL_COLOR_BUFFER_BIT,
                           GL_NEAREST);
    glfwSwapBuffers(window);
    return true;
}

}  // namespace pcvr::hmd::detail
