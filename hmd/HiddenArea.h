#pragma once
// Hidden-area meshes: the pixels of an eye's viewport that its lens never shows, as triangles a
// renderer may fill with depth first so that no point is drawn there.

#include "hmd/Hmd.h"

#include <cstdint>
#include <span>

namespace pcvr::hmd {

/** The hidden area outside an ellipse: centre and radii in normalised viewport coordinates
 *  (0..1, origin lower left; radii as fractions of the width and height). The ellipse is a polygon
 *  of `segments` sides (>= 8) whose vertices include the directions of the four corners; parts of
 *  it outside the viewport are clipped to the border. An ellipse that covers the whole viewport
 *  gives an empty mesh. */
HiddenAreaMesh ellipseHiddenArea(glm::dvec2 center, glm::dvec2 radius, int segments);

/** The ellipse of a lens whose optical axis is the eye's view axis: its centre is where
 *  tangent (0, 0) falls in the viewport of fov. */
HiddenAreaMesh lensHiddenArea(const FovTangents& fov, glm::dvec2 radius, int segments);

/** A mask given in tangent space (x = tan of the horizontal angle, y = tan of the vertical angle,
 *  the view-space z = -1 plane, as XR_KHR_visibility_mask reports it) as a hidden-area mesh in
 *  the viewport of fov. Index triples that reach past the vertex array are a BadInput error. */
Result<HiddenAreaMesh> hiddenAreaFromTangentMask(std::span<const glm::vec2> tangentVertices,
                                                 std::span<const std::uint32_t> indices,
                                                 const FovTangents& fov);

/** Total area of the mesh's triangles in normalised viewport units (1 = the whole viewport;
 *  overlapping triangles count twice). */
double hiddenAreaFraction(const HiddenAreaMesh& mesh);

/** True when point (normalised viewport coordinates) lies inside or on a triangle of the mesh. */
bool hiddenAreaCovers(const HiddenAreaMesh& mesh, glm::dvec2 point);

}  // namespace pcvr::hmd
