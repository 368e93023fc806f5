#pragma once
// Where a ray enters a box: the one slab test the picks and the mesh rays share.

#include "core/Math.h"

#include <optional>

namespace pcvr {

/** The ray parameter (distance for a unit direction) where ray enters box, clipped to [0, maxT]
 *  (0 when it starts inside); nullopt when it misses the box within that range. A direction
 *  parallel to a slab meets the box only from inside that slab. */
std::optional<double> rayBoxEntry(const Ray& ray, const Box3d& box, double maxT);

}  // namespace pcvr
