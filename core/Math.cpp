#include "core/Math.h"

namespace pcvr {

glm::dmat4 Pose::matrix() const {
    glm::dmat4 m = glm::mat4_cast(orientation);
    m[3] = glm::dvec4(position, 1.0);
    return m;
}

Pose Pose::inverse() const {
    const glm::dquat inv = glm::conjugate(orientation);
    return Pose{inv * -position, inv};
}

glm::mat4 reverseZProjection(const FovTangents& fov, double nearM) {
    const double w = fov.right - fov.left;
    const double h = fov.up - fov.down;
    glm::dmat4 m(0.0);
    m[0][0] = 2.0 / w;
    m[1][1] = 2.0 / h;
    m[2][0] = (fov.right + fov.left) / w;
    m[2][1] = (fov.up + fov.down) / h;
    m[2][3] = -1.0;
    m[3][2] = nearM;
    return glm::mat4(m);
}

}  // namespace pcvr
