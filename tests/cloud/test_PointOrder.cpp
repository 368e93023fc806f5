// The order of a node's points (cloud/store/detail/PointOrder.h): Morton codes, an order that
// depends on the points alone, batches shuffled whole, and stores built from real data whose
// batches are spatially compact.

#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "cloud/store/detail/PointOrder.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace pcvr::cloud::detail {
namespace {

/** n points in a 10 m cube, each with a unique key. */
std::vector<BuildPoint> randomPoints(std::size_t n, std::uint32_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 10.0);
    std::vector<BuildPoint> pts(n);
    for (std::size_t i = 0; i < n; ++i) {
        pts[i] = {{u(rng), u(rng), u(rng)}, {0, 0, 0}, 0, hash50(i) << 8};
    }
    return pts;
}

std::vector<std::uint64_t> keysOf(std::span<const BuildPoint> pts) {
    std::vector<std::uint64_t> keys;
    for (const BuildPoint& p : pts) keys.push_back(p.meta);
    return keys;
}

TEST(PointOrder, MortonCodeInterleavesTheBitsOfEachAxis) {
    EXPECT_EQ(mortonCode(0, 0, 0), 0u);
    EXPECT_EQ(mortonCode(1, 0, 0), 1u);
    EXPECT_EQ(mortonCode(0, 1, 0), 2u);
    EXPECT_EQ(mortonCode(0, 0, 1), 4u);
    EXPECT_EQ(mortonCode(2, 0, 0), 8u);
    // x = 011, y = 101, z = 110: bits 0 and 3 from x, 1 and 7 from y, 5 and 8 from z.
    EXPECT_EQ(mortonCode(3, 5, 6), 0b1'1010'1011u);
    EXPECT_EQ(mortonCode(0x1FFFFF, 0x1FFFFF, 0x1FFFFF), (std::uint64_t{1} << 63) - 1);
    // Bits above the 21st are ignored.
    EXPECT_EQ(mortonCode(0x200001, 0, 0), 1u);
}

TEST(PointOrder, MortonDependsOnThePointsNotTheirOrder) {
    std::vector<BuildPoint> pts = randomPoints(5000, 3);
    // Duplicate positions: ties go by key.
    for (int i = 0; i < 50; ++i)
        std::copy(pts[0].pos, pts[0].pos + 3, pts[static_cast<std::size_t>(100 + i)].pos);
    std::vector<BuildPoint> a, b;
    const auto first = keysOf(orderPoints(pts, PointOrder::Morton, 1, a));
    std::reverse(pts.begin(), pts.end());
    const auto second = keysOf(orderPoints(pts, PointOrder::Morton, 1, b));
    EXPECT_EQ(first, second);
    // A permutation of the input.
    auto sorted = first;
    std::sort(sorted.begin(), sorted.end());
    auto input = keysOf(pts);
    std::sort(input.begin(), input.end());
    EXPECT_EQ(sorted, input);
    // Consecutive points are near each other: the mean step is far below a random order's
    // (about 5 m in a 10 m cube).
    double step = 0.0;
    for (std::size_t i = 1; i < a.size(); ++i)
        step += glm::distance(glm::dvec3(a[i].pos[0], a[i].pos[1], a[i].pos[2]),
                              glm::dvec3(a[i - 1].pos[0], a[i - 1].pos[1], a[i - 1].pos[2]));
    EXPECT_LT(step / static_cast<double>(a.size() - 1), 1.0);
}

TEST(PointOrder, DegenerateNodesStillGetAnOrder) {
    // Every point at one position, and a single point: no extent to scale by.
    std::vector<BuildPoint> pts = randomPoints(300, 5);
    for (BuildPoint& p : pts) p.pos[0] = p.pos[1] = p.pos[2] = 7.5;
    std::vector<BuildPoint> out;
    const auto keys = keysOf(orderPoints(pts, PointOrder::Morton, 1, out));
    EXPECT_TRUE(std::is_sorted(keys.begin(), keys.end()));
    EXPECT_EQ(orderPoints(std::span(pts).first(1), PointOrder::ShuffledMorton, 1, out).size(), 1u);
    EXPECT_TRUE(orderPoints({}, PointOrder::ShuffledMorton, 1, out).empty());
}

// The radix sort against a plain comparison sort of (cell code, key), over points many of
// which share a cell: points on a coarse lattice and exact duplicates.
TEST(PointOrder, MortonSortsByCellThenKey) {
    std::vector<BuildPoint> pts = randomPoints(20000, 5);
    for (std::size_t i = 0; i < pts.size(); i += 3)
        for (double& c : pts[i].pos) c = std::floor(c * 4.0) / 4.0;
    for (std::size_t i = 1; i < 400; ++i) std::copy(pts[0].pos, pts[0].pos + 3, pts[i].pos);
    Box3d box;
    for (const BuildPoint& p : pts) box.extend(glm::dvec3(p.pos[0], p.pos[1], p.pos[2]));
    const double cells = double(1u << kOrderCellBits);
    auto code = [&](const BuildPoint& p) {
        std::uint32_t c[3];
        for (int a = 0; a < 3; ++a)
            c[a] = static_cast<std::uint32_t>(
                std::clamp((p.pos[a] - box.min[a]) * ((cells - 1.0) / (box.max[a] - box.min[a])),
                           0.0, cells - 1.0));
        return mortonCode(c[0], c[1], c[2]);
    };
    std::vector<BuildPoint> expected = pts;
    std::sort(expected.begin(), expected.end(), [&](const BuildPoint& a, const BuildPoint& b) {
        const std::uint64_t ca = code(a), cb = code(b);
        return ca != cb ? ca < cb : a.meta < b.meta;
    });
    std::vector<BuildPoint> out;
    EXPECT_EQ(keysOf(orderPoints(pts, PointOrder::Morton, 1, out)), keysOf(expected));
}

