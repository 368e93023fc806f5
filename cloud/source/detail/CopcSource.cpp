// A COPC file as a LOD source: the octree of its hierarchy turned into the store's binary node
// table, so that the selector, the streamer and the renderer take it as they take a store.

#include "cloud/io/Copc.h"
#include "cloud/io/ValueRanges.h"
#include "cloud/source/Sources.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <tuple>

namespace pcvr::cloud {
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

class CopcSource final : public LodSource {
  public:
    const std::string& name() const override { return mFile->bytes().name(); }
    const char* kind() const override { return "copc"; }
    const StoreHeader& header() const override { return mHeader; }
    std::span<const StoreNode> nodes() const override { return mNodes; }
    double nodeSpacingM(std::uint32_t i) const override {
        return i < mSpacing.size() ? mSpacing[i] : 0.0;
    }

    Result<NodePoints> readNode(std::uint32_t index) const override {
        if (index >= mNodes.size())
            return badInput(name(), "",
                            "node " + std::to_string(index) + " out of range (" +
                                std::to_string(mNodes.size()) + " nodes)");
        const StoreNode& n = mNodes[index];
        NodePoints out;
        out.origin = n.origin;
        if (mEntry[index] < 0) return out;
        auto chunk = mFile->readNode(static_cast<std::size_t>(mEntry[index]));
        if (!chunk) {
            Error e = chunk.error();
            e.what = "node " + std::to_string(index) + ": " + e.what;
            return e;
        }
        return toNode(*chunk, index);
    }

    /** Node index's points from a decoded chunk: z scaled, every point finite and inside the
     *  node's octree cube (a damaged chunk that still decodes must not put stray points on the
     *  GPU), colours as RGBA16. */
    Result<NodePoints> toNode(PointChunk& chunk, std::uint32_t index) const {
        const StoreNode& n = mNodes[index];
        const Box3d& cube = mCube[index];
        NodePoints out;
        out.origin = n.origin;
        const std::size_t count = chunk.size();
        out.offsets.resize(count);
        for (std::size_t i = 0; i < count; ++i) {
            glm::dvec3 p = chunk.position[i];
            p.z *= mZScale;
            bool inside = true;
            for (int a = 0; a < 3; ++a) {
                const double pad = 1e-6 * (cube.max[a] - cube.min[a]) + mStep[a];
                inside = inside && p[a] >= cube.min[a] - pad && p[a] <= cube.max[a] + pad;
            }
            if (!inside)
                return badInputAt(name(), n.offset,
                                  "node " + std::to_string(index) + ": point " + std::to_string(i) +
                                      " lies outside its octree cube");
            out.offsets[i] = glm::vec3(p - out.origin);
        }
        if (mHeader.attributes & kRgb) {
            out.rgba16.resize(count);
            for (std::size_t i = 0; i < count; ++i)
                out.rgba16[i] = glm::u16vec4(chunk.rgb[i], 65535);
        }
        if (mHeader.attributes & kIntensity) out.intensity = std::move(chunk.intensity);
        if (mHeader.attributes & kClassification)
            out.classification = std::move(chunk.classification);
        return out;
    }

    Status build(std::unique_ptr<CopcFile> file, const SourceOptions& options);

