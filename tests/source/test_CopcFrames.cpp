// A COPC file drawn in place against the same file built into a store: the seam below the
// selector must not change a frame. Whole-file budgets against `pcvr build`'s store of the file;
// budgets that draw a part against a store copy of the COPC's own tree (the same nodes, so the
// same selection). Tolerance: the renderer's node-order one (StoreClouds tests: points at
// exactly equal depth may resolve differently, at most 0.1 % of the pixels). Over HTTP from the
// tests' own server: the local file's frames, a part of the file fetched for a view of a part,
// faults recovered to the same frames, and a node that never comes left out of frames that go on.
// An EPT dataset the test writes, the same: in place against a store copy of its tree, and over
// HTTP from a part of its files.

#include "cloud/io/Reader.h"
#include "cloud/io/Transformed.h"
#include "cloud/source/Http.h"
#include "cloud/source/Sources.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "cloud/store/StoreCopy.h"
#include "render/StoreClouds.h"
#include "tests/render/GlTest.h"
#include "tests/source/EptData.h"
#include "tests/support/HttpServer.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

namespace pcvr::render::test {
namespace {

const std::filesystem::path kCopc = pcvr::test::sharedData("laz/1.2-with-color.copc.laz");

/** pointsPerPixel: the selector's detail test; a reference rendering's 1e9 refines down to every
 *  point the budget holds. */
std::unique_ptr<StoreClouds> cloudsOf(std::unique_ptr<cloud::LodSource> source,
                                      std::uint64_t budget, bool adaptive = false,
                                      double pointsPerPixel = 1.0) {
    std::vector<std::unique_ptr<cloud::LodSource>> sources;
    sources.push_back(std::move(source));
    StoreCloudsSettings s;
    s.budgetPoints = budget;
    s.synchronous = true;
    s.adaptiveSpacing = adaptive;
    s.pointsPerPixel = pointsPerPixel;
    auto created = StoreClouds::create(std::move(sources), s);
    EXPECT_TRUE(created.ok()) << created.error().message();
    return created ? std::move(created).value() : nullptr;
}

/** The file's z in its horizontal unit, as `pcvr build` and sessions take it. */
double zScaleOf(const std::filesystem::path& file) {
    auto reader = cloud::openReader(file);
    EXPECT_TRUE(reader.ok());
    const auto& units = (*reader)->header().units;
    return units && units->horizontalM && units->verticalM
               ? cloud::zScaleFor(*units->horizontalM, *units->verticalM)
               : 1.0;
}

/** file may be a URL; retries is for those (10 ms, 20, 40... apart). */
std::unique_ptr<cloud::LodSource> open(const std::filesystem::path& file, double zScale = 1.0,
                                       int retries = 3) {
    cloud::SourceOptions options;
    options.zScale = zScale;
    options.http.retries = retries;
    options.http.backoffS = 0.01;
    auto source = cloud::openSource(file, options);
    EXPECT_TRUE(source.ok()) << source.error().message();
    return source ? std::move(source).value() : nullptr;
}

/** Three views of the 3.4 x 4.6 km scan: from above its middle, and two oblique from its
 *  sides, 200 x 150 pixels. */
std::vector<View> views(const Box3d& b) {
    const glm::dvec3 c = b.center();
    const double w = std::max(b.size().x, b.size().y);
    return {makeView(200, 150, Pose{{c.x, c.y, b.max.z + 1.2 * w}, {1, 0, 0, 0}}),
            makeView(200, 150,
                     Pose{{c.x, b.min.y - 0.4 * w, b.max.z + 0.5 * w},
                          glm::angleAxis(1.0, glm::dvec3(1, 0, 0))}),
            makeView(200, 150,
                     Pose{{c.x - 0.3 * w, c.y, b.max.z + 0.15 * w},
                          glm::angleAxis(1.3, glm::dvec3(1, 0, 0)) *
                              glm::angleAxis(0.4, glm::dvec3(0, 0, 1))})};
}

/** Renders the same views through both and expects the same frames; returns the points a drew
 *  in each. sameTree: both have the same nodes, so they draw the same points too. */
std::vector<std::uint64_t> expectSameFrames(StoreClouds& a, StoreClouds& b,
                                            std::span<const View> frames, bool sameTree) {
    std::vector<std::uint64_t> drawn;
    auto renderer = StereoRenderer::create(RenderSettings{});
    EXPECT_TRUE(renderer.ok());
    if (!renderer) return drawn;
    for (std::size_t f = 0; f < frames.size(); ++f) {
        SCOPED_TRACE("frame " + std::to_string(f));
        const View& view = frames[f];
        auto ta = a.render(**renderer, std::span(&view, 1));
        EXPECT_TRUE(ta.ok()) << ta.error().message();
        const Image ia = (*renderer)->readColor(0);
        auto tb = b.render(**renderer, std::span(&view, 1));
        EXPECT_TRUE(tb.ok()) << tb.error().message();
        if (!ta || !tb) return drawn;
        const Image ib = (*renderer)->readColor(0);
        drawn.push_back(ta->pointsDrawn);
        // Every selected node with points is drawn (splits and empty ancestors hold none).
        std::size_t withPoints = 0;
        for (const cloud::SelectedNode& n : a.selection().nodes)
            withPoints += a.streamer().sources()[n.cloud]->nodes()[n.node].points > 0 ? 1 : 0;
        EXPECT_EQ(a.drawList().size(), withPoints);
        EXPECT_GT(ta->pointsDrawn, 0u);
        if (sameTree) {
            EXPECT_EQ(ta->pointsDrawn, tb->pointsDrawn);
            EXPECT_LT(ta->pointsDrawn, a.streamer().sources()[0]->header().points);
        }
        const ImageDiff diff = compareImages(ia, ib, 0);
        EXPECT_LE(diff.differingFraction, 0.001) << diff.differingPixels << " pixels differ";
        std::size_t lit = 0;
        for (std::size_t i = 0; i < ia.pixels.size(); i += 4)
            lit += ia.pixels[i] || ia.pixels[i + 1] || ia.pixels[i + 2];
        EXPECT_GT(lit, 100u);
    }
    return drawn;
}

/** The last frames' selections: the same nodes in the same order. */
void expectSameNodes(const StoreClouds& a, const StoreClouds& b) {
    const cloud::Selection& sa = a.selection();
    const cloud::Selection& sb = b.selection();
    ASSERT_EQ(sa.nodes.size(), sb.nodes.size());
    for (std::size_t i = 0; i < sa.nodes.size(); ++i) EXPECT_EQ(sa.nodes[i].node, sb.nodes[i].node);
}

class CopcFrames : public GlTest {};

TEST_F(CopcFrames, WholeFileInPlaceEqualsTheStoreBuiltFromIt) {
    const auto store = pcvr::test::scratchDir("copc_frames_built") / "built.pcvr";
    const std::filesystem::path inputs[1] = {kCopc};
    auto built = cloud::buildStore(inputs, store, cloud::BuildOptions{});
    ASSERT_TRUE(built.ok()) << built.error().message();
    // Every point of both (the file is smaller than the budget and the detail test is off).
    const double zScale = zScaleOf(kCopc);
    EXPECT_NE(zScale, 1.0);  // heights in feet, x and y in metres: both scale z alike
    auto inPlace = cloudsOf(open(kCopc, zScale), 2'000'000, false, 1e9);
    auto fromStore = cloudsOf(open(store), 2'000'000, false, 1e9);
    ASSERT_TRUE(inPlace && fromStore);
    const Box3d bounds = inPlace->streamer().sources()[0]->header().bounds;
    const std::vector<std::uint64_t> drawn =
        expectSameFrames(*inPlace, *fromStore, views(bounds), false);
    // The first two views see the whole scan; the third, low over it, leaves some out of view
    // (culled nodes, where the store's one node draws them all outside the frame).
    ASSERT_EQ(drawn.size(), 3u);
    EXPECT_EQ(drawn[0], 1065u);
    EXPECT_EQ(drawn[1], 1065u);
    EXPECT_LT(drawn[2], 1065u);
}

TEST_F(CopcFrames, PartInPlaceEqualsTheStoreOfItsOwnTree) {
    auto copc = open(kCopc);
    ASSERT_TRUE(copc);
    const auto store = pcvr::test::scratchDir("copc_frames_copy") / "copy.pcvr";
    ASSERT_TRUE(cloud::copyToStore(*copc, store).ok());
    // 400 of 1065 points: the root and some of its children.
    auto inPlace = cloudsOf(std::move(copc), 400);
    auto fromStore = cloudsOf(open(store), 400);
    ASSERT_TRUE(inPlace && fromStore);
    const Box3d bounds = inPlace->streamer().sources()[0]->header().bounds;
    expectSameFrames(*inPlace, *fromStore, views(bounds), true);
    expectSameNodes(*inPlace, *fromStore);
}

TEST_F(CopcFrames, AdaptiveSizesTakeTheOctreesSpacing) {
    auto inPlace = cloudsOf(open(kCopc), 2'000'000, true);
    ASSERT_TRUE(inPlace);
    const cloud::LodSource& source = *inPlace->streamer().sources()[0];
    const std::vector<View> frames = views(source.header().bounds);
    auto renderer = StereoRenderer::create(RenderSettings{});
    ASSERT_TRUE(renderer.ok());
    ASSERT_TRUE(inPlace->render(**renderer, std::span(&frames[1], 1)).ok());
    const SizeTree& tree = inPlace->sizeTree();
    ASSERT_FALSE(tree.nodes.empty());
    const cloud::Selection& s = inPlace->selection();
    std::size_t atOwn = 0, entry = 0;
    for (const cloud::SelectedNode& n : s.nodes) {
        ASSERT_LT(entry, tree.nodes.size());
        const double own = source.nodeSpacingM(n.node);
        const double spacing = tree.nodes[entry++].spacingM;
        // The octree's spacing, or the points' closing spacing where that is larger.
        EXPECT_GE(spacing, own * (1 - 1e-6));
        atOwn += std::abs(spacing - own) <= 1e-6 * own;
    }
    EXPECT_GT(atOwn, 0u);
}

TEST_F(CopcFrames, OverHttpTheLocalFilesFramesFromAPartOfItsBytes) {
    pcvr::test::HttpServer server(kCopc.parent_path());
    const std::string url = server.url(kCopc.filename().string());
    // 400 of 1065 points: the root and some of its children, so some chunks are never fetched.
    auto local = cloudsOf(open(kCopc), 400);
    auto remote = cloudsOf(open(url), 400);
    ASSERT_TRUE(local && remote);
    EXPECT_EQ(remote->streamer().sources()[0]->name(), url);
    const std::vector<View> frames = views(local->streamer().sources()[0]->header().bounds);
    const std::uint64_t file = std::filesystem::file_size(kCopc);
    for (std::size_t f = 0; f < frames.size(); ++f) {
        expectSameFrames(*remote, *local, std::span(&frames[f], 1), true);
        expectSameNodes(*remote, *local);
        // The first view's: the header, the VLRs, the hierarchy and its nodes' chunks only.
        if (f == 0)
            EXPECT_LT(server.bytesServed(), file * 3 / 4)
                << server.bytesServed() << " of " << file << " bytes";
    }
    EXPECT_EQ(remote->streamer().stats().failures, 0u);
}

TEST_F(CopcFrames, OverHttpEveryFaultClassRecoversToTheSameFrames) {
    pcvr::test::HttpServer server(kCopc.parent_path());
    // Seven tries a range: the six faults below may all meet one range.
    auto remote = open(server.url(kCopc.filename().string()), 1.0, 6);
    ASSERT_TRUE(remote);
    pcvr::test::HttpFaults faults;
    faults.unavailable = 2;
    faults.dropMidBody = 1;
    faults.shortBody = 1;
    faults.longBody = 1;
    faults.wrongRange = 1;
    server.setFaults(faults);
    const std::uint64_t retries = cloud::httpStats().retries;
    auto inPlace = cloudsOf(std::move(remote), 2'000'000, false, 1e9);
    auto local = cloudsOf(open(kCopc), 2'000'000, false, 1e9);
    ASSERT_TRUE(inPlace && local);
    const Box3d bounds = local->streamer().sources()[0]->header().bounds;
    const std::vector<View> frames = views(bounds);
    const std::vector<std::uint64_t> drawn =
        expectSameFrames(*inPlace, *local, std::span(frames.data(), 1), false);
    ASSERT_EQ(drawn.size(), 1u);
    EXPECT_EQ(drawn[0], 1065u);
    EXPECT_GE(cloud::httpStats().retries - retries, 6u);
    EXPECT_EQ(inPlace->streamer().stats().failures, 0u);
}

TEST_F(CopcFrames, OverHttpANodeThatNeverComesIsLeftOutAndTheFramesGoOn) {
    pcvr::test::HttpServer server(kCopc.parent_path());
    const std::string url = server.url(kCopc.filename().string());
    auto remote = open(url, 1.0, 2);
    ASSERT_TRUE(remote);
    // The node of most points below the root: its range answers 503 whatever is tried.
    std::uint32_t victim = 1;
    for (std::uint32_t i = 1; i < remote->nodes().size(); ++i)
        if (remote->nodes()[i].points > remote->nodes()[victim].points) victim = i;
    const cloud::StoreNode v = remote->nodes()[victim];
    ASSERT_GT(v.points, 0u);
    pcvr::test::HttpFaults faults;
    faults.alwaysUnavailable = std::make_pair(v.offset, v.offset + v.byteSize - 1);
    server.setFaults(faults);
    auto clouds = cloudsOf(std::move(remote), 2'000'000, false, 1e9);
    ASSERT_TRUE(clouds);
    const std::vector<View> frames = views(clouds->streamer().sources()[0]->header().bounds);
    auto renderer = StereoRenderer::create(RenderSettings{});
    ASSERT_TRUE(renderer.ok());
    // Every frame is drawn, the first too, without the node's points and with no others lost.
    for (int f = 0; f < 2; ++f) {
        auto times = clouds->render(**renderer, std::span(&frames[0], 1));
        ASSERT_TRUE(times.ok()) << times.error().message();
        EXPECT_EQ(times->pointsDrawn, 1065u - v.points) << "frame " << f;
    }
    EXPECT_EQ(clouds->streamer().stats().failures, 1u);
}

class EptFrames : public GlTest {};

TEST_F(EptFrames, InPlaceEqualsTheStoreOfItsOwnTreeWholeAndInPart) {
    const auto dir = pcvr::test::scratchDir("ept_frames");
    const pcvr::test::EptDataset d = pcvr::test::writeBinaryEpt(dir / "ept");
    const auto store = dir / "copy.pcvr";
    {
        auto ept = open(d.json);
        ASSERT_TRUE(ept);
        ASSERT_TRUE(cloud::copyToStore(*ept, store).ok());
    }
    // Every point, then 2500 of the 6000: the root and some of its children.
    for (const std::uint64_t budget : {std::uint64_t{2'000'000}, std::uint64_t{2500}}) {
        SCOPED_TRACE("budget " + std::to_string(budget));
        const bool whole = budget > d.points;
        auto inPlace = cloudsOf(open(d.json), budget, false, whole ? 1e9 : 1.0);
        auto fromStore = cloudsOf(open(store), budget, false, whole ? 1e9 : 1.0);
        ASSERT_TRUE(inPlace && fromStore);
        const Box3d bounds = inPlace->streamer().sources()[0]->header().bounds;
        const std::vector<std::uint64_t> drawn =
            expectSameFrames(*inPlace, *fromStore, views(bounds), !whole);
        ASSERT_EQ(drawn.size(), 3u);
        if (whole) EXPECT_EQ(drawn[0], d.points);
        expectSameNodes(*inPlace, *fromStore);
    }
}

TEST_F(EptFrames, OverHttpTheLocalDatasetsFramesFromAPartOfItsBytes) {
    const auto dir = pcvr::test::scratchDir("ept_frames_http");
    const pcvr::test::EptDataset d = pcvr::test::writeBinaryEpt(dir);
    pcvr::test::HttpServer server(dir);
    const std::string url = server.url("ept.json");
    auto local = cloudsOf(open(d.json), 2500);
    auto remote = cloudsOf(open(url), 2500);
    ASSERT_TRUE(local && remote);
    EXPECT_EQ(remote->streamer().sources()[0]->name(), url);
    const std::vector<View> frames = views(local->streamer().sources()[0]->header().bounds);
    for (std::size_t f = 0; f < frames.size(); ++f) {
        expectSameFrames(*remote, *local, std::span(&frames[f], 1), true);
        expectSameNodes(*remote, *local);
        // The first view's: ept.json, the two hierarchy pages and its nodes' tiles only.
        if (f == 0)
            EXPECT_LT(server.bytesServed(), d.bytes * 3 / 4)
                << server.bytesServed() << " of " << d.bytes << " bytes";
    }
    EXPECT_EQ(remote->streamer().stats().failures, 0u);
}

}  // namespace
}  // namespace pcvr::render::test