TEST(PointOrder, ShuffledMortonMovesWholeBatches) {
    const std::size_t batches = 40, tail = 37;
    const std::vector<BuildPoint> pts = randomPoints(batches * kOrderBatchPoints + tail, 11);
    std::vector<BuildPoint> m, s, again, other;
    const auto morton = keysOf(orderPoints(pts, PointOrder::Morton, 1, m));
    const auto shuffled = keysOf(orderPoints(pts, PointOrder::ShuffledMorton, 9, s));
    const auto repeated = keysOf(orderPoints(pts, PointOrder::ShuffledMorton, 9, again));
    const auto reseeded = keysOf(orderPoints(pts, PointOrder::ShuffledMorton, 10, other));
    EXPECT_EQ(shuffled, repeated);
    EXPECT_NE(shuffled, reseeded);
    // The partial batch stays last, so batches keep their alignment.
    EXPECT_TRUE(std::equal(shuffled.end() - tail, shuffled.end(), morton.end() - tail));
    // Every full batch is a whole batch of the Morton order, each used once, not all in place.
    std::vector<bool> used(batches, false);
    std::size_t moved = 0;
    for (std::size_t b = 0; b < batches; ++b) {
        const auto at = shuffled.begin() + static_cast<std::ptrdiff_t>(b * kOrderBatchPoints);
        const auto it = std::find(morton.begin(), morton.end(), *at);
        const std::size_t index = static_cast<std::size_t>(it - morton.begin());
        ASSERT_EQ(index % kOrderBatchPoints, 0u) << "batch " << b << " does not start a batch";
        const std::size_t from = index / kOrderBatchPoints;
        ASSERT_LT(from, batches);
        EXPECT_FALSE(used[from]);
        used[from] = true;
        EXPECT_TRUE(std::equal(at, at + kOrderBatchPoints, it));
        moved += from != b;
    }
    EXPECT_GT(moved, batches / 2);
}

TEST(PointOrder, BuildOrderIsLeftAlone) {
    const std::vector<BuildPoint> pts = randomPoints(200, 2);
    std::vector<BuildPoint> out;
    const auto same = orderPoints(pts, PointOrder::Build, 1, out);
    EXPECT_EQ(same.data(), pts.data());
    EXPECT_EQ(same.size(), pts.size());
}

/** Over every batch of kOrderBatchPoints points of every node with at least 4 batches: the mean
 *  of the batch's bounding-box diagonal over the node's. */
double batchSpread(const Store& store) {
    double sum = 0.0;
    int count = 0;
    for (std::uint32_t i = 0; i < store.nodes().size(); ++i) {
        auto node = store.readNode(i);
        EXPECT_TRUE(node.ok());
        if (!node.ok() || node->offsets.size() < 4 * kOrderBatchPoints) continue;
        Box3d all;
        for (const glm::vec3& o : node->offsets) all.extend(glm::dvec3(o));
        const double diagonal = glm::length(all.max - all.min);
        for (std::size_t b = 0; b + kOrderBatchPoints <= node->offsets.size();
             b += kOrderBatchPoints) {
            Box3d box;
            for (std::size_t k = b; k < b + kOrderBatchPoints; ++k)
                box.extend(glm::dvec3(node->offsets[k]));
            sum += glm::length(box.max - box.min) / diagonal;
            ++count;
        }
    }
    EXPECT_GT(count, 50);
    return count ? sum / count : 1.0;
}

// Real data (autzen, 110,000 points): by default a store keeps each node's batches compact
// (measured: a batch's box has 0.33 of its node's diagonal on average, against 0.87 in the
// builder's own order),
// and every point is still stored.
TEST(PointOrder, StoreBatchesAreCompactOnRealData) {
    const auto dir = test::scratchDir("PointOrder.Store");
    const std::filesystem::path input = test::sharedData("las/autzen_trim.las");
    BuildOptions options;
    options.nodePoints = 4096;
    double spread[2] = {};
    std::uint64_t points[2] = {};
    for (const PointOrder order : {PointOrder::Build, PointOrder::ShuffledMorton}) {
        options.order = order;
        const auto path = dir / (order == PointOrder::Build ? "build.pcvr" : "shuffled.pcvr");
        auto stats = buildStore(std::span(&input, 1), path, options);
        ASSERT_TRUE(stats.ok()) << stats.error().message();
        auto store = Store::open(path);
        ASSERT_TRUE(store.ok()) << store.error().message();
        const int k = order == PointOrder::Build ? 0 : 1;
        spread[k] = batchSpread(**store);
        for (const StoreNode& n : (*store)->nodes()) points[k] += n.points;
    }
    EXPECT_EQ(points[0], 110'000u);
    EXPECT_EQ(points[1], points[0]);
    EXPECT_LT(spread[1], 0.5);
    EXPECT_LT(spread[1], 0.5 * spread[0]);
}

}  // namespace
}  // namespace pcvr::cloud::detail
