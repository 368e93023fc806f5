// The octree's node table (cloud/source/detail/Octree.h): the COPC and EPT sources' shared tree.

#include "cloud/source/detail/Octree.h"

#include "cloud/io/Transformed.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <tuple>

namespace pcvr::cloud::detail {
namespace {

/** A node while the tree is built: an octree node with points (entry >= 0), an octree node
 *  without (entry -1, an ancestor of ones with), or a split of an octree node's children
 *  (split true). */
struct Building {
    int entry = -1;
    int level = 0;
    bool split = false;
    Box3d box;
    std::vector<int> children;  ///< octree children before the split, then at most two
    int spacingLevel = 0;       ///< the octree level whose spacing the node's box is drawn at
};

Box3d scaledZ(Box3d b, double zScale) {
    b.min.z *= zScale;
    b.max.z *= zScale;
    if (b.min.z > b.max.z) std::swap(b.min.z, b.max.z);
    return b;
}

}  // namespace

Result<OctreeTable> OctreeTable::build(const std::string& name, std::span<const CopcEntry> entries,
                                       const OctreeFrame& frame, const std::string& label) {
    OctreeTable t;
    t.zScale = frame.zScale;
    t.step = frame.step;
    if (!(frame.halfSize > 0.0) || !std::isfinite(frame.halfSize) ||
        !std::isfinite(frame.center.x) || !std::isfinite(frame.center.y) ||
        !std::isfinite(frame.center.z))
        return badInput(name, "", "no finite root cube");
    if (entries.empty()) return badInput(name, "", "the hierarchy lists no node with points");

    // The clip box, widened by a thousandth (writers round it): a root cube may be far larger
    // than the data.
    Box3d clip;
    if (frame.clip) {
        clip = *frame.clip;
        const glm::dvec3 pad = 1e-3 * (clip.max - clip.min) + glm::dvec3(1e-6);
        clip.min -= pad;
        clip.max += pad;
    }
    const auto cubeOf = [&](int level, int x, int y, int z) {
        const double size = 2.0 * frame.halfSize / std::ldexp(1.0, level);
        const glm::dvec3 lo =
            frame.center - glm::dvec3(frame.halfSize) + glm::dvec3(x, y, z) * size;
        return Box3d{lo, lo + glm::dvec3(size)};
    };
    const auto clipped = [&](const Box3d& cube) {
        if (clip.empty()) return cube;
        Box3d b{glm::max(cube.min, clip.min), glm::min(cube.max, clip.max)};
        // A cube beside the data (it can hold only points the clip box leaves out).
        for (int a = 0; a < 3; ++a)
            if (b.min[a] > b.max[a])
                b.min[a] = b.max[a] = std::clamp(cube.min[a], clip.min[a], clip.max[a]);
        return b;
    };

    // Octree nodes by key; ancestors without points are added so that every entry hangs under
    // the root.
    using Key = std::tuple<int, int, int, int>;
    std::map<Key, int> index;
    std::vector<Building> tree;
    std::vector<Box3d> cubes;
    const std::function<int(Key)> nodeOf = [&](Key k) -> int {
        if (auto it = index.find(k); it != index.end()) return it->second;
        const int l = std::get<0>(k), x = std::get<1>(k), y = std::get<2>(k), z = std::get<3>(k);
        const int at = static_cast<int>(tree.size());
        index.emplace(k, at);
        Building b;
        b.level = l;
        b.spacingLevel = l;
        tree.push_back(b);
        cubes.push_back(cubeOf(l, x, y, z));
        if (l > 0) {
            const int parent = nodeOf({l - 1, x >> 1, y >> 1, z >> 1});
            tree[static_cast<std::size_t>(parent)].children.push_back(at);
        }
        return at;
    };
    for (std::size_t e = 0; e < entries.size(); ++e) {
        const CopcEntry& c = entries[e];
        const std::int64_t cells = std::int64_t{1} << std::clamp(c.level, 0, 62);
        if (c.level < 0 || c.level > 30 || c.x < 0 || c.y < 0 || c.z < 0 || c.x >= cells ||
            c.y >= cells || c.z >= cells)
            return badInputAt(name, c.offset,
                              label + " " + copcKey(c) + ": key outside the octree");
        const int at = nodeOf({c.level, c.x, c.y, c.z});
        if (tree[static_cast<std::size_t>(at)].entry >= 0)
            return badInputAt(name, c.offset, label + " " + copcKey(c) + " is listed twice");
        tree[static_cast<std::size_t>(at)].entry = static_cast<int>(e);
    }
    if (!index.count({0, 0, 0, 0})) return badInput(name, "", "the hierarchy has no root");
    for (std::size_t i = 0; i < tree.size(); ++i)
        tree[i].box = scaledZ(clipped(cubes[i]), frame.zScale);

    // Binary splits: an octree node's children (octant bits x 1, y 2, z 4 of the child key)
    // halved along x, then y, then z, wherever both halves hold children.
    const auto octant = [&](int child, int axis) {
        return cubes[static_cast<std::size_t>(child)].center()[axis];
    };
    std::function<std::vector<int>(std::vector<int>, int, int)> split =
        [&](std::vector<int> members, int axis, int spacingLevel) -> std::vector<int> {
        if (members.size() <= 2) return members;
        for (; axis < 3; ++axis) {
            const double mid = [&] {
                double lo = 1e300, hi = -1e300;
                for (int m : members) {
                    lo = std::min(lo, octant(m, axis));
                    hi = std::max(hi, octant(m, axis));
                }
                return 0.5 * (lo + hi);
            }();
            std::vector<int> low, high;
            for (int m : members) (octant(m, axis) < mid ? low : high).push_back(m);
            if (low.empty() || high.empty()) continue;
            std::vector<int> halves;
            for (std::vector<int>* side : {&low, &high}) {
                if (side->size() == 1) {
                    halves.push_back(side->front());
                    continue;
                }
                Building v;
                v.split = true;
                v.spacingLevel = spacingLevel;
                for (int m : *side) v.box.extend(tree[static_cast<std::size_t>(m)].box);
                v.children = split(*side, axis + 1, spacingLevel);
                const int at = static_cast<int>(tree.size());
                tree.push_back(v);
                cubes.push_back(v.box);
                halves.push_back(at);
            }
            return halves;
        }
        return members;  // cannot happen for distinct octants
    };
    const std::size_t octreeNodes = tree.size();
    for (std::size_t i = 0; i < octreeNodes; ++i) {
        std::vector<int> halves = split(tree[i].children, 0, tree[i].level);
        tree[i].children = std::move(halves);
    }

    // Breadth-first numbering from the root.
    const int root = index.at({0, 0, 0, 0});
    std::vector<int> order{root};
    std::vector<int> parentOf(tree.size(), -1), depthOf(tree.size(), 0);
    for (std::size_t q = 0; q < order.size(); ++q)
        for (int c : tree[static_cast<std::size_t>(order[q])].children) {
            parentOf[static_cast<std::size_t>(c)] = static_cast<int>(q);
            depthOf[static_cast<std::size_t>(c)] = depthOf[static_cast<std::size_t>(order[q])] + 1;
            order.push_back(c);
        }
    std::vector<int> numberOf(tree.size(), -1);
    for (std::size_t q = 0; q < order.size(); ++q)
        numberOf[static_cast<std::size_t>(order[q])] = static_cast<int>(q);
    t.nodes.resize(order.size());
    t.entry.resize(order.size());
    t.cube.resize(order.size());
    t.spacing.resize(order.size());
    for (std::size_t q = 0; q < order.size(); ++q) {
        const Building& b = tree[static_cast<std::size_t>(order[q])];
        StoreNode& n = t.nodes[q];
        n.parent = parentOf[static_cast<std::size_t>(order[q])];
        // A child's cube, computed on its own, may round a hair past its parent's.
        n.bounds = b.box;
        if (n.parent >= 0) {
            const Box3d& p = t.nodes[static_cast<std::size_t>(n.parent)].bounds;
            n.bounds =
                Box3d{glm::clamp(b.box.min, p.min, p.max), glm::clamp(b.box.max, p.min, p.max)};
        }
        n.origin = n.bounds.center();
        n.depth = static_cast<std::uint32_t>(depthOf[static_cast<std::size_t>(order[q])]);
        n.childCount = static_cast<std::uint32_t>(b.children.size());
        n.firstChild =
            b.children.empty() ? -1 : numberOf[static_cast<std::size_t>(b.children.front())];
        t.entry[q] = b.entry;
        t.cube[q] =
            b.split ? b.box : scaledZ(cubes[static_cast<std::size_t>(order[q])], frame.zScale);
        t.spacing[q] = frame.rootSpacing / std::ldexp(1.0, b.spacingLevel);
        if (b.entry >= 0) {
            const CopcEntry& c = entries[static_cast<std::size_t>(b.entry)];
            n.points = c.points;
            n.offset = c.offset;
            n.byteSize = c.bytes;
        }
    }
    return t;
}

void OctreeTable::fill(StoreHeader& header, const OctreeFrame& frame) const {
    std::uint64_t points = 0;
    std::uint32_t most = 0, depth = 0;
    for (const StoreNode& n : nodes) {
        points += n.points;
        most = std::max(most, n.points);
        depth = std::max(depth, n.depth);
    }
    header.points = points;
    header.nodeCount = static_cast<std::uint32_t>(nodes.size());
    header.nodePoints = most;
    header.depth = depth;
    header.bounds = frame.clip ? scaledZ(*frame.clip, frame.zScale) : nodes.front().bounds;
}

Result<NodePoints> OctreeTable::toNode(PointChunk& chunk, std::uint32_t index,
                                       std::uint32_t attributes, const Error& at) const {
    const StoreNode& n = nodes[index];
    const Box3d& c = cube[index];
    NodePoints out;
    out.origin = n.origin;
    const std::size_t count = chunk.size();
    out.offsets.resize(count);
    for (std::size_t i = 0; i < count; ++i) {
        glm::dvec3 p = chunk.position[i];
        p.z *= zScale;
        bool inside = true;
        for (int a = 0; a < 3; ++a) {
            const double pad = 1e-6 * (c.max[a] - c.min[a]) + step[a];
            inside = inside && p[a] >= c.min[a] - pad && p[a] <= c.max[a] + pad;
        }
        if (!inside) {
            Error e = at;
            e.what += "point " + std::to_string(i) + " lies outside its octree cube";
            return e;
        }
        out.offsets[i] = glm::vec3(p - out.origin);
    }
    if (attributes & kRgb) {
        out.rgba16.resize(count);
        for (std::size_t i = 0; i < count; ++i) out.rgba16[i] = glm::u16vec4(chunk.rgb[i], 65535);
    }
    if (attributes & kIntensity) out.intensity = std::move(chunk.intensity);
    if (attributes & kClassification) out.classification = std::move(chunk.classification);
    return out;
}

double zScaleOf(const SourceOptions& options, const std::optional<LinearUnits>& units,
                const std::string& name) {
    if (!options.zIntoHorizontalUnit) return options.zScale;
    if (!units || units->geographic || units->geocentric || !units->horizontalM ||
        !units->verticalM)
        return 1.0;
    const double zScale = zScaleFor(*units->horizontalM, *units->verticalM);
    if (zScale != 1.0) logZScaled(name, *units->horizontalM, *units->verticalM, zScale);
    return zScale;
}

void scaleUnits(std::optional<LinearUnits>& units, double zScale) {
    if (!units || zScale == 1.0) return;
    units->zScaled = zScale;
    units->verticalM = units->horizontalM;
    units->verticalName = units->horizontalName;
}

}  // namespace pcvr::cloud::detail
