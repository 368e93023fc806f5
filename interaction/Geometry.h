#pragma once
// Geometry of the measuring tools: a plane fitted to picked points, the polygon projected into it,
// and its triangulation by Bowyer-Watson or an advancing front. Pure double-precision logic.
//
// Degenerate input has one rule each, stated where it applies: duplicates are dropped, points on
// one line fit no plane, a polygon that crosses itself or encloses no area gets no triangles.

#include "core/Math.h"

#include <array>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace pcvr::interaction {

/** The least-squares plane through points (total least squares: the centroid and the
 *  eigenvector of the smallest eigenvalue of the points' covariance), so every point counts and
 *  three nearly collinear ones among them do not tip it. */
struct PlaneFit {
    glm::dvec3 origin{0.0};            ///< the centroid, world
    glm::dvec3 normal{0.0, 0.0, 1.0};  ///< unit
    glm::dvec3 u{1.0, 0.0, 0.0};       ///< unit, in the plane: the points' widest direction
    glm::dvec3 v{0.0, 1.0, 0.0};       ///< unit, normal x u
    double rmsM = 0.0;                 ///< root mean square distance of the points to the plane

    /** A world point in the plane's (u, v) coordinates, relative to origin. */
    glm::dvec2 project(const glm::dvec3& p) const;
    /** Plane coordinates back to a world point on the plane. */
    glm::dvec3 unproject(const glm::dvec2& q) const;
};

/** The plane through points, or nullopt for fewer than three points or points on one line (the
 *  spread across the widest direction below 1e-9 of the spread along it; coincident points are
 *  on one line). The fit is formed relative to the first point, so coordinates of 1e7 keep
 *  their precision. */
std::optional<PlaneFit> fitPlane(std::span<const glm::dvec3> points);

/** Twice the signed area of a polygon (counter-clockwise positive), by the shoelace formula. */
double signedArea2(std::span<const glm::dvec2> polygon);

/** True when two edges of the closed polygon that are not neighbours meet (cross or touch), or
 *  two neighbouring edges fold back over each other. Points closer than 1e-9 of the polygon's
 *  extent count as meeting. */
bool selfIntersecting(std::span<const glm::dvec2> polygon);

enum class Triangulation {
    /** Delaunay triangulation of the polygon's vertices (Bowyer-Watson, incremental insertion
     *  into a super-triangle), keeping the triangles whose centroid is inside the polygon. For a
     *  convex polygon that is a triangulation of it; for a concave one an edge of the polygon
     *  that is not a Delaunay edge is missing, so the triangles may cover less (or, across a
     *  notch, more) than the polygon: the area is that of the triangles kept. The super-triangle
     *  is finite (1e3 times the extent), so a vertex within about 1e-4 of the extent of the
     *  chord between its neighbours on the hull may lose its sliver of a triangle. */
    BowyerWatson,
    /** The polygon's boundary is the front; each step closes a triangle on the front's
     *  shortest edge with the front vertex that sees it under the largest angle among those
     *  that make a triangle inside the front, and the front advances past it (splitting in two
     *  where the vertex is not a neighbour). No point is added. Every simple polygon, convex or
     *  concave, is covered exactly. */
    AdvancingFront,
};

/** "bowyer_watson", "advancing_front". */
std::string_view triangulationName(Triangulation t);
std::optional<Triangulation> triangulationFromName(std::string_view name);

using Triangle = std::array<int, 3>;  ///< indices into the polygon, counter-clockwise

/** Triangles of a simple polygon (either orientation) by method, each counter-clockwise in the
 *  polygon's coordinates. Empty for fewer than three vertices, duplicate vertices (closer than
 *  1e-9 of the extent; measureArea drops them first), a polygon that crosses itself or one that
 *  encloses no area; zero-area triangles are left out. */
std::vector<Triangle> triangulate(std::span<const glm::dvec2> polygon, Triangulation method);

/** The area of triangles over polygon (absolute, in the square of its units). */
double trianglesArea(std::span<const glm::dvec2> polygon, std::span<const Triangle> triangles);

}  // namespace pcvr::interaction
