#pragma once
// Adaptive point sizes per point, not per node: a frame's drawn store nodes as a tree the
// points' shader walks, so that each point is as large as the spacing of the finest level drawn
// where it lies (Potree's visible-node lookup, on pcvr's kd-tree). A node drawn beside children
// that are not (out of budget, not yet streamed) keeps its own, coarser size there, and the
// first metres in front of the eye close at every depth of detail.

#include "core/Math.h"

#include <cstdint>
#include <vector>

namespace pcvr::render {

/** The storage buffer binding the points' shaders read the tree from (adaptive_size.glsl). */
inline constexpr unsigned kSizeTreeBinding = 9;

/** One drawn node as the shader reads it (std430: three vec4). */
struct SizeNode {
    float lo[3] = {0.0f, 0.0f, 0.0f};  ///< box minimum, metres from SizeTree::origin
    float spacingM = 0.0f;             ///< the spacing of the points drawn in the box
    float hi[3] = {0.0f, 0.0f, 0.0f};  ///< box maximum
    float unused = 0.0f;
    std::int32_t children[2] = {-1, -1};  ///< entries of its drawn children, -1 for none
    std::int32_t unused2[2] = {0, 0};
};
static_assert(sizeof(SizeNode) == 48);

/** The drawn nodes of a frame. A point of a draw whose DrawNode::sizeNode names entry e takes
 *  the spacing of the deepest entry, from e down through drawn children, whose box holds it
 *  (boxes are widened by a thousandth of their size so that float rounding never drops a point
 *  out of its own node's box). */
struct SizeTree {
    glm::dvec3 origin{0.0};  ///< world position the boxes are relative to (near the eyes)
    std::vector<SizeNode> nodes;
};

/** The mapping of normalised device x, y (-1..1) to view-space tangents in a field of view:
 *  tangent x = ndc x * r.x + r.y, tangent y = ndc y * r.z + r.w (the shaders' uNdcToTan). */
glm::vec4 ndcToTangent(const FovTangents& fov);

/** What the shader computes (adaptive_size.glsl), in double: the spacing at world position p of
 *  the points drawn from entry down (entry < tree.nodes.size()). */
double spacingAt(const SizeTree& tree, std::int32_t entry, const glm::dvec3& p);

}  // namespace pcvr::render
