#pragma once
// Math types on GLM. World positions are double; what reaches the GPU is camera-relative float.

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cstdint>
#include <limits>

namespace pcvr {

/** Time in nanoseconds; a parameter everywhere, never read from a clock inside logic. */
using TimeNs = std::int64_t;

/** A rigid transform: where a thing is (metres) and how it is turned. Maps local to parent. */
struct Pose {
    glm::dvec3 position{0.0};
    glm::dquat orientation{1.0, 0.0, 0.0, 0.0};  // w, x, y, z

    /** parent <- local as a 4x4 matrix. */
    glm::dmat4 matrix() const;
    /** The pose that maps parent to local. */
    Pose inverse() const;
    /** A point in local coordinates to parent coordinates. */
    glm::dvec3 transformPoint(const glm::dvec3& p) const { return position + orientation * p; }
    /** Composition: (a * b) maps b's local space through b then a. */
    friend Pose operator*(const Pose& a, const Pose& b) {
        return Pose{a.transformPoint(b.position), glm::normalize(a.orientation * b.orientation)};
    }
    /** Forward direction (-Z in the local frame, as in OpenGL and OpenVR). */
    glm::dvec3 forward() const { return orientation * glm::dvec3(0.0, 0.0, -1.0); }
};

/** An axis-aligned box in double. Empty until a point is added (min > max). */
struct Box3d {
    glm::dvec3 min{std::numeric_limits<double>::infinity()};
    glm::dvec3 max{-std::numeric_limits<double>::infinity()};

    bool empty() const { return min.x > max.x || min.y > max.y || min.z > max.z; }
    void extend(const glm::dvec3& p) {
        min = glm::min(min, p);
        max = glm::max(max, p);
    }
    void extend(const Box3d& b) {
        if (b.empty()) return;
        extend(b.min);
        extend(b.max);
    }
    bool contains(const glm::dvec3& p) const {
        return p.x >= min.x && p.y >= min.y && p.z >= min.z && p.x <= max.x && p.y <= max.y &&
               p.z <= max.z;
    }
    /** The box's centre; (0,0,0) for an empty box. */
    glm::dvec3 center() const { return empty() ? glm::dvec3(0.0) : (min + max) * 0.5; }
    /** Edge lengths; zero for an empty box. */
    glm::dvec3 size() const { return empty() ? glm::dvec3(0.0) : max - min; }
};

/** A half-line; direction is unit length by contract. */
struct Ray {
    glm::dvec3 origin{0.0};
    glm::dvec3 direction{0.0, 0.0, -1.0};
};

/** Tangents of the four half-angles of an eye's field of view, signed as in OpenXR:
 *  left and down are negative for a view that contains its axis. */
struct FovTangents {
    double left = -1.0;
    double right = 1.0;
    double up = 1.0;
    double down = -1.0;
};

/** Reverse-Z projection with an infinite far plane for glClipControl(GL_LOWER_LEFT,
 *  GL_ZERO_TO_ONE): depth 1 at the near plane (metres), tending to 0 at infinity. */
glm::mat4 reverseZProjection(const FovTangents& fov, double nearM);

/** One eye's view of the world: where the eye is, what it sees, and at what resolution. */
struct View {
    Pose eyeInWorld;  ///< world <- eye
    FovTangents fov;
    double nearM = 0.05;
    int width = 1080;  ///< pixels
    int height = 1200;
};

}  // namespace pcvr
