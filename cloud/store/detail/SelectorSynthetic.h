#pragma once
// A node table shaped like a store's without a file: a balanced kd-tree over a box, for the
// selector's tests and benchmark.

#include "cloud/store/Store.h"

#include <cstdint>
#include <vector>

namespace pcvr::cloud::detail {

/** nodeCount nodes in breadth-first order: node i's children are 2i+1 and 2i+2 (when they
 *  exist), each half of its parent's box split at the middle of the longest axis. Every node
 *  holds pointsPerNode points and has its box centre as origin; payload fields are zero. */
inline std::vector<StoreNode> syntheticNodeTable(const Box3d& bounds, std::uint32_t nodeCount,
                                                 std::uint32_t pointsPerNode) {
    std::vector<StoreNode> nodes(nodeCount);
    if (nodeCount == 0) return nodes;
    nodes[0].bounds = bounds;
    for (std::uint32_t i = 0; i < nodeCount; ++i) {
        StoreNode& n = nodes[i];
        n.origin = n.bounds.center();
        n.points = pointsPerNode;
        const std::uint64_t first = 2ull * i + 1;
        if (first >= nodeCount) continue;
        n.firstChild = static_cast<std::int32_t>(first);
        n.childCount = first + 1 < nodeCount ? 2 : 1;
        const glm::dvec3 size = n.bounds.size();
        const int axis = size.x >= size.y && size.x >= size.z ? 0 : (size.y >= size.z ? 1 : 2);
        const double middle = (n.bounds.min[axis] + n.bounds.max[axis]) * 0.5;
        for (std::uint32_t c = 0; c < n.childCount; ++c) {
            StoreNode& child = nodes[first + c];
            child.bounds = n.bounds;
            if (c == 0)
                child.bounds.max[axis] = middle;
            else
                child.bounds.min[axis] = middle;
            child.parent = static_cast<std::int32_t>(i);
            child.depth = n.depth + 1;
        }
    }
    return nodes;
}

}  // namespace pcvr::cloud::detail
