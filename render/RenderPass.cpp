#include "render/RenderPass.h"

#include <cassert>

namespace pcvr::render {

glm::mat4 cameraRelativeMvp(const View& view, const glm::dvec3& origin) {
    const glm::dquat toEye = glm::normalize(glm::conjugate(view.eyeInWorld.orientation));
    glm::dmat4 modelView = glm::mat4_cast(toEye);
    // Both terms of the difference are large (1e7 in a city's projected coordinates); in double
    // their difference is exact to well below a millimetre, and only this small result is cast.
    modelView[3] = glm::dvec4(toEye * (origin - view.eyeInWorld.position), 1.0);
    const glm::dmat4 projection(reverseZProjection(view.fov, view.nearM));
    return glm::mat4(projection * modelView);
}

void shapeTarget(ViewTarget& target, int width, int height, int samples) {
    if (target.width == width && target.height == height) return;
    target.width = width;
    target.height = height;
    if (samples >= 2) {
        target.color = gl::Texture::create2DMultisample(GL_RGBA8, width, height, samples);
        target.depth =
            gl::Texture::create2DMultisample(GL_DEPTH_COMPONENT32F, width, height, samples);
    } else {
        target.color = gl::Texture::create2D(GL_RGBA8, width, height);
        target.depth = gl::Texture::create2D(GL_DEPTH_COMPONENT32F, width, height);
    }
    target.framebuffer = gl::Framebuffer::create();
    target.framebuffer.attach(GL_COLOR_ATTACHMENT0, target.color);
    target.framebuffer.attach(GL_DEPTH_ATTACHMENT, target.depth);
    target.framebuffer.drawBuffers({GL_COLOR_ATTACHMENT0});
    // The formats are required renderable by GL 4.5, so incompleteness is a driver bug.
    [[maybe_unused]] const Status complete = target.framebuffer.checkComplete("view target");
    assert(complete.ok());
}

}  // namespace pcvr::render
