#include "render/AdaptiveSizes.h"

namespace pcvr::render {
namespace {

bool holds(const SizeNode& n, const glm::vec3& p) {
    for (int a = 0; a < 3; ++a)
        if (!(p[a] >= n.lo[a] && p[a] <= n.hi[a])) return false;
    return true;
}

}  // namespace

glm::vec4 ndcToTangent(const FovTangents& fov) {
    return glm::vec4(0.5 * (fov.right - fov.left), 0.5 * (fov.right + fov.left),
                     0.5 * (fov.up - fov.down), 0.5 * (fov.up + fov.down));
}

double spacingAt(const SizeTree& tree, std::int32_t entry, const glm::dvec3& p) {
    const glm::vec3 local(p - tree.origin);
    for (int depth = 0; depth < 40; ++depth) {
        const SizeNode& n = tree.nodes[static_cast<std::size_t>(entry)];
        if (n.children[0] >= 0 && holds(tree.nodes[n.children[0]], local)) {
            entry = n.children[0];
        } else if (n.children[1] >= 0 && holds(tree.nodes[n.children[1]], local)) {
            entry = n.children[1];
        } else {
            break;
        }
    }
    return tree.nodes[static_cast<std::size_t>(entry)].spacingM;
}

}  // namespace pcvr::render
