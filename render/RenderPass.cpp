#include "render/RenderPass.h"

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

}  // namespace pcvr::render
