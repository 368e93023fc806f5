#include "cloud/store/Selector.h"
#include "cloud/store/detail/SelectorSynthetic.h"
#include "tests/cloud/test_StoreSupport.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <glm/gtc/quaternion.hpp>

#include <cmath>
#include <limits>
#include <map>
#include <set>

namespace pcvr::cloud {
namespace {

using Nodes = std::vector<StoreNode>;

/** A 1000 x 1000 pixel eye with a 90 degree field of view at position, looking along dir. */
View eyeAt(const glm::dvec3& position, const glm::dvec3& dir, int size = 1000) {
    View v;
    v.eyeInWorld.position = position;
    v.eyeInWorld.orientation = glm::quatLookAtRH(glm::normalize(dir), glm::dvec3(0.0, 0.0, 1.0));
    v.width = size;
    v.height = size;
    return v;
}

Box3d box(const glm::dvec3& min, const glm::dvec3& max) {
    Box3d b;
    b.extend(min);
    b.extend(max);
    return b;
}

/** A cube of side `side` centred at c. */
Box3d cube(const glm::dvec3& c, double side) {
    return box(c - side * 0.5, c + side * 0.5);
}

Selection run(Selector& selector, const std::vector<Nodes>& clouds, std::span<const View> views) {
    std::vector<std::span<const StoreNode>> spans(clouds.begin(), clouds.end());
    Selection out;
    selector.select(spans, views, out);
    return out;
}

Selection run(const SelectorSettings& settings, const std::vector<Nodes>& clouds,
              std::span<const View> views) {
    Selector selector(settings);
    return run(selector, clouds, views);
}

std::set<std::uint32_t> nodesOf(const Selection& s, std::uint32_t cloud) {
    std::set<std::uint32_t> out;
    for (const SelectedNode& n : s.nodes)
        if (n.cloud == cloud) out.insert(n.node);
    return out;
}

/** Every selected node's parent is selected and was taken before it. */
void expectParentsFirst(const Selection& s, const std::vector<Nodes>& clouds) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> rank;
    for (std::uint32_t i = 0; i < s.nodes.size(); ++i)
        rank[{s.nodes[i].cloud, s.nodes[i].node}] = i;
    for (const SelectedNode& n : s.nodes) {
        const std::int32_t parent = clouds[n.cloud][n.node].parent;
        if (parent < 0) continue;
        auto it = rank.find({n.cloud, static_cast<std::uint32_t>(parent)});
        ASSERT_NE(it, rank.end()) << "node " << n.node << " without its parent " << parent;
        EXPECT_LT(it->second, rank.at({n.cloud, n.node}));
    }
}

TEST(Selector, NoUsableViewSelectsNothing) {
    const std::vector<Nodes> clouds{detail::syntheticNodeTable(cube({0, 10, 0}, 4), 15, 100)};
    std::vector<View> views{eyeAt({0, 0, 0}, {0, 1, 0})};
    views[0].width = 0;
    EXPECT_TRUE(run(SelectorSettings{}, clouds, views).nodes.empty());
    views[0] = eyeAt({0, 0, 0}, {0, 1, 0});
    views[0].fov.left = views[0].fov.right;  // an empty field of view
    EXPECT_TRUE(run(SelectorSettings{}, clouds, views).nodes.empty());
    EXPECT_TRUE(run(SelectorSettings{}, clouds, std::span<const View>{}).nodes.empty());
}

TEST(Selector, CloudBehindTheEyeIsCulled) {
    const std::vector<Nodes> clouds{detail::syntheticNodeTable(cube({0, -10, 0}, 4), 15, 100)};
    const View view = eyeAt({0, 0, 0}, {0, 1, 0});
    const Selection s = run(SelectorSettings{}, clouds, std::span(&view, 1));
    EXPECT_TRUE(s.nodes.empty());
    EXPECT_EQ(s.visited, 1u);
}

TEST(Selector, FrustumSidesCullAtTheirTangent) {
    // 90 degrees: a small box at 10 m ahead is visible up to 10 m to the side, not beyond.
    const View view = eyeAt({0, 0, 0}, {0, 1, 0});
    const auto seen = [&](double x) {
        const std::vector<Nodes> clouds{detail::syntheticNodeTable(cube({x, 10, 0}, 0.2), 1, 10)};
        return !run(SelectorSettings{}, clouds, std::span(&view, 1)).nodes.empty();
    };
    EXPECT_TRUE(seen(0.0));
    EXPECT_TRUE(seen(9.95));
    EXPECT_TRUE(seen(-9.95));
    EXPECT_FALSE(seen(10.3));
    EXPECT_FALSE(seen(-10.3));
}

TEST(Selector, NearPlaneCullsWhatIsCloserThanIt) {
    View view = eyeAt({0, 0, 0}, {0, 1, 0});
    view.nearM = 0.5;
    const std::vector<Nodes> close{detail::syntheticNodeTable(cube({0, 0.2, 0}, 0.1), 1, 10)};
    EXPECT_TRUE(run(SelectorSettings{}, close, std::span(&view, 1)).nodes.empty());
    view.nearM = 0.05;
    EXPECT_EQ(run(SelectorSettings{}, close, std::span(&view, 1)).nodes.size(), 1u);
}

TEST(Selector, UnionOfTheViewsFrusta) {
    // Two clouds, one east and one west; each eye looks at one of them.
    const std::vector<Nodes> clouds{detail::syntheticNodeTable(cube({20, 0, 0}, 4), 7, 100),
                                    detail::syntheticNodeTable(cube({-20, 0, 0}, 4), 7, 100)};
    const std::array<View, 2> views{eyeAt({0.032, 0, 0}, {1, 0, 0}),
                                    eyeAt({-0.032, 0, 0}, {-1, 0, 0})};
    const Selection left = run(SelectorSettings{}, clouds, std::span(views.data(), 1));
    EXPECT_FALSE(nodesOf(left, 0).empty());
    EXPECT_TRUE(nodesOf(left, 1).empty());
    const Selection both = run(SelectorSettings{}, clouds, views);
    EXPECT_FALSE(nodesOf(both, 0).empty());
    EXPECT_FALSE(nodesOf(both, 1).empty());
    // Symmetric: both clouds get the same nodes.
    EXPECT_EQ(nodesOf(both, 0), nodesOf(both, 1));
}

TEST(Selector, BudgetIsSharedByEveryCloudAndParentsComeFirst) {
    // Two identical trees side by side ahead of the eye, the near one larger on screen.
    const std::vector<Nodes> clouds{detail::syntheticNodeTable(cube({-3, 8, 0}, 4), 1023, 1000),
                                    detail::syntheticNodeTable(cube({3, 16, 0}, 4), 1023, 1000)};
    const View view = eyeAt({0, 0, 0}, {0, 1, 0});
    SelectorSettings settings;
    settings.pointBudget = 40'500;
    settings.pointsPerPixel = 100.0;  // everything wants refining: only the budget limits
    const Selection s = run(settings, clouds, std::span(&view, 1));
    EXPECT_EQ(s.points, 40'000u);
    EXPECT_EQ(s.nodes.size(), 40u);
    EXPECT_TRUE(s.budgetReached);
    std::uint64_t sum = 0;
    for (const SelectedNode& n : s.nodes) sum += n.points;
    EXPECT_EQ(sum, s.points);
    expectParentsFirst(s, clouds);
    EXPECT_GT(nodesOf(s, 0).size(), nodesOf(s, 1).size());
    EXPECT_FALSE(nodesOf(s, 1).empty());

    settings.pointBudget = 999;  // not even a root fits
    const Selection none = run(settings, clouds, std::span(&view, 1));
    EXPECT_TRUE(none.nodes.empty());
    EXPECT_TRUE(none.budgetReached);
}

TEST(Selector, NodeThatDoesNotFitIsSkippedButSmallerOnesStillFit) {
    Nodes big = detail::syntheticNodeTable(cube({0, 10, 0}, 4), 1, 5000);
    Nodes small = detail::syntheticNodeTable(cube({0, 30, 0}, 1), 1, 100);
    const View view = eyeAt({0, 0, 0}, {0, 1, 0});
    SelectorSettings settings;
    settings.pointBudget = 1000;
    const Selection s = run(settings, {big, small}, std::span(&view, 1));
    ASSERT_EQ(s.nodes.size(), 1u);
    EXPECT_EQ(s.nodes[0].cloud, 1u);
    EXPECT_TRUE(s.budgetReached);
}

TEST(Selector, RanksFollowProjectedSize) {
    const std::vector<Nodes> clouds{detail::syntheticNodeTable(cube({0, 10, 0}, 8), 255, 10)};
    const View view = eyeAt({0, 0, 0}, {0, 1, 0});
    SelectorSettings settings;
    settings.pointBudget = 10 * 40;
    const Selection s = run(settings, clouds, std::span(&view, 1));
    ASSERT_EQ(s.nodes.size(), 40u);
    // nodes is in priority order: each node taken had the largest priority in the queue, so a
    // rise from one node to the next can only come from a child queued when the node before it
    // was taken.
    for (std::size_t r = 1; r < s.nodes.size(); ++r) {
        const SelectedNode& prev = s.nodes[r - 1];
        const SelectedNode& cur = s.nodes[r];
        if (cur.priority > prev.priority) {
            EXPECT_EQ(clouds[0][cur.node].parent, static_cast<std::int32_t>(prev.node));
        }
    }
    // The root is the largest thing on screen.
    EXPECT_EQ(s.nodes[0].node, 0u);
}

TEST(Selector, DetailStopsNearOnePointPerPixel) {
    // A 2 m cube of 10,000 points: its sphere (radius sqrt(3) m) covers pi * (500 * tan)^2
    // pixels. At 100 m that is about 24 pixels: the root alone, children never tested.
    const std::vector<Nodes> clouds{detail::syntheticNodeTable(cube({0, 0, 0}, 2), 1023, 10'000)};
    SelectorSettings settings;
    settings.pointBudget = 1u << 30;
    const View far = eyeAt({0, -100, 0}, {0, 1, 0});
    const Selection s = run(settings, clouds, std::span(&far, 1));
    ASSERT_EQ(s.nodes.size(), 1u);
    EXPECT_EQ(s.visited, 1u);
    const double expectRadiusPx = 500.0 * std::tan(std::asin(std::sqrt(3.0) / 100.0));
    EXPECT_NEAR(s.nodes[0].priority, expectRadiusPx, 1e-9);
    EXPECT_FALSE(s.budgetReached);

    // Closer, the root's disc holds more pixels than points: it refines, and the children of
    // the children are denser again, so the cut stops somewhere inside the tree.
    const View near = eyeAt({0, -10, 0}, {0, 1, 0});
    const Selection n = run(settings, clouds, std::span(&near, 1));
    EXPECT_GT(n.nodes.size(), 1u);
    EXPECT_LT(n.nodes.size(), 1023u);
    for (const SelectedNode& node : n.nodes) {
        const std::int32_t parent = clouds[0][node.node].parent;
        if (parent < 0) continue;
        const auto it = std::find_if(n.nodes.begin(), n.nodes.end(), [&](const SelectedNode& x) {
            return x.node == static_cast<std::uint32_t>(parent);
        });
        ASSERT_NE(it, n.nodes.end());
        // Its parent was sparser than a point per pixel.
        EXPECT_LT(10'000.0, 3.14159265358979 * it->priority * it->priority);
    }

    // Asking for more points per pixel refines further.
    settings.pointsPerPixel = 16.0;
    EXPECT_GT(run(settings, clouds, std::span(&near, 1)).nodes.size(), n.nodes.size());
}

TEST(Selector, MinNodePixelsDropsSmallNodes) {
    const std::vector<Nodes> clouds{detail::syntheticNodeTable(cube({0, 1000, 0}, 2), 7, 10)};
    const View view = eyeAt({0, 0, 0}, {0, 1, 0});
    SelectorSettings settings;
    EXPECT_EQ(run(settings, clouds, std::span(&view, 1)).nodes.size(), 1u);  // about 1.7 px
    settings.minNodePixels = 4.0;
    EXPECT_TRUE(run(settings, clouds, std::span(&view, 1)).nodes.empty());
}

TEST(Selector, EyeInsideANodeGivesItTopPriority) {
    const std::vector<Nodes> clouds{detail::syntheticNodeTable(cube({0, 0, 0}, 100), 4095, 1000)};
    const View view = eyeAt({1, 2, 3}, {0, 1, 0});
    SelectorSettings settings;
    settings.pointBudget = 50'000;
    const Selection s = run(settings, clouds, std::span(&view, 1));
    ASSERT_FALSE(s.nodes.empty());
    EXPECT_EQ(s.nodes[0].node, 0u);
    EXPECT_EQ(s.nodes[0].priority, std::numeric_limits<double>::max());
    for (const SelectedNode& n : s.nodes) {
        EXPECT_TRUE(std::isfinite(n.priority));
        EXPECT_TRUE(std::isfinite(n.distanceM));
    }
    // Nodes wholly behind the eye are culled: every node reaches in front of it.
    for (const SelectedNode& n : s.nodes) EXPECT_GT(clouds[0][n.node].bounds.max.y, 2.0);
    expectParentsFirst(s, clouds);
}

TEST(Selector, LargeCoordinatesSelectLikeTheOrigin) {
    const glm::dvec3 shift{1e7, -1e7, 1e7};
    const Box3d local = box({-50, 5, -10}, {50, 200, 10});
    const std::vector<Nodes> atOrigin{detail::syntheticNodeTable(local, 2047, 500)};
    const std::vector<Nodes> shifted{
        detail::syntheticNodeTable(box(local.min + shift, local.max + shift), 2047, 500)};
    const std::array<View, 2> views{eyeAt({-0.032, 0, 1.7}, {0.1, 1, -0.2}),
                                    eyeAt({0.032, 0, 1.7}, {0.1, 1, -0.2})};
    std::array<View, 2> viewsShifted = views;
    for (View& v : viewsShifted) v.eyeInWorld.position += shift;
    SelectorSettings settings;
    settings.pointBudget = 200'000;
    const Selection a = run(settings, atOrigin, views);
    const Selection b = run(settings, shifted, viewsShifted);
    ASSERT_GT(a.nodes.size(), 10u);
    ASSERT_EQ(a.nodes.size(), b.nodes.size());
    for (std::size_t i = 0; i < a.nodes.size(); ++i) {
        EXPECT_EQ(a.nodes[i].node, b.nodes[i].node);
        EXPECT_NEAR(a.nodes[i].priority, b.nodes[i].priority, 1e-6 * a.nodes[i].priority);
        EXPECT_NEAR(a.nodes[i].distanceM, b.nodes[i].distanceM, 1e-6);
    }
}

TEST(Selector, TinyHugeAndNonFiniteBoxesStaySane) {
    const View view = eyeAt({0, 0, 0}, {0, 1, 0});
    SelectorSettings settings;
    settings.pointBudget = 1u << 30;
    // A node of coincident points: zero size, visible, never refined.
    Nodes point = detail::syntheticNodeTable(cube({0, 10, 0}, 0.0), 3, 100);
    Selection s = run(settings, {point}, std::span(&view, 1));
    ASSERT_EQ(s.nodes.size(), 1u);
    EXPECT_EQ(s.nodes[0].priority, 0.0);

    // A box of 1e12 m far away and one just in front of the eye: finite priorities.
    Nodes huge = detail::syntheticNodeTable(box({-1e12, 1e11, -1e12}, {1e12, 3e12, 1e12}), 63, 10);
    s = run(settings, {huge}, std::span(&view, 1));
    EXPECT_GT(s.nodes.size(), 1u);
    for (const SelectedNode& n : s.nodes) EXPECT_TRUE(std::isfinite(n.priority) && n.priority > 0);

    // Empty and non-finite boxes are never taken; the other cloud is unaffected.
    Nodes empty(1);
    Nodes nan = detail::syntheticNodeTable(cube({0, 10, 0}, 1), 1, 10);
    nan[0].bounds.max.x = std::numeric_limits<double>::quiet_NaN();
    Nodes inf = detail::syntheticNodeTable(cube({0, 10, 0}, 1), 1, 10);
    inf[0].bounds.min.y = -std::numeric_limits<double>::infinity();
    s = run(settings, {empty, nan, inf, point}, std::span(&view, 1));
    ASSERT_EQ(s.nodes.size(), 1u);
    EXPECT_EQ(s.nodes[0].cloud, 3u);

    // An eye at a non-finite position is not a view.
    View bad = view;
    bad.eyeInWorld.position.x = std::numeric_limits<double>::quiet_NaN();
    EXPECT_TRUE(run(settings, {point}, std::span(&bad, 1)).nodes.empty());
}

TEST(Selector, MalformedLinksAreNotFollowed) {
    Nodes nodes = detail::syntheticNodeTable(cube({0, 10, 0}, 4), 3, 10);
    nodes[0].firstChild = 0;  // a loop onto itself
    const View view = eyeAt({0, 0, 0}, {0, 1, 0});
    EXPECT_EQ(run(SelectorSettings{}, {nodes}, std::span(&view, 1)).nodes.size(), 1u);
    nodes[0].firstChild = 2;
    nodes[0].childCount = 2;  // past the end
    EXPECT_EQ(run(SelectorSettings{}, {nodes}, std::span(&view, 1)).nodes.size(), 1u);
}

TEST(Selector, FrontToBackAndDeterministic) {
    const std::vector<Nodes> clouds{
        detail::syntheticNodeTable(box({-40, 2, -5}, {40, 300, 5}), 4095, 100),
        detail::syntheticNodeTable(box({-40, 2, -5}, {40, 300, 5}), 4095, 100)};
    const std::array<View, 2> views{eyeAt({-0.032, 0, 1.7}, {0, 1, -0.1}),
                                    eyeAt({0.032, 0, 1.7}, {0, 1, -0.1})};
    SelectorSettings settings;
    settings.pointBudget = 100'000;
    Selector selector(settings);
    const Selection a = run(selector, clouds, views);
    ASSERT_GT(a.nodes.size(), 100u);
    ASSERT_EQ(a.frontToBack.size(), a.nodes.size());
    for (std::size_t i = 1; i < a.frontToBack.size(); ++i)
        EXPECT_LE(a.nodes[a.frontToBack[i - 1]].distanceM, a.nodes[a.frontToBack[i]].distanceM);
    // Identical clouds tie everywhere: ties are broken by cloud index, the same every time.
    const Selection b = run(selector, clouds, views);
    ASSERT_EQ(a.nodes.size(), b.nodes.size());
    for (std::size_t i = 0; i < a.nodes.size(); ++i) {
        EXPECT_EQ(a.nodes[i].cloud, b.nodes[i].cloud);
        EXPECT_EQ(a.nodes[i].node, b.nodes[i].node);
        EXPECT_EQ(a.frontToBack[i], b.frontToBack[i]);
    }
}

TEST(Selector, SelectsFromARealStore) {
    // 20,000 points on a 100 m square, in a store of 256-point nodes.
    PointChunk chunk;
    chunk.reset(0);
    for (int i = 0; i < 20'000; ++i)
        chunk.position.push_back(
            {500000.0 + (i % 141) * 0.7, 5700000.0 + (i / 141) * 0.7, 100.0 + 0.01 * (i % 7)});
    const auto dir = test::scratchDir("selector_store");
    BuildOptions options;
    options.nodePoints = 256;
    ASSERT_TRUE(test::buildFromChunks({chunk}, dir / "s.pcvrstore", options).ok());
    auto store = Store::open(dir / "s.pcvrstore");
    ASSERT_TRUE(store.ok()) << store.error().message();
    const auto nodes = (*store)->nodes();
    const View view = eyeAt({500050.0, 5699980.0, 130.0}, {0, 1, -0.6});
    SelectorSettings settings;
    settings.pointBudget = 5000;
    Selector selector(settings);
    const std::span<const StoreNode> clouds[1] = {nodes};
    Selection s;
    selector.select(clouds, std::span(&view, 1), s);
    ASSERT_FALSE(s.nodes.empty());
    EXPECT_LE(s.points, 5000u);
    std::uint64_t sum = 0;
    for (const SelectedNode& n : s.nodes) {
        EXPECT_EQ(n.points, nodes[n.node].points);
        sum += n.points;
    }
    EXPECT_EQ(sum, s.points);
    std::vector<Nodes> copy{Nodes(nodes.begin(), nodes.end())};
    expectParentsFirst(s, copy);
}

}  // namespace
}  // namespace pcvr::cloud
