#pragma once
// Change between two epochs of a scan (docs/layers.md, "Change between epochs"): which points
// have no neighbour in the other epoch within a distance.

#include "core/Math.h"
#include "core/Result.h"

#include <cstdint>
#include <span>
#include <vector>

namespace pcvr::cloud {

/** For each of points (world coordinates, double), 1 when no point of other lies within
 *  distance of it (Euclidean, closed: a neighbour at exactly distance keeps it unchanged), else
 *  0. Exact: every pair within distance is found (a grid of cells a little over distance wide,
 *  each point's own and 26 neighbouring cells, distances in double). distance 0: unchanged
 *  only where other holds the very same point. other empty: every point is changed; a
 *  non-finite point is changed and a non-finite point of other is nobody's neighbour. Memory:
 *  16 bytes per finite point of each side besides the result, nothing per cell. BadInput for a
 *  negative or non-finite distance, or one too small for the points' extent (more than 2^30
 *  cells along an axis). Pure, single-threaded. */
Result<std::vector<std::uint8_t>> changedAgainst(std::span<const glm::dvec3> points,
                                                 std::span<const glm::dvec3> other,
                                                 double distance);

}  // namespace pcvr::cloud
