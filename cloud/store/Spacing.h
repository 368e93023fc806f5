#pragma once
// How far apart a surface's points lie where it matters for closing it: scanned in lines (a
// mobile scanner's profiles, an airborne scanner's swaths), points sit close along a line and
// far across, and a point drawn the size of their mean spacing leaves the gap between lines
// open. Adaptive point sizes use the larger of the two.

#include "cloud/store/LodSource.h"
#include "core/Math.h"

#include <cstddef>
#include <span>

namespace pcvr::cloud {

/** The mean distance between neighbouring points when `points` points cover box as a surface:
 *  sqrt(a * b / points) for the box's two longest extents a, b (a / points for a line of points,
 *  0 for no points or an empty or non-finite box). */
double pointSpacingM(const Box3d& box, double points);
/** What pointSpacingM divides by points: a * b of the two longest extents (a for a line), 0
 *  for an empty or non-finite box. */
double coveredArea(const Box3d& box);

/** The points' closing spacing, metres: the third quartile, over up to `samples` points spread
 *  through the list, of the distance from a point to its nearest neighbour lying at least 60
 * degrees off the direction of its nearest one (across the scan line; on an even grid, the grid
 * step). Neighbours are looked for within 4 x meanSpacingM (the points' mean spacing, > 0; coarser
 *  gaps count as that); points with none (ends of lines, lone points) are left out. 0 when
 *  fewer than 8 sampled points have one, or for fewer than 16 points. Deterministic. */
double closingSpacingM(std::span<const glm::vec3> points, double meanSpacingM,
                       std::size_t samples = 256);

/** closingSpacingM of node's points (offsets), looking as far as the source's own spacing of the
 *  node where it has one, else the mean spacing of its points over its box. */
double nodeClosingSpacingM(const LodSource& source, std::uint32_t node,
                           std::span<const glm::vec3> offsets);

}  // namespace pcvr::cloud
