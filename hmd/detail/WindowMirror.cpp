#include "hmd/detail/WindowMirror.h"

#include <epoxy/gl.h>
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

WindowMirror::~WindowMirror() {
    if (mFramebuffers[0] != 0) glDeleteFramebuffers(3, mFramebuffers);
    if (mMirror != 0) glDeleteTextures(1, &mMirror);
}

bool WindowMirror::show(GLFWwindow* window, const unsigned* textures, int count) {
    int fbw = 0;
    int fbh = 0;
    glfwGetFramebufferSize(window, &fbw, &fbh);
    if (fbw <= 0 || fbh <= 0) return false;
    if (mFramebuffers[0] == 0) glCreateFramebuffers(3, mFramebuffers);
    if (mSize != glm::ivec2(fbw, fbh)) {
        if (mMirror != 0) glDeleteTextures(1, &mMirror);
        glCreateTextures(GL_TEXTURE_2D, 1, &mMirror);
        glTextureStorage2D(mMirror, 1, GL_RGBA8, fbw, fbh);
        glNamedFramebufferTexture(mFramebuffers[2], GL_COLOR_ATTACHMENT0, mMirror, 0);
        mSize = {fbw, fbh};
    }
    const float black[4] = {0.0f, 0.0f, 0.0f, 1.0f};
    glClearNamedFramebufferfv(mFramebuffers[2], GL_COLOR, 0, black);
    for (int e = 0; e < std::min(count, 2); ++e) {
        if (textures[e] == 0) continue;
        int tw = 0;
        int th = 0;
        glGetTextureLevelParameteriv(textures[e], 0, GL_TEXTURE_WIDTH, &tw);
        glGetTextureLevelParameteriv(textures[e], 0, GL_TEXTURE_HEIGHT, &th);
        if (tw <= 0 || th <= 0) continue;
        glNamedFramebufferTexture(mFramebuffers[e], GL_COLOR_ATTACHMENT0, textures[e], 0);
        const glm::dvec4 r = eyeRect(e, count, glm::dvec2(fbw, fbh), glm::dvec2(tw, th));
        const int x0 = static_cast<int>(r.x);
        const int y0 = static_cast<int>(r.y);
        glBlitNamedFramebuffer(mFramebuffers[e], mFramebuffers[2], 0, 0, tw, th, x0, y0,
                               x0 + static_cast<int>(r.z), y0 + static_cast<int>(r.w),
                               GL_COLOR_BUFFER_BIT, GL_LINEAR);
    }
    glBlitNamedFramebuffer(mFramebuffers[2], 0, 0, 0, fbw, fbh, 0, 0, fbw, fbh, GL_COLOR_BUFFER_BIT,
                           GL_NEAREST);
    glfwSwapBuffers(window);
    return true;
}

}  // namespace pcvr::hmd::detail
