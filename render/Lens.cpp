#include "render/Lens.h"

#include <algorithm>
#include <cmath>

namespace pcvr::render {

namespace {

/** Ray parameters (distances along the view axis, the ray's z being -1) where the ray from the
 *  eye along dir enters and leaves the lens; nullopt where it misses. */
std::optional<glm::dvec2> rayInterval(LensShape shape, const glm::dvec3& c, const glm::dmat3& toBox,
                                      double r, const glm::dvec3& dir) {
    constexpr double kFar = std::numeric_limits<double>::infinity();
    switch (shape) {
        case LensShape::Sphere: {
            const double a = glm::dot(dir, dir), b = glm::dot(dir, c);
            const double disc = b * b - a * (glm::dot(c, c) - r * r);
            if (disc < 0.0) return std::nullopt;
            const double s = std::sqrt(disc);
            return glm::dvec2((b - s) / a, (b + s) / a);
        }
        case LensShape::Box: {
            const glm::dvec3 o = toBox * -c, d = toBox * dir;
            double t0 = -kFar, t1 = kFar;
            for (int i = 0; i < 3; ++i) {
                if (std::abs(d[i]) < 1e-12) {
                    if (std::abs(o[i]) > r) return std::nullopt;
                    continue;
                }
                const double a = (-r - o[i]) / d[i], b = (r - o[i]) / d[i];
                t0 = std::max(t0, std::min(a, b));
                t1 = std::min(t1, std::max(a, b));
            }
            if (t0 > t1) return std::nullopt;
            return glm::dvec2(t0, t1);
        }
        case LensShape::Cone: {
            const double length = glm::length(c);
            const double cosHalf = length / std::sqrt(length * length + r * r);
            if (glm::dot(glm::normalize(dir), c / length) < cosHalf) return std::nullopt;
            return glm::dvec2(0.0, kFar);
        }
    }
    return std::nullopt;
}

}  // namespace

EyeLens eyeLens(const Lens& lens, const View& view) {
    const glm::dquat toEye = glm::normalize(glm::conjugate(view.eyeInWorld.orientation));
    EyeLens e;
    e.shape = lens.shape;
    e.centre = glm::vec3(toEye * (lens.centre - view.eyeInWorld.position));
    // eye -> world -> box: the box's axes expressed in eye space, transposed.
    e.eyeToBox = glm::mat3(glm::mat3_cast(glm::normalize(glm::conjugate(lens.orientation)) *
                                          view.eyeInWorld.orientation));
    e.radiusM = static_cast<float>(lens.radiusM);
    return e;
}

std::optional<glm::dvec2> lensDepthRange(const Lens& lens, const View& view, glm::dvec2 pixel) {
    const glm::dquat toEye = glm::normalize(glm::conjugate(view.eyeInWorld.orientation));
    const glm::dvec3 c = toEye * (lens.centre - view.eyeInWorld.position);
    const glm::dmat3 toBox = glm::mat3_cast(glm::normalize(glm::conjugate(lens.orientation)) *
                                            view.eyeInWorld.orientation);
    const FovTangents& f = view.fov;
    const glm::dvec3 dir(f.left + pixel.x / view.width * (f.right - f.left),
                         f.down + pixel.y / view.height * (f.up - f.down), -1.0);
    const std::optional<glm::dvec2> t = rayInterval(lens.shape, c, toBox, lens.radiusM, dir);
    if (!t || t->y <= 0.0) return std::nullopt;
    return glm::dvec2(t->x > 0.0 ? view.nearM / t->x : 2.0,
                      std::isinf(t->y) ? 0.0 : view.nearM / t->y);
}

bool lensContains(const Lens& lens, const glm::dvec3& eyeWorld, const glm::dvec3& pointWorld) {
    // In world axes, the ray from the eye along (point - eye): the point is at parameter 1.
    const glm::dvec3 c = lens.centre - eyeWorld;
    const glm::dvec3 dir = pointWorld - eyeWorld;
    if (glm::dot(dir, dir) == 0.0) return false;
    const glm::dmat3 toBox = glm::mat3_cast(glm::normalize(glm::conjugate(lens.orientation)));
    const std::optional<glm::dvec2> t = rayInterval(lens.shape, c, toBox, lens.radiusM, dir);
    return t && t->x <= 1.0 && 1.0 <= t->y;
}

}  // namespace pcvr::render
