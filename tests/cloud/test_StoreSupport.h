#pragma once
// Helpers shared by the store tests: build from in-memory chunks, read every node back, check
// the tree's invariants.

#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <vector>

namespace pcvr::test {

/** A reader over points held in memory, handing them out in chunks of at most maxPoints. */
class ChunkReader : public cloud::PointReader {
  public:
    explicit ChunkReader(cloud::PointChunk points) : mPoints(std::move(points)) {
        mHeader.format = "memory";
        mHeader.attributes = mPoints.attributes;
        mHeader.declaredPoints = mPoints.size();
    }
    const cloud::CloudHeader& header() const override { return mHeader; }
    Result<std::size_t> read(cloud::PointChunk& out, std::size_t maxPoints) override {
        out.reset(mPoints.attributes);
        const std::size_t n = std::min(maxPoints, mPoints.size() - mAt);
        for (std::size_t i = 0; i < n; ++i) out.appendFrom(mPoints, mAt + i);
        mAt += n;
        return n;
    }

  private:
    cloud::CloudHeader mHeader;
    cloud::PointChunk mPoints;
    std::size_t mAt = 0;
};

/** n random points in the box origin + [0, size), with RGB and a unique id per point in
 *  intensity + 65536 * classification, so that stored points can be matched to input points. */
inline cloud::PointChunk idCloud(std::size_t n, const glm::dvec3& origin, const glm::dvec3& size,
                                 std::uint32_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    cloud::PointChunk c;
    c.reset(cloud::kIntensity | cloud::kClassification | cloud::kRgb);
    for (std::size_t i = 0; i < n; ++i) {
        c.position.push_back(origin + glm::dvec3(u(rng), u(rng), u(rng)) * size);
        c.intensity.push_back(static_cast<std::uint16_t>(i & 0xFFFF));
        c.classification.push_back(static_cast<std::uint8_t>(i >> 16));
        c.rgb.push_back(glm::u16vec3(i % 251, (i / 7) % 253, (i / 13) % 255));
    }
    return c;
}

/** Flips bits of the byte at `at` of a file in place (damage behind the format's back). */
inline void flipByte(const std::filesystem::path& file, std::uint64_t at, unsigned char mask) {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(static_cast<std::streamoff>(at));
    const char c = static_cast<char>(f.get() ^ mask);
    f.seekp(static_cast<std::streamoff>(at));
    f.put(c);
}

/** Builds a store from chunks, one input per chunk. */
inline Result<cloud::BuildStats> buildFromChunks(const std::vector<cloud::PointChunk>& chunks,
                                                 const std::filesystem::path& store,
                                                 const cloud::BuildOptions& options,
                                                 const cloud::BuildProgressFn& progress = {}) {
    const cloud::InputOpener open =
        [&](std::size_t i) -> Result<std::unique_ptr<cloud::PointReader>> {
        return std::unique_ptr<cloud::PointReader>(std::make_unique<ChunkReader>(chunks[i]));
    };
    return cloud::buildStore(chunks.size(), open, store, options, progress);
}

/** One stored point, decoded, with the offset it was stored as. */
struct BuiltPoint {
    glm::dvec3 position{0.0};
    glm::vec3 offset{0.0f};
    glm::u16vec3 rgb{0};
    std::uint16_t intensity = 0;
    std::uint8_t classification = 0;
    std::uint32_t node = 0;
};

/** Every point of every node (checksums verified by readNode). */
inline Result<std::vector<BuiltPoint>> readAllNodes(const cloud::Store& store) {
    std::vector<BuiltPoint> out;
    for (std::uint32_t i = 0; i < store.nodes().size(); ++i) {
        auto node = store.readNode(i);
        if (!node) return node.error();
        for (std::size_t j = 0; j < node->size(); ++j) {
            BuiltPoint p;
            p.position = node->position(j);
            p.offset = node->offsets[j];
            if (!node->rgba8.empty())
                p.rgb = glm::u16vec3(node->rgba8[j].r, node->rgba8[j].g, node->rgba8[j].b);
            if (!node->rgba16.empty())
                p.rgb = glm::u16vec3(node->rgba16[j].r, node->rgba16[j].g, node->rgba16[j].b);
            if (!node->intensity.empty()) p.intensity = node->intensity[j];
            if (!node->classification.empty()) p.classification = node->classification[j];
            p.node = i;
            out.push_back(p);
        }
    }
    return out;
}

/** Node sizes (all K but one, unless merged), links, depths, boxes: a child's box inside its
 * parent's, every point inside its node's box (within float precision), siblings separated by a
 * plane. */
inline void expectTreeInvariants(const cloud::Store& store) {
    const cloud::StoreHeader& h = store.header();
    const auto nodes = store.nodes();
    ASSERT_EQ(nodes.size(), h.nodeCount);
    std::uint64_t total = 0;
    int partial = 0;
    std::uint32_t depth = 0;
    const auto inside = [](const Box3d& inner, const Box3d& outer) {
        for (int a = 0; a < 3; ++a)
            if (inner.min[a] < outer.min[a] || inner.max[a] > outer.max[a]) return false;
        return true;
    };
    EXPECT_TRUE(inside(nodes[0].bounds, h.bounds));
    for (std::uint32_t i = 0; i < nodes.size(); ++i) {
        const cloud::StoreNode& n = nodes[i];
        total += n.points;
        // Merged stores: the tiles' roots and the nodes above them hold fewer points.
        if (n.points != h.nodePoints && !h.merged) {
            ++partial;
            EXPECT_EQ(n.childCount, 0u) << "node " << i;
        }
        depth = std::max(depth, n.depth);
        for (std::uint32_t c = 0; c < n.childCount; ++c) {
            const cloud::StoreNode& child = nodes[n.firstChild + c];
            EXPECT_EQ(child.parent, static_cast<std::int32_t>(i));
            EXPECT_EQ(child.depth, n.depth + 1);
            EXPECT_TRUE(inside(child.bounds, n.bounds)) << "node " << n.firstChild + c;
        }
        if (n.childCount == 2) {
            const Box3d& l = nodes[n.firstChild].bounds;
            const Box3d& r = nodes[n.firstChild + 1].bounds;
            bool separated = false;
            for (int a = 0; a < 3; ++a) separated = separated || l.max[a] <= r.min[a];
            EXPECT_TRUE(separated) << "children of node " << i << " overlap";
        }
        auto pts = store.readNode(i);
        ASSERT_TRUE(pts.ok()) << pts.error().message();
        Box3d grown = n.bounds;
        const glm::dvec3 slack = glm::abs(n.bounds.size()) * 1e-6 + 1e-9;
        grown.min -= slack + glm::abs(n.bounds.min) * 1e-7;
        grown.max += slack + glm::abs(n.bounds.max) * 1e-7;
        for (std::size_t j = 0; j < pts->size(); ++j)
            ASSERT_TRUE(grown.contains(pts->position(j))) << "node " << i << " point " << j;
    }
    EXPECT_EQ(total, h.points);
    EXPECT_LE(partial, 1);
    EXPECT_EQ(depth, h.depth);
}

}  // namespace pcvr::test
