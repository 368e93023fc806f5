// A layered store (pcvr build --layers, docs/layers.md "Layered stores") through selection,
// streaming and the GPU pool: it draws as the layerless store of the same scan, a hidden layer
// takes none of the budget (the visible layers get it) and leaves the pool.

#include "cloud/io/Transformed.h"
#include "cloud/scan/SyntheticScan.h"
#include "cloud/store/StoreBuilder.h"
#include "cloud/store/StoreLayers.h"
#include "render/ImageMetrics.h"
#include "render/Layers.h"
#include "render/StoreClouds.h"
#include "tests/render/GlTest.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

namespace pcvr::render::test {
namespace {

struct Built {
    std::filesystem::path plain, layered;
};

/** A generated aerial scan with classes (100,000 points, seed 3) built twice with 1024-point
 *  nodes: without layers and with a layer per class. */
const Built& aerialStores() {
    static const Built built = [] {
        const auto dir = pcvr::test::scratchDir("layered_store");
        const auto las = dir / "aerial.las";
        cloud::ScanOptions scan;
        scan.points = 100'000;
        scan.seed = 3;
        const Status written = cloud::writeSyntheticScan(scan, las);
        EXPECT_TRUE(written.ok()) << written.error().message();
        const std::vector<cloud::BuildInput> inputs = {
            {las.string(), [las] { return cloud::openInHorizontalUnits(las); }}};
        cloud::BuildOptions options;
        options.nodePoints = 1024;
        Built b{dir / "plain.pcvr", dir / "layered.pcvr"};
        EXPECT_TRUE(
            cloud::buildStore(std::span<const cloud::BuildInput>(inputs), b.plain, options).ok());
        auto rules = cloud::classificationLayers(inputs);
        EXPECT_TRUE(rules.ok());
        auto layered = cloud::buildLayeredStore(inputs, b.layered, options, *rules);
        EXPECT_TRUE(layered.ok()) << layered.error().message();
        return b;
    }();
    return built;
}

LayerSettings vegetation(bool visible) {
    LayerSettings l;
    l.name = "vegetation";
    l.select.classes = {3, 4, 5};
    l.visible = visible;
    return l;
}

class LayeredStore : public GlTest {
  protected:
    std::unique_ptr<StoreClouds> create(const std::filesystem::path& file, std::uint64_t budget,
                                        const std::vector<LayerSettings>& layers) {
        std::vector<std::unique_ptr<cloud::LodSource>> stores;
        auto store = cloud::Store::open(file);
        EXPECT_TRUE(store.ok()) << store.error().message();
        if (!store) return nullptr;
        stores.push_back(std::move(store).value());
        StoreCloudsSettings s;
        s.budgetPoints = budget;
        s.color.mode = ColorMode::Classification;
        s.layers = layers;
        s.sceneClouds = {0};
        // Refined to every point the budget allows, as a reference rendering is.
        s.pointsPerPixel = 1e6;
        auto clouds = StoreClouds::create(std::move(stores), s);
        EXPECT_TRUE(clouds.ok()) << clouds.error().message();
        return clouds ? std::move(clouds).value() : nullptr;
    }
    View overhead() const {
        auto opened = cloud::Store::open(aerialStores().plain);
        EXPECT_TRUE(opened.ok());
        const Box3d box = (*opened)->header().bounds;
        const glm::dvec3 c = box.center();
        const glm::dvec3 size = box.size();
        return makeView(96, 72,
                        Pose{{c.x, c.y, box.max.z + 1.5 * std::max(size.x, size.y)}, {1, 0, 0, 0}});
    }
};

/** Points of the selection per store layer (the last entry: nodes above the layers' roots). */
std::vector<std::uint64_t> selectedPerLayer(const StoreClouds& clouds, const cloud::Store& store) {
    const std::vector<std::uint8_t> of = cloud::storeNodeLayers(store.header(), store.nodes());
    std::vector<std::uint64_t> points(store.header().layers.size() + 1, 0);
    for (const cloud::SelectedNode& n : clouds.selection().nodes)
        points[of[n.node] == cloud::kNoStoreLayer ? points.size() - 1 : of[n.node]] += n.points;
    return points;
}

TEST_F(LayeredStore, DrawsTheLayerlessStoresFrameAtABudgetThatDrawsEverything) {
    const View view = overhead();
    RenderSettings settings;
    settings.color.mode = ColorMode::Classification;
    settings.pointSize.px = 2.0f;
    auto renderer = StereoRenderer::create(settings);
    ASSERT_TRUE(renderer.ok());
    auto plain = create(aerialStores().plain, 10'000'000, {});
    auto layered = create(aerialStores().layered, 10'000'000, {});
    ASSERT_TRUE(plain && layered);
    ASSERT_TRUE(plain->render(**renderer, std::span(&view, 1)).ok());
    const Image a = (*renderer)->readColor(0);
    ASSERT_TRUE(layered->render(**renderer, std::span(&view, 1)).ok());
    const Image b = (*renderer)->readColor(0);
    EXPECT_FALSE(plain->selection().budgetReached);
    EXPECT_FALSE(layered->selection().budgetReached);
    EXPECT_EQ(plain->selection().points, 100'000u);  // every point
    EXPECT_EQ(layered->selection().points, 100'000u);
    // The same points in other nodes and another draw order: only points at exactly equal
    // depth may resolve differently.
    const ImageDiff diff = compareImages(a, b, 0);
    EXPECT_LE(diff.differingFraction, 0.001) << diff.differingPixels << " pixels differ";
}

TEST_F(LayeredStore, AHiddenLayerSpendsItsBudgetOnTheVisibleOnes) {
    const View view = overhead();
    auto opened = cloud::Store::open(aerialStores().layered);
    ASSERT_TRUE(opened.ok());
    const cloud::Store& store = **opened;
    const std::vector<bool> off = hiddenStoreLayers({vegetation(false)}, 0, store.header().layers);
    std::uint64_t hiddenPoints = 0;
    for (std::size_t l = 0; l < off.size(); ++l) {
        // The scene's "vegetation" (3, 4, 5) hides each vegetation class's store layer.
        const std::string& name = store.header().layers[l].name;
        EXPECT_EQ(off[l], name.find("vegetation") != std::string::npos) << name;
        if (off[l]) hiddenPoints += store.header().layers[l].points;
    }
    ASSERT_GT(hiddenPoints, 5000u);

    // A budget that draws a part: a tenth of the points.
    const std::uint64_t budget = store.header().points / 10;
    auto shown = create(aerialStores().layered, budget, {vegetation(true)});
    auto hidden = create(aerialStores().layered, budget, {vegetation(false)});
    ASSERT_TRUE(shown && hidden);
    ASSERT_TRUE(shown->prepare(std::span(&view, 1)).ok());
    ASSERT_TRUE(hidden->prepare(std::span(&view, 1)).ok());
    EXPECT_TRUE(shown->selection().budgetReached);
    const std::vector<std::uint64_t> a = selectedPerLayer(*shown, store);
    const std::vector<std::uint64_t> b = selectedPerLayer(*hidden, store);
    std::uint64_t visibleA = 0, visibleB = 0, hiddenA = 0;
    for (std::size_t l = 0; l < off.size(); ++l) {
        if (off[l]) {
            hiddenA += a[l];
            EXPECT_EQ(b[l], 0u) << store.header().layers[l].name;
        } else {
            visibleA += a[l];
            visibleB += b[l];
            EXPECT_GE(b[l], a[l]) << store.header().layers[l].name;
        }
    }
    EXPECT_GT(hiddenA, 0u);
    EXPECT_GT(visibleB, visibleA);
    EXPECT_LE(hidden->selection().points, budget);
    EXPECT_GT(hidden->selection().points, budget * 9 / 10);  // the budget is spent
}

TEST_F(LayeredStore, AHiddenLayerLeavesTheGpuPool) {
    const View view = overhead();
    auto opened = cloud::Store::open(aerialStores().layered);
    ASSERT_TRUE(opened.ok());
    const cloud::Store& store = **opened;
    const std::vector<std::uint8_t> of = cloud::storeNodeLayers(store.header(), store.nodes());
    const std::vector<bool> off = hiddenStoreLayers({vegetation(false)}, 0, store.header().layers);
    auto clouds = create(aerialStores().layered, 10'000'000, {vegetation(true)});
    ASSERT_TRUE(clouds);
    const auto residentHidden = [&] {
        std::uint32_t n = 0;
        for (std::uint32_t i = 0; i < of.size(); ++i)
            n += of[i] != cloud::kNoStoreLayer && off[of[i]] && clouds->pool().contains({0, i});
        return n;
    };
    ASSERT_TRUE(clouds->prepare(std::span(&view, 1)).ok());
    const std::uint32_t before = clouds->pool().residentCount();
    EXPECT_GT(residentHidden(), 0u);
    clouds->setLayers({vegetation(false)});
    ASSERT_TRUE(clouds->prepare(std::span(&view, 1)).ok());
    EXPECT_EQ(residentHidden(), 0u);
    EXPECT_LT(clouds->pool().residentCount(), before);
    for (const cloud::SelectedNode& n : clouds->selection().nodes)
        EXPECT_TRUE(of[n.node] == cloud::kNoStoreLayer || !off[of[n.node]]) << n.node;
    // Shown again, its nodes come back.
    clouds->setLayers({vegetation(true)});
    ASSERT_TRUE(clouds->prepare(std::span(&view, 1)).ok());
    EXPECT_GT(residentHidden(), 0u);
}

}  // namespace
}  // namespace pcvr::render::test
