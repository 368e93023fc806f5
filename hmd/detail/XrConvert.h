#pragma once
// Conversions between OpenXR's (and OpenVR's) types and pcvr's. OpenXR: a pose maps a space's
// local coordinates to its parent's, quaternions are {x, y, z, w}, a field of view is four signed
// angles in radians (left and down negative for a view containing its axis).

#include "hmd/HiddenArea.h"

#include <cmath>
#include <span>

#ifdef PCVR_HAVE_OPENXR
#include <openxr/openxr.h>
#endif

namespace pcvr::hmd::detail {

/** OpenVR's GetProjectionRaw tangents to FovTangents. OpenVR's top and bottom are signed for a
 *  y-down image (top is negative for a view that contains its axis), so both flip sign. */
inline FovTangents fovFromOpenVrRaw(float left, float right, float top, float bottom) {
    return FovTangents{left, right, -top, -bottom};
}

#ifdef PCVR_HAVE_OPENXR

inline FovTangents fovFromXr(const XrFovf& f) {
    return FovTangents{std::tan(f.angleLeft), std::tan(f.angleRight), std::tan(f.angleUp),
                       std::tan(f.angleDown)};
}

inline XrFovf fovToXr(const FovTangents& t) {
    return XrFovf{static_cast<float>(std::atan(t.left)), static_cast<float>(std::atan(t.right)),
                  static_cast<float>(std::atan(t.up)), static_cast<float>(std::atan(t.down))};
}

/** The reverse-Z projection of an OpenXR field of view (core/Math.h's convention). */
inline glm::mat4 projectionFromXr(const XrFovf& f, double nearM) {
    return reverseZProjection(fovFromXr(f), nearM);
}

/** XrPosef to Pose; the orientation is renormalised (runtimes send float quaternions). */
inline Pose poseFromXr(const XrPosef& p) {
    const glm::dquat q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
    const double n = glm::length(q);
    return Pose{glm::dvec3(p.position.x, p.position.y, p.position.z),
                n > 0.0 ? q / n : glm::dquat(1.0, 0.0, 0.0, 0.0)};
}

inline XrPosef poseToXr(const Pose& p) {
    XrPosef out;
    out.orientation =
        XrQuaternionf{static_cast<float>(p.orientation.x), static_cast<float>(p.orientation.y),
                      static_cast<float>(p.orientation.z), static_cast<float>(p.orientation.w)};
    out.position = XrVector3f{static_cast<float>(p.position.x), static_cast<float>(p.position.y),
                              static_cast<float>(p.position.z)};
    return out;
}

/** The pose after a location, given the last one: the parts the flags say are valid (tracked or
 *  inferred) replace last's, the others are kept (a runtime that loses position still reports
 *  orientation; what it puts in invalid fields is undefined). Valid only when both parts are,
 *  as the simulated headset keeps reporting the last pose, flagged invalid, during a loss. */
inline TrackedPose trackedFromXr(const XrSpaceLocation& l, const TrackedPose& last) {
    const bool position = (l.locationFlags & XR_SPACE_LOCATION_POSITION_VALID_BIT) != 0;
    const bool orientation = (l.locationFlags & XR_SPACE_LOCATION_ORIENTATION_VALID_BIT) != 0;
    TrackedPose t;
    t.pose = last.pose;
    const Pose located = poseFromXr(l.pose);
    if (position) t.pose.position = located.position;
    if (orientation) t.pose.orientation = located.orientation;
    t.valid = position && orientation;
    return t;
}

/** An XR_KHR_visibility_mask hidden triangle mesh (vertices on the view's z = -1 plane, i.e.
 *  tangents) as a hidden-area mesh in the viewport of fov. */
inline Result<HiddenAreaMesh> hiddenAreaFromXrMask(std::span<const XrVector2f> vertices,
                                                   std::span<const std::uint32_t> indices,
                                                   const XrFovf& fov) {
    std::vector<glm::vec2> v;
    v.reserve(vertices.size());
    for (const XrVector2f& x : vertices) v.emplace_back(x.x, x.y);
    return hiddenAreaFromTangentMask(v, indices, fovFromXr(fov));
}

#endif

}  // namespace pcvr::hmd::detail
