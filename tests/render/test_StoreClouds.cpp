// The store orchestration on a real scan: selection -> streaming -> GPU pool -> draw list.

#include "render/StoreClouds.h"

#include "cloud/store/StoreBuilder.h"
#include "cloud/store/StoreMerge.h"
#include "tests/render/Autzen.h"
#include "tests/render/GlTest.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <set>

namespace pcvr::render::test {
namespace {

/** autzen_trim.las (110,000 points) built into a store of 4096-point nodes (27 nodes), once per
 *  test binary. */
const std::filesystem::path& oneBuildAutzenStore() {
    static const std::filesystem::path store = [] {
        const auto path = pcvr::test::scratchDir("store_clouds") / "autzen.pcvr";
        const std::filesystem::path inputs[1] = {pcvr::test::sharedData("las/autzen_trim.las")};
        cloud::BuildOptions options;
        options.nodePoints = 4096;
        auto built = cloud::buildStore(inputs, path, options);
        EXPECT_TRUE(built.ok()) << built.error().message();
        return path;
    }();
    return store;
}

/** The same scan as four `build --subset I/4` tiles merged (docs/store.md): every test here runs
 *  on both, since a merged store must select, stream and draw like any other. */
const std::filesystem::path& mergedAutzenStore() {
    static const std::filesystem::path store = [] {
        const auto dir = pcvr::test::scratchDir("store_clouds_merged");
        const std::filesystem::path inputs[1] = {pcvr::test::sharedData("las/autzen_trim.las")};
        std::vector<std::filesystem::path> tiles;
        for (std::uint32_t i = 0; i < 4; ++i) {
            cloud::BuildOptions options;
            options.nodePoints = 4096;
            options.subset = cloud::Subset{i, 4};
            tiles.push_back(dir / ("tile" + std::to_string(i) + ".pcvr"));
            auto built = cloud::buildStore(inputs, tiles.back(), options);
            EXPECT_TRUE(built.ok()) << built.error().message();
        }
        auto merged = cloud::mergeStores(tiles, dir / "autzen.pcvr");
        EXPECT_TRUE(merged.ok()) << merged.error().message();
        return dir / "autzen.pcvr";
    }();
    return store;
}

std::vector<std::unique_ptr<cloud::LodSource>> openStores(const std::filesystem::path& file) {
    std::vector<std::unique_ptr<cloud::LodSource>> stores;
    auto store = cloud::Store::open(file);
    EXPECT_TRUE(store.ok()) << store.error().message();
    if (store) stores.push_back(std::move(store).value());
    return stores;
}

/** 320 x 240 pixels looking straight down on the scan from 400 m above its middle. */
View overhead() {
    return makeView(320, 240, Pose{{636590.0, 849216.0, 900.0}, {1, 0, 0, 0}});
}

/** Looking straight down from below the scan: nothing to see. */
View downwardFromBelow() {
    return makeView(128, 96, Pose{{636590.0, 849216.0, 100.0}, {1, 0, 0, 0}});
}

StoreCloudsSettings syncSettings(std::uint64_t budget) {
    StoreCloudsSettings s;
    s.budgetPoints = budget;
    s.synchronous = true;
    return s;
}

class StoreCloudsTest : public GlTest, public ::testing::WithParamInterface<bool> {
  protected:
    /** The store of this run: one build, or merged from tiles. */
    const std::filesystem::path& autzenStore() const {
        return GetParam() ? mergedAutzenStore() : oneBuildAutzenStore();
    }
    std::unique_ptr<StoreClouds> create(const StoreCloudsSettings& settings) {
        return create(settings, autzenStore());
    }
    std::unique_ptr<StoreClouds> create(const StoreCloudsSettings& settings,
                                        const std::filesystem::path& file) {
        auto created = StoreClouds::create(openStores(file), settings);
        EXPECT_TRUE(created.ok()) << created.error().message();
        return created ? std::move(created).value() : nullptr;
    }
};

TEST_P(StoreCloudsTest, SelectionBecomesAFrontToBackDrawListOfResidentNodes) {
    auto clouds = create(syncSettings(60'000));
    ASSERT_TRUE(clouds);
    const View view = overhead();
    ASSERT_TRUE(clouds->prepare(std::span(&view, 1)).ok());

    const cloud::Selection& s = clouds->selection();
    ASSERT_GT(s.nodes.size(), 3u);
    EXPECT_LE(s.points, 60'000u);
    EXPECT_TRUE(s.budgetReached);
    // Priority order: the root first, each parent before its children.
    EXPECT_EQ(s.nodes[0].node, 0u);
    const auto opened = cloud::Store::open(autzenStore()).value();  // outlives its node table
    const auto table = opened->nodes();
    std::set<std::uint32_t> seen;
    for (const cloud::SelectedNode& n : s.nodes) {
        if (n.node != 0) EXPECT_TRUE(seen.count(table[n.node].parent)) << "node " << n.node;
        seen.insert(n.node);
    }
    // Draw order: every selected node once, front to back.
    ASSERT_EQ(s.frontToBack.size(), s.nodes.size());
    EXPECT_EQ(std::set<std::uint32_t>(s.frontToBack.begin(), s.frontToBack.end()).size(),
              s.nodes.size());
    for (std::size_t i = 1; i < s.frontToBack.size(); ++i)
        EXPECT_LE(s.nodes[s.frontToBack[i - 1]].distanceM, s.nodes[s.frontToBack[i]].distanceM);

    // Synchronous: every selected node is resident and drawn, in that order, with its points.
    const std::span<const DrawNode> draw = clouds->drawList();
    ASSERT_EQ(draw.size(), s.nodes.size());
    std::uint64_t points = 0;
    for (std::size_t i = 0; i < draw.size(); ++i) {
        const cloud::SelectedNode& n = s.nodes[s.frontToBack[i]];
        EXPECT_EQ(draw[i].points, n.points) << i;
        const auto node = cloud::Store::open(autzenStore()).value()->readNode(n.node);
        ASSERT_TRUE(node.ok());
        EXPECT_EQ(draw[i].origin, node->origin) << i;
        points += draw[i].points;
    }
    EXPECT_EQ(points, s.points);
    EXPECT_EQ(clouds->pool().uploads(), s.nodes.size());
    EXPECT_EQ(clouds->lastTimes().uploads, s.nodes.size());

    // The same view again: nothing is read or uploaded twice.
    auto renderer = StereoRenderer::create(RenderSettings{});
    ASSERT_TRUE(renderer.ok());
    auto frame = clouds->render(**renderer, std::span(&view, 1));
    ASSERT_TRUE(frame.ok());
    EXPECT_EQ(frame->pointsDrawn, s.points);
    EXPECT_EQ(clouds->pool().uploads(), s.nodes.size());
    EXPECT_EQ(clouds->lastTimes().uploads, 0u);
    EXPECT_EQ(clouds->streamer().stats().loads, s.nodes.size());
    const Image image = (*renderer)->readColor(0);
    int lit = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            lit += image.at(x, y, 0) || image.at(x, y, 1) || image.at(x, y, 2);
    EXPECT_GT(lit, 1000);
    expectNoGlErrors();
}

TEST_P(StoreCloudsTest, EmptySelectionDrawsNothing) {
    auto clouds = create(syncSettings(60'000));
    ASSERT_TRUE(clouds);
    auto renderer = StereoRenderer::create(RenderSettings{});
    ASSERT_TRUE(renderer.ok());
    const View view = downwardFromBelow();
    auto frame = clouds->render(**renderer, std::span(&view, 1));
    ASSERT_TRUE(frame.ok()) << frame.error().message();
    EXPECT_TRUE(clouds->selection().nodes.empty());
    EXPECT_TRUE(clouds->selection().frontToBack.empty());
    EXPECT_TRUE(clouds->drawList().empty());
    EXPECT_EQ(frame->pointsDrawn, 0u);
    EXPECT_EQ(clouds->pool().uploads(), 0u);

    // No view at all selects nothing either.
    ASSERT_TRUE(clouds->prepare({}).ok());
    EXPECT_TRUE(clouds->drawList().empty());
}

TEST_P(StoreCloudsTest, PoolEvictsOnlyNodesTheFrameDoesNotDraw) {
    // Two views that see different halves of the scan, alternately, with a pool that holds one
    // frame's nodes and a few more: each frame evicts the other's nodes, never its own.
    StoreCloudsSettings settings = syncSettings(30'000);
    View west = makeView(128, 96, Pose{{636300.0, 849216.0, 700.0}, {1, 0, 0, 0}},
                         FovTangents{-0.3, 0.3, 0.3, -0.3});
    View east = west;
    east.eyeInWorld.position.x = 636900.0;
    settings.poolChunks = 12;
    auto clouds = create(settings);
    ASSERT_TRUE(clouds);
    std::uint64_t evictionsBefore = 0;
    for (int frame = 0; frame < 6; ++frame) {
        const View& view = frame % 2 ? east : west;
        ASSERT_TRUE(clouds->prepare(std::span(&view, 1)).ok());
        const cloud::Selection& s = clouds->selection();
        ASSERT_LE(s.nodes.size(), 12u) << "frame " << frame;
        EXPECT_EQ(clouds->drawList().size(), s.nodes.size()) << "frame " << frame;
        std::uint64_t points = 0;
        for (const DrawNode& d : clouds->drawList()) points += d.points;
        EXPECT_EQ(points, s.points) << "frame " << frame;
        if (frame >= 2) {
            EXPECT_GT(clouds->pool().evictions(), evictionsBefore) << frame;
        }
        evictionsBefore = clouds->pool().evictions();
    }
}

TEST_P(StoreCloudsTest, UploadsNeverEvictANodeTheFrameDraws) {
    // Frame 1 sees the west half, frame 2 both halves (a superset: no budget limit). The pool
    // holds frame 1's nodes and one more, so frame 2's new nodes can only take the free chunk:
    // evicting one of frame 1's nodes, all of which frame 2 draws too, would be wrong.
    const View west = makeView(128, 96, Pose{{636300.0, 849216.0, 700.0}, {1, 0, 0, 0}},
                               FovTangents{-0.3, 0.3, 0.3, -0.3});
    View east = west;
    east.eyeInWorld.position.x = 636900.0;
    const std::array<View, 2> both{west, east};
    std::size_t first = 0, second = 0;
    {
        auto probe = create(syncSettings(1'000'000));
        ASSERT_TRUE(probe);
        ASSERT_TRUE(probe->prepare(std::span(&west, 1)).ok());
        first = probe->selection().nodes.size();
        ASSERT_TRUE(probe->prepare(both).ok());
        second = probe->selection().nodes.size();
    }
    ASSERT_GE(second, first + 2);
    StoreCloudsSettings settings = syncSettings(1'000'000);
    settings.poolChunks = static_cast<std::uint32_t>(first + 1);
    auto clouds = create(settings);
    ASSERT_TRUE(clouds);
    ASSERT_TRUE(clouds->prepare(std::span(&west, 1)).ok());
    std::set<std::pair<double, double>> frameOne;
    for (const DrawNode& d : clouds->drawList()) frameOne.insert({d.origin.x, d.origin.y});
    ASSERT_EQ(frameOne.size(), first);
    ASSERT_TRUE(clouds->prepare(both).ok());
    EXPECT_EQ(clouds->pool().evictions(), 0u);
    EXPECT_EQ(clouds->drawList().size(), first + 1);
    std::set<std::pair<double, double>> frameTwo;
    for (const DrawNode& d : clouds->drawList()) frameTwo.insert({d.origin.x, d.origin.y});
    for (const auto& origin : frameOne) EXPECT_TRUE(frameTwo.count(origin));
}

TEST_P(StoreCloudsTest, PoolSmallerThanAFrameKeepsTheMostImportantNodes) {
    StoreCloudsSettings settings = syncSettings(60'000);
    settings.poolChunks = 4;
    auto clouds = create(settings);
    ASSERT_TRUE(clouds);
    const View view = overhead();
    ASSERT_TRUE(clouds->prepare(std::span(&view, 1)).ok());
    const cloud::Selection& s = clouds->selection();
    ASSERT_GT(s.nodes.size(), 4u);
    ASSERT_EQ(clouds->drawList().size(), 4u);
    std::set<glm::dvec3::value_type> drawn;
    for (const DrawNode& d : clouds->drawList()) drawn.insert(d.origin.x + d.origin.y);
    auto store = cloud::Store::open(autzenStore());
    ASSERT_TRUE(store.ok());
    for (std::uint32_t i = 0; i < 4; ++i) {
        const auto node = (*store)->readNode(s.nodes[i].node);
        ASSERT_TRUE(node.ok());
        EXPECT_TRUE(drawn.count(node->origin.x + node->origin.y)) << "rank " << i;
    }
}

TEST_P(StoreCloudsTest, DamagedNodeIsReportedOnceAndLeftOut) {
    const auto file = pcvr::test::scratchDir("store_clouds_damaged") / "autzen.pcvr";
    std::filesystem::copy_file(autzenStore(), file,
                               std::filesystem::copy_options::overwrite_existing);
    std::uint32_t damaged = 0;
    {
        auto store = cloud::Store::open(file);
        ASSERT_TRUE(store.ok());
        damaged = (*store)->nodes()[0].firstChild;  // a child of the root: always selected here
        const std::uint64_t offset = (*store)->nodes()[damaged].offset + 5;
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        f.seekg(static_cast<std::streamoff>(offset));
        char byte = 0;
        f.read(&byte, 1);
        byte = static_cast<char>(byte ^ 0x5a);
        f.seekp(static_cast<std::streamoff>(offset));
        f.write(&byte, 1);
    }
    auto clouds = create(syncSettings(60'000), file);
    ASSERT_TRUE(clouds);
    const View view = overhead();
    const Status first = clouds->prepare(std::span(&view, 1));
    ASSERT_FALSE(first.ok());
    EXPECT_EQ(first.error().kind, ErrorKind::BadInput);
    EXPECT_NE(first.error().message().find("node " + std::to_string(damaged)), std::string::npos)
        << first.error().message();
    EXPECT_TRUE(clouds->drawList().empty());

    // The next frame goes on without it: every other selected node is drawn.
    ASSERT_TRUE(clouds->prepare(std::span(&view, 1)).ok());
    const cloud::Selection& s = clouds->selection();
    EXPECT_EQ(clouds->drawList().size(), s.nodes.size() - 1);
    EXPECT_EQ(clouds->streamer().stats().failures, 1u);
}

TEST_P(StoreCloudsTest, LiveStreamingUploadsAFewNodesPerFrameUntilAllAreDrawn) {
    StoreCloudsSettings settings = syncSettings(60'000);
    settings.synchronous = false;
    settings.uploadsPerFrame = 2;
    auto clouds = create(settings);
    ASSERT_TRUE(clouds);
    const View view = overhead();
    std::size_t drawn = 0;
    int frames = 0;
    for (; frames < 200; ++frames) {
        ASSERT_TRUE(clouds->prepare(std::span(&view, 1)).ok());
        EXPECT_LE(clouds->lastTimes().uploads, 2u);
        EXPECT_LE(clouds->drawList().size(), drawn + 2) << "frame " << frames;
        drawn = clouds->drawList().size();
        if (drawn == clouds->selection().nodes.size()) break;
        clouds->waitForStreaming();
    }
    EXPECT_EQ(drawn, clouds->selection().nodes.size());
    EXPECT_GE(frames, static_cast<int>(drawn / 2) - 1);
}

TEST_P(StoreCloudsTest, NodeOrderChangesTheDrawOrderNotTheImage) {
    StoreCloudsSettings settings = syncSettings(60'000);
    auto frontToBack = create(settings);
    settings.order = NodeOrder::Unordered;
    auto unordered = create(settings);
    ASSERT_TRUE(frontToBack && unordered);
    const View view = makeView(
        160, 120, Pose{{636200.0, 848800.0, 600.0}, glm::angleAxis(1.1, glm::dvec3(1, 0, 0))});
    auto renderer = StereoRenderer::create(RenderSettings{});
    ASSERT_TRUE(renderer.ok());
    ASSERT_TRUE(frontToBack->render(**renderer, std::span(&view, 1)).ok());
    const Image a = (*renderer)->readColor(0);
    ASSERT_TRUE(unordered->render(**renderer, std::span(&view, 1)).ok());
    const Image b = (*renderer)->readColor(0);
    // The same nodes: front to back by distance, unordered in priority order.
    const cloud::Selection& s = unordered->selection();
    ASSERT_EQ(unordered->drawList().size(), s.nodes.size());
    for (std::size_t i = 0; i < s.nodes.size(); ++i)
        EXPECT_EQ(unordered->drawList()[i].points, s.nodes[i].points);
    EXPECT_EQ(frontToBack->drawList().size(), s.nodes.size());
    // Only points at exactly equal depth may resolve differently.
    const ImageDiff diff = compareImages(a, b, 0);
    EXPECT_LE(diff.differingFraction, 0.001) << diff.differingPixels << " pixels differ";
}

TEST_P(StoreCloudsTest, AdaptiveSizesAreATreeOfTheDrawnNodes) {
    StoreCloudsSettings settings = syncSettings(40'000);
    settings.adaptiveSpacing = true;
    settings.order = NodeOrder::Unordered;  // draw list index = selection index
    auto clouds = create(settings);
    ASSERT_TRUE(clouds);
    const View view = overhead();
    ASSERT_TRUE(clouds->prepare(std::span(&view, 1)).ok());
    const auto store = cloud::Store::open(autzenStore()).value();
    const auto table = store->nodes();
    const cloud::Selection& s = clouds->selection();
    const SizeTree& tree = clouds->sizeTree();
    ASSERT_EQ(clouds->drawList().size(), s.nodes.size());
    ASSERT_EQ(tree.nodes.size(), s.nodes.size());
    EXPECT_EQ(tree.origin, view.eyeInWorld.position);
    std::map<std::uint32_t, std::int32_t> entryOf;
    for (std::size_t i = 0; i < s.nodes.size(); ++i)
        entryOf[s.nodes[i].node] = clouds->drawList()[i].sizeNode;
    for (std::size_t i = 0; i < s.nodes.size(); ++i) {
        const std::uint32_t k = s.nodes[i].node;
        const DrawNode& draw = clouds->drawList()[i];
        ASSERT_GE(draw.sizeNode, 0);
        const SizeNode& e = tree.nodes[static_cast<std::size_t>(draw.sizeNode)];
        // The node's box, relative to the tree's origin (widened a little).
        for (int a = 0; a < 3; ++a) {
            EXPECT_LE(e.lo[a], table[k].bounds.min[a] - tree.origin[a]);
            EXPECT_GE(e.hi[a], table[k].bounds.max[a] - tree.origin[a]);
        }
        // Its own spacing: its points and each ancestor's share by area, or the gap between
        // its scan lines where that is wider.
        const auto area = [&](std::uint32_t n) { return coveredArea(table[n].bounds); };
        double points = 0.0;
        for (std::int32_t a = static_cast<std::int32_t>(k); a >= 0; a = table[a].parent)
            points += table[a].points * std::min(1.0, area(k) / area(a));
        EXPECT_GE(e.spacingM, 0.999f * std::sqrt(area(k) / points)) << "node " << k;
        EXPECT_EQ(draw.spacingM, e.spacingM);
        // Children link to the entries of exactly the drawn children.
        for (std::uint32_t c = 0; c < 2; ++c) {
            const bool child = c < table[k].childCount;
            const auto it = child
                                ? entryOf.find(static_cast<std::uint32_t>(table[k].firstChild) + c)
                                : entryOf.end();
            EXPECT_EQ(e.children[c], it == entryOf.end() ? -1 : it->second) << "node " << k;
        }
    }
    // A point of the root lying in a drawn descendant's box takes that node's spacing (mostly
    // finer); points where nothing below the root is drawn keep the root's.
    const auto root = store->readNode(0).value();
    const SizeNode& rootEntry = tree.nodes[static_cast<std::size_t>(entryOf.at(0))];
    std::size_t finer = 0;
    for (std::size_t j = 0; j < root.size(); ++j) {
        const double spacing = spacingAt(tree, entryOf.at(0), root.position(j));
        EXPECT_GT(spacing, 0.0);
        finer += spacing < rootEntry.spacingM;
    }
    EXPECT_GT(finer, root.size() / 2);
    // Without adaptive sizes nothing is computed.
    auto plain = create(syncSettings(40'000));
    ASSERT_TRUE(plain->prepare(std::span(&view, 1)).ok());
    for (const DrawNode& n : plain->drawList()) {
        EXPECT_EQ(n.spacingM, 0.0);
        EXPECT_EQ(n.sizeNode, -1);
    }
    EXPECT_TRUE(plain->sizeTree().nodes.empty());
}

/** Pixels covered by more than one drawn point, from the nodes' points and the size each is
 *  drawn at (the documented rule: a sprite of s px covers the pixels whose centres lie within
 *  s / 2 of the point on both axes). */
std::size_t overlappedPixels(
    const View& view, const cloud::Store& store, const StoreClouds& clouds,
    const std::function<double(const DrawNode&, const glm::dvec3&, double)>& sizePx) {
    std::vector<int> count(static_cast<std::size_t>(view.width) * view.height, 0);
    const cloud::Selection& s = clouds.selection();
    for (std::size_t i = 0; i < s.nodes.size(); ++i) {
        const DrawNode& draw = clouds.drawList()[i];
        const auto node = store.readNode(s.nodes[i].node);
        EXPECT_TRUE(node.ok());
        for (std::size_t j = 0; j < node->size(); ++j) {
            const glm::dvec3 p = node->position(j);
            const double w = -(view.eyeInWorld.inverse().transformPoint(p)).z;
            const glm::dvec2 px = projectToPixel(view, p);
            const double half = 0.5 * sizePx(draw, p, w);
            for (int y = static_cast<int>(std::ceil(px.y - half - 0.5));
                 y <= static_cast<int>(std::floor(px.y + half - 0.5)); ++y)
                for (int x = static_cast<int>(std::ceil(px.x - half - 0.5));
                     x <= static_cast<int>(std::floor(px.x + half - 0.5)); ++x)
                    if (x >= 0 && y >= 0 && x < view.width && y < view.height)
                        ++count[static_cast<std::size_t>(y) * view.width + x];
        }
    }
    return static_cast<std::size_t>(
        std::count_if(count.begin(), count.end(), [](int c) { return c > 1; }));
}

TEST_P(StoreCloudsTest, AdaptiveSizesLeaveFewerHolesThanOnePixelAndOverlapLessThanFive) {
    // 80 ft above the ground (a foot is 0.75 px there, points about 2.5 ft apart), every pixel
    // over the scan; the whole scan fits the budget.
    const View view = makeView(160, 120, Pose{{636590.0, 849216.0, 540.0}, {1, 0, 0, 0}});
    StoreCloudsSettings settings = syncSettings(200'000);
    settings.adaptiveSpacing = true;
    settings.order = NodeOrder::Unordered;
    auto clouds = create(settings);
    ASSERT_TRUE(clouds);
    const auto store = cloud::Store::open(autzenStore()).value();
    const double perTan = view.height / (view.fov.up - view.fov.down);
    struct Result {
        std::size_t holes = 0;
        std::size_t overlapped = 0;
    };
    const auto measure = [&](const RenderSettings& rs) {
        auto renderer = StereoRenderer::create(rs);
        EXPECT_TRUE(renderer.ok());
        EXPECT_TRUE(clouds->render(**renderer, std::span(&view, 1)).ok());
        const Image image = (*renderer)->readColor(0);
        Result r;
        for (int y = 0; y < image.height; ++y)
            for (int x = 0; x < image.width; ++x)
                r.holes +=
                    image.at(x, y, 0) == 0 && image.at(x, y, 1) == 0 && image.at(x, y, 2) == 0;
        r.overlapped = overlappedPixels(
            view, *store, *clouds, [&](const DrawNode& n, const glm::dvec3& at, double w) {
                const PointSize& p = rs.pointSize;
                if (p.mode == SizeMode::Fixed) return static_cast<double>(p.px);
                const double spacing = spacingAt(clouds->sizeTree(), n.sizeNode, at);
                return std::clamp(p.scale * spacing * perTan / w, double(p.minPx),
                                  double(maxPxOf(p)));
            });
        return r;
    };
    RenderSettings one;
    one.pointSize.px = 1.0f;
    RenderSettings five;
    five.pointSize.px = 5.0f;
    RenderSettings adaptive;
    adaptive.pointSize.mode = SizeMode::Adaptive;
    const Result a = measure(one), b = measure(five), c = measure(adaptive);
    std::cout << "holes / overlapped pixels of 160 x 120: fixed 1 px " << a.holes << " / "
              << a.overlapped << ", fixed 5 px " << b.holes << " / " << b.overlapped
              << ", adaptive " << c.holes << " / " << c.overlapped << "\n";
    EXPECT_LT(c.holes, a.holes);
    EXPECT_LT(c.overlapped, b.overlapped);
}

TEST_P(StoreCloudsTest, SetBudgetChangesTheNextSelectionWithinItsCeiling) {
    StoreCloudsSettings settings = syncSettings(10'000);
    settings.maxBudgetPoints = 50'000;
    auto clouds = create(settings);
    ASSERT_TRUE(clouds);
    const View view = overhead();
    ASSERT_TRUE(clouds->prepare(std::span(&view, 1)).ok());
    EXPECT_LE(clouds->selection().points, 10'000u);
    clouds->setBudget(40'000);
    ASSERT_TRUE(clouds->prepare(std::span(&view, 1)).ok());
    EXPECT_GT(clouds->selection().points, 10'000u);
    EXPECT_LE(clouds->selection().points, 40'000u);
    clouds->setBudget(1'000'000);
    EXPECT_EQ(clouds->budget(), 50'000u);
    clouds->setBudget(0);
    EXPECT_EQ(clouds->budget(), 1u);
}

INSTANTIATE_TEST_SUITE_P(OneBuildAndMerged, StoreCloudsTest, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& info) {
                             return info.param ? "Merged" : "OneBuild";
                         });

}  // namespace
}  // namespace pcvr::render::test

namespace pcvr::render::test {
namespace {

/** A pick straight down onto autzen's store at (x, y) from `above` over the file's point
 *  there, with the window's half-width radius (feet, the scan's unit). */
struct StorePick {
    std::optional<glm::dvec3> hit;
    std::vector<PickPoint> points;
};

class StorePickTest : public StoreCloudsTest {
  protected:
    StorePick pick(const glm::dvec3& from, const glm::dvec3& direction, double radius,
                   double maxDistance = 2000.0) {
        if (!clouds) clouds = create(syncSettings(60'000));
        if (!pass) pass = PointPick::create().value();
        const PickQuery query{Ray{from, direction}, radius, maxDistance};
        auto points = clouds->pickPoints(query);
        EXPECT_TRUE(points.ok()) << points.error().message();
        StorePick out;
        if (!points) return out;
        out.points = *points;
        out.hit = pass->pick(query, {}, out.points);
        return out;
    }
    void TearDown() override {
        pass.reset();
        clouds.reset();
        StoreCloudsTest::TearDown();
    }
    std::unique_ptr<StoreClouds> clouds;
    std::unique_ptr<PointPick> pass;
};

/** The hit is a point of the file's own depth, and no point of the file that surely covers
 *  the ray's centre (within the smallest splat's radius less a pixel) is nearer: what a pick
 *  of every point at full detail gives, whether or not a frame drew its node. */
void expectOnTheSurface(const StorePick& p, const glm::dvec3& from, double radius) {
    ASSERT_TRUE(p.hit);
    ASSERT_FALSE(p.points.empty());
    double smallest = p.points.front().spacingM, largest = 0.0;
    for (const PickPoint& q : p.points) {
        smallest = std::min(smallest, q.spacingM);
        largest = std::max(largest, q.spacingM);
    }
    const double pixel = 2.0 * radius / 63.0;
    // A splat's radius: 0.75 times its spacing, unless the driver's largest point clamps it.
    GLfloat sizeRange[2] = {1.0f, 1.0f};
    glGetFloatv(GL_POINT_SIZE_RANGE, sizeRange);
    const double covering = std::min(0.75 * smallest, 0.5 * sizeRange[1] * pixel) - pixel;
    const double hitAlong = from.z - p.hit->z;
    bool matched = false;
    const cloud::PointChunk& file = autzen();
    for (const glm::dvec3& q : file.position) {
        const double side = glm::length(glm::dvec2(q.x - from.x, q.y - from.y));
        const double along = from.z - q.z;
        if (side < covering) {
            double inPick = -1.0;
            for (const PickPoint& pp : p.points)
                if (glm::length(pp.position - q) < 1e-3) inPick = pp.spacingM;
            EXPECT_GE(along, hitAlong - 1e-3)
                << "a covering point nearer than the hit: " << side << " from the axis, spacing "
                << inPick << " (smallest " << smallest << ", covering " << covering << ")";
        }
        if (side <= radius * std::sqrt(2.0) + 0.75 * largest && std::abs(along - hitAlong) < 1e-3)
            matched = true;
    }
    EXPECT_TRUE(matched) << "no point of the file at the hit's depth near the ray";
}

TEST_P(StorePickTest, PicksTheSurfaceOfARealStoreFromOneMetreAndFiveHundredWithoutAFrame) {
    // No frame has been drawn: nothing is resident, the pick reads what it needs. Straight down
    // at three spots of the scan, from 1 m (3.28 ft) and 500 m (1640 ft) above the file's
    // nearest point there; windows of 1 ft (splats of their full size) and of the tool's 1 cm.
    const cloud::PointChunk& file = autzen();
    for (const glm::dvec2 spot : {glm::dvec2(636590.0, 849216.0), glm::dvec2(636300.0, 849000.0),
                                  glm::dvec2(636900.0, 849400.0)}) {
        glm::dvec3 nearest = file.position.front();
        for (const glm::dvec3& q : file.position)
            if (glm::length(glm::dvec2(q) - spot) < glm::length(glm::dvec2(nearest) - spot))
                nearest = q;
        for (const double radius : {1.0, 0.01 / 0.3048}) {
            std::optional<glm::dvec3> first;
            for (const double above : {3.28, 1640.0}) {
                const glm::dvec3 from = nearest + glm::dvec3(0, 0, above);
                const StorePick p = pick(from, {0, 0, -1}, radius);
                SCOPED_TRACE(testing::Message() << "spot " << spot.x << "," << spot.y << " radius "
                                                << radius << " above " << above);
                expectOnTheSurface(p, from, radius);
                if (!p.hit) continue;
                // The same point near and far: the precision does not depend on the distance.
                if (first)
                    EXPECT_NEAR(glm::length(*p.hit - *first), 0.0, 2e-3);
                else
                    first = p.hit;
                // The file's point straight below is under the window: the hit is at most its
                // height above it (nothing behind the surface is taken).
                EXPECT_GE(p.hit->z, nearest.z - 1e-3);
            }
        }
    }
    EXPECT_EQ(clouds->pool().residentCount(), 0u);  // the pick uploaded nothing into the pool
}

TEST_P(StorePickTest, NothingHitIsNothing) {
    // Up into the sky, beside the scan, and down from too far away for maxDistance.
    const glm::dvec3 middle{636590.0, 849216.0, 600.0};
    EXPECT_FALSE(pick(middle, {0, 0, 1}, 1.0).hit);
    EXPECT_TRUE(pick(middle, {0, 0, 1}, 1.0).points.empty());
    EXPECT_FALSE(pick({630000.0, 849216.0, 600.0}, {0, 0, -1}, 1.0).hit);
    EXPECT_FALSE(pick(middle + glm::dvec3(0, 0, 5000.0), {0, 0, -1}, 1.0, 1000.0).hit);
}

INSTANTIATE_TEST_SUITE_P(OneBuildAndMerged, StorePickTest, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& info) {
                             return info.param ? "Merged" : "OneBuild";
                         });

}  // namespace
}  // namespace pcvr::render::test