  private:
    std::unique_ptr<CopcFile> mFile;
    double mZScale = 1.0;
    glm::dvec3 mStep{0.0};  ///< how far points may lie past their cube: the file's LAS scale
    StoreHeader mHeader;
    std::vector<StoreNode> mNodes;
    std::vector<int> mEntry;  ///< per node: its hierarchy entry, -1 for none
    std::vector<Box3d> mCube;
    std::vector<double> mSpacing;
};

Status CopcSource::build(std::unique_ptr<CopcFile> file, const SourceOptions& options) {
    mFile = std::move(file);
    mZScale = options.zScale;
    mStep = glm::abs(mFile->scale()) * glm::dvec3(1.0, 1.0, std::abs(mZScale)) + glm::dvec3(1e-9);
    const CloudHeader& h = mFile->header();
    const CopcInfo& info = mFile->info();
    const std::span<const CopcEntry> entries = mFile->entries();
    const std::string& name = mFile->bytes().name();
    if (!(info.halfSize > 0.0) || !std::isfinite(info.halfSize) || !std::isfinite(info.center.x) ||
        !std::isfinite(info.center.y) || !std::isfinite(info.center.z))
        return badInput(name, "", "the COPC info VLR gives no finite root cube");
    if (entries.empty()) return badInput(name, "", "the COPC hierarchy lists no node with points");

    // The header's box, widened by a thousandth (writers round it), clips the cubes: a root
    // cube may be far larger than the data.
    Box3d clip;
    if (h.headerBounds) {
        clip = *h.headerBounds;
        const glm::dvec3 pad = 1e-3 * (clip.max - clip.min) + glm::dvec3(1e-6);
        clip.min -= pad;
        clip.max += pad;
    }
    const auto cubeOf = [&](int level, int x, int y, int z) {
        const double size = 2.0 * info.halfSize / std::ldexp(1.0, level);
        const glm::dvec3 lo = info.center - glm::dvec3(info.halfSize) + glm::dvec3(x, y, z) * size;
        return Box3d{lo, lo + glm::dvec3(size)};
    };
    const auto scaled = [&](Box3d b) {
        b.min.z *= mZScale;
        b.max.z *= mZScale;
        if (b.min.z > b.max.z) std::swap(b.min.z, b.max.z);
        return b;
    };
    const auto clipped = [&](const Box3d& cube) {
        if (clip.empty()) return cube;
        Box3d b{glm::max(cube.min, clip.min), glm::min(cube.max, clip.max)};
        // A cube beside the data (it can hold only points the header's box leaves out).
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
        const auto [l, x, y, z] = k;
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
                              "COPC node " + copcKey(c) + ": key outside the octree");
        const int at = nodeOf({c.level, c.x, c.y, c.z});
        if (tree[static_cast<std::size_t>(at)].entry >= 0)
            return badInputAt(name, c.offset, "COPC node " + copcKey(c) + " is listed twice");
        tree[static_cast<std::size_t>(at)].entry = static_cast<int>(e);
    }
    if (!index.count({0, 0, 0, 0})) return badInput(name, "", "the COPC hierarchy has no root");
    for (std::size_t i = 0; i < tree.size(); ++i) tree[i].box = scaled(clipped(cubes[i]));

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
    mNodes.resize(order.size());
    mEntry.resize(order.size());
    mCube.resize(order.size());
    mSpacing.resize(order.size());
    std::uint64_t points = 0;
    std::uint32_t most = 0, depth = 0;
    for (std::size_t q = 0; q < order.size(); ++q) {
        const Building& b = tree[static_cast<std::size_t>(order[q])];
        StoreNode& n = mNodes[q];
        n.parent = parentOf[static_cast<std::size_t>(order[q])];
        // A child's cube, computed on its own, may round a hair past its parent's.
        n.bounds = b.box;
        if (n.parent >= 0) {
            const Box3d& p = mNodes[static_cast<std::size_t>(n.parent)].bounds;
            n.bounds =
                Box3d{glm::clamp(b.box.min, p.min, p.max), glm::clamp(b.box.max, p.min, p.max)};
        }
        n.origin = n.bounds.center();
        n.depth = static_cast<std::uint32_t>(depthOf[static_cast<std::size_t>(order[q])]);
        n.childCount = static_cast<std::uint32_t>(b.children.size());
        n.firstChild =
            b.children.empty() ? -1 : numberOf[static_cast<std::size_t>(b.children.front())];
        mEntry[q] = b.entry;
        mCube[q] = b.split ? b.box : scaled(cubes[static_cast<std::size_t>(order[q])]);
        mSpacing[q] = info.spacing / std::ldexp(1.0, b.spacingLevel);
        if (b.entry >= 0) {
            const CopcEntry& c = entries[static_cast<std::size_t>(b.entry)];
            n.points = c.points;
            n.offset = c.offset;
            n.byteSize = c.bytes;
            points += c.points;
            most = std::max(most, c.points);
        }
        depth = std::max(depth, n.depth);
    }

    mHeader.points = points;
    mHeader.nodeCount = static_cast<std::uint32_t>(mNodes.size());
    mHeader.nodePoints = most;
    mHeader.depth = depth;
    mHeader.attributes = h.attributes & kStoreAttributes;
    mHeader.colorDepth = (h.attributes & kRgb) ? 16 : 0;
    mHeader.crs = h.crs;
    mHeader.bounds = h.headerBounds ? scaled(*h.headerBounds) : mNodes.front().bounds;
    mHeader.fileSize = mFile->bytes().size();
    mHeader.units = h.units;
    if (mHeader.units && mZScale != 1.0) {
        // As a store built with z scaled says it: the vertical unit is the horizontal one now.
        mHeader.units->zScaled = mZScale;
        mHeader.units->verticalM = mHeader.units->horizontalM;
        mHeader.units->verticalName = mHeader.units->horizontalName;
    }
    // The root samples the whole cloud: its ranges stand for every point's.
    if (mEntry.front() >= 0) {
        auto chunk = mFile->readNode(static_cast<std::size_t>(mEntry.front()));
        if (!chunk) return chunk.error();
        for (glm::dvec3& p : chunk->position) p.z *= mZScale;
        RangeAccumulator ranges;
        ranges.add(*chunk);
        mHeader.ranges = ranges.ranges();
    }
    return Ok{};
}

}  // namespace

Result<std::unique_ptr<LodSource>> openCopc(std::shared_ptr<const ByteSource> bytes,
                                            const SourceOptions& options) {
    auto file = CopcFile::open(std::move(bytes));
    if (!file) return file.error();
    auto source = std::make_unique<CopcSource>();
    PCVR_TRY(source->build(std::move(file).value(), options));
    return std::unique_ptr<LodSource>(std::move(source));
}

}  // namespace pcvr::cloud
