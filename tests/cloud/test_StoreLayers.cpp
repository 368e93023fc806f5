// Layered stores (pcvr build --layers, docs/layers.md "Layered stores"): one balanced subtree
// per layer in one store, each input point stored once, the same bytes in memory and out of
// core, layer files checked before any work, damage to the layer table detected.

#include "cloud/io/Reader.h"
#include "cloud/io/Transformed.h"
#include "cloud/scan/SyntheticScan.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "cloud/store/StoreLayers.h"
#include "tests/cloud/test_StoreSupport.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <tuple>
#include <vector>

namespace pcvr::cloud {
namespace {

using Key = std::tuple<double, double, double, int, int>;

std::vector<BuildInput> inputsOf(const std::filesystem::path& las) {
    return {{las.string(), [las] { return openInHorizontalUnits(las); }}};
}

/** A generated aerial scan with classes (ground, vegetation, buildings). */
std::filesystem::path aerialScan(const std::filesystem::path& dir, std::uint64_t points) {
    ScanOptions scan;
    scan.points = points;
    scan.seed = 3;
    const auto las = dir / "aerial.las";
    const Status written = writeSyntheticScan(scan, las);
    EXPECT_TRUE(written.ok()) << written.error().message();
    return las;
}

// Positions to the stored float precision (0.1 mm at this scan's size), class and intensity.
std::vector<Key> keysOf(const std::vector<test::BuiltPoint>& pts) {
    std::vector<Key> out;
    for (const test::BuiltPoint& p : pts)
        out.emplace_back(std::round(p.position.x * 1e4), std::round(p.position.y * 1e4),
                         std::round(p.position.z * 1e4), p.classification, p.intensity);
    std::sort(out.begin(), out.end());
    return out;
}

std::vector<Key> inputKeys(const std::filesystem::path& las) {
    auto reader = openInHorizontalUnits(las);
    EXPECT_TRUE(reader.ok());
    std::vector<Key> out;
    PointChunk chunk;
    for (;;) {
        auto got = (*reader)->read(chunk, 1u << 16);
        EXPECT_TRUE(got.ok());
        if (!got.ok() || *got == 0) break;
        for (std::size_t i = 0; i < chunk.size(); ++i)
            out.emplace_back(
                std::round(chunk.position[i].x * 1e4), std::round(chunk.position[i].y * 1e4),
                std::round(chunk.position[i].z * 1e4), chunk.classification[i], chunk.intensity[i]);
    }
    std::sort(out.begin(), out.end());
    return out;
}

std::vector<unsigned char> bytesOf(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(StoreLayers, EachPointOnceInOneBalancedSubtreePerClass) {
    const auto dir = test::scratchDir("StoreLayers.Classes");
    const auto las = aerialScan(dir, 60'000);
    const std::vector<BuildInput> inputs = inputsOf(las);
    auto rules = classificationLayers(inputs);
    ASSERT_TRUE(rules.ok()) << rules.error().message();
    std::vector<std::string> names;
    for (const LayerRule& r : *rules) names.push_back(r.name);
    EXPECT_NE(std::find(names.begin(), names.end(), "ground"), names.end());
    EXPECT_NE(std::find(names.begin(), names.end(), "building"), names.end());
    EXPECT_NE(std::find(names.begin(), names.end(), "high vegetation"), names.end());

    BuildOptions options;
    options.nodePoints = 512;
    auto stats = buildLayeredStore(inputs, dir / "layered.pcvr", options, *rules);
    ASSERT_TRUE(stats.ok()) << stats.error().message();
    auto store = Store::open(dir / "layered.pcvr");
    ASSERT_TRUE(store.ok()) << store.error().message();
    const StoreHeader& h = (*store)->header();
    EXPECT_EQ(h.points, 60'000u);
    ASSERT_EQ(h.layers.size(), rules->size());  // every class has points: no rest layer

    // The multiset of stored points is the input's.
    auto pts = test::readAllNodes(**store);
    ASSERT_TRUE(pts.ok()) << pts.error().message();
    EXPECT_EQ(keysOf(*pts), inputKeys(las));

    // Each node in one layer's subtree holds only that layer's class; the subtree keeps the
    // builder's balance (every node K points but one, ceil(points / K) nodes); nodes above the
    // layers' roots hold none.
    const std::vector<std::uint8_t> of = storeNodeLayers(h, (*store)->nodes());
    std::vector<std::uint64_t> points(h.layers.size(), 0);
    std::vector<std::uint32_t> nodes(h.layers.size(), 0), partial(h.layers.size(), 0);
    for (const test::BuiltPoint& p : *pts) {
        ASSERT_NE(of[p.node], kNoStoreLayer);
        EXPECT_EQ(p.classification, (*rules)[of[p.node]].classes[0]) << "node " << p.node;
    }
    for (std::size_t i = 0; i < of.size(); ++i) {
        const StoreNode& n = (*store)->nodes()[i];
        if (of[i] == kNoStoreLayer) {
            EXPECT_EQ(n.points, 0u);
            EXPECT_GT(n.childCount, 0u);
            continue;
        }
        points[of[i]] += n.points;
        ++nodes[of[i]];
        if (n.points != h.nodePoints) {
            ++partial[of[i]];
            EXPECT_EQ(n.childCount, 0u);
        }
    }
    for (std::size_t l = 0; l < h.layers.size(); ++l) {
        const StoreLayer& layer = h.layers[l];
        EXPECT_EQ(layer.name, (*rules)[l].name);
        EXPECT_EQ(layer.rule, "{\"classes\":[" + std::to_string((*rules)[l].classes[0]) + "]}");
        ASSERT_TRUE(layer.classes);
        EXPECT_EQ(points[l], layer.points);
        EXPECT_EQ(nodes[l], layer.nodes);
        EXPECT_EQ(layer.nodes, (layer.points + 511) / 512) << layer.name;
        EXPECT_LE(partial[l], 1u) << layer.name;
        EXPECT_EQ(of[layer.root], l);
    }
    // The header's ranges are those of every input point, as a build without layers.
    auto plain = buildStore(std::span<const BuildInput>(inputs), dir / "plain.pcvr", options);
    ASSERT_TRUE(plain.ok());
    auto single = Store::open(dir / "plain.pcvr");
    ASSERT_TRUE(single.ok());
    EXPECT_EQ(h.ranges, (*single)->header().ranges);
    EXPECT_EQ(h.bounds.min, (*single)->header().bounds.min);
    EXPECT_EQ(h.bounds.max, (*single)->header().bounds.max);
    EXPECT_TRUE((*single)->header().layers.empty());
    // No temporary store is left beside the output.
    for (const auto& entry : std::filesystem::directory_iterator(dir))
        EXPECT_EQ(entry.path().string().find(".layer-"), std::string::npos) << entry.path();
}

TEST(StoreLayers, OutOfCoreWritesTheSameBytesAsInMemory) {
    const auto dir = test::scratchDir("StoreLayers.OutOfCore");
    const auto las = aerialScan(dir, 400'000);
    const std::vector<BuildInput> inputs = inputsOf(las);
    const std::vector<LayerRule> rules = {{"ground", {2}, {}}, {"vegetation", {3, 4, 5}, {}}};
    BuildOptions options;
    options.nodePoints = 1024;
    options.priorityCells = 1u << 16;
    auto inMemory = buildLayeredStore(inputs, dir / "a.pcvr", options, rules);
    ASSERT_TRUE(inMemory.ok()) << inMemory.error().message();
    EXPECT_FALSE(inMemory->outOfCore);
    options.maxMemoryBytes = 24u << 20;
    auto outOfCore = buildLayeredStore(inputs, dir / "b.pcvr", options, rules);
    ASSERT_TRUE(outOfCore.ok()) << outOfCore.error().message();
    EXPECT_TRUE(outOfCore->outOfCore);
    EXPECT_EQ(bytesOf(dir / "a.pcvr"), bytesOf(dir / "b.pcvr"));
    auto store = Store::open(dir / "b.pcvr");
    ASSERT_TRUE(store.ok()) << store.error().message();
    // Two listed layers and the rest (buildings and the other classes).
    const StoreHeader& h = (*store)->header();
    ASSERT_EQ(h.layers.size(), 3u);
    EXPECT_EQ(h.layers[2].name, "rest");
    EXPECT_EQ(h.layers[2].rule, "{\"rest\":true}");
    ASSERT_TRUE(h.layers[2].classes);
    EXPECT_EQ((*h.layers[2].classes)[0] & 0b111100u, 0u);   // not 2..5
    EXPECT_NE((*h.layers[2].classes)[0] & 0b1000000u, 0u);  // 6, buildings
    EXPECT_EQ(h.layers[0].points + h.layers[1].points + h.layers[2].points, 400'000u);
}

TEST(StoreLayers, DamagedLayerTablesAreDetected) {
    const auto dir = test::scratchDir("StoreLayers.Damage");
    const auto las = aerialScan(dir, 20'000);
    const std::vector<LayerRule> rules = {{"ground", {2}, {}}};
    BuildOptions options;
    options.nodePoints = 256;
    ASSERT_TRUE(buildLayeredStore(inputsOf(las), dir / "s.pcvr", options, rules).ok());
    auto store = Store::open(dir / "s.pcvr");
    ASSERT_TRUE(store.ok()) << store.error().message();
    const std::uint64_t at = 256 + 112ull * (*store)->header().nodeCount;
    store->reset();
    std::filesystem::copy_file(dir / "s.pcvr", dir / "d.pcvr");
    test::flipByte(dir / "d.pcvr", at + 8, 0x01);  // the first layer's points
    auto damaged = Store::open(dir / "d.pcvr");
    ASSERT_FALSE(damaged.ok());
    EXPECT_EQ(damaged.error().kind, ErrorKind::BadInput);
    EXPECT_NE(damaged.error().message().find("layer table checksum mismatch"), std::string::npos)
        << damaged.error().message();
}

TEST(StoreLayers, LayerFilesThatCannotBeUsedSayWhere) {
    const auto dir = test::scratchDir("StoreLayers.Files");
    const auto write = [&](const std::string& text) {
        const auto file = dir / "layers.json";
        std::ofstream(file) << text;
        return file;
    };
    const struct {
        const char* text;
        const char* message;
    } cases[] = {
        {"{", "layers.json: not valid JSON"},
        {"[]", "layers.json: must be a non-empty JSON list of layers"},
        {R"([{"select": {}}])", "layers.json: [0].name: must be a non-empty string"},
        {R"([{"name": "a"}])", "layers.json: [0].select: is required"},
        {R"([{"name": "a", "select": {"classes": [256]}}])",
         "layers.json: [0].select.classes: must be a non-empty array of classes 0..255"},
        {R"([{"name": "a", "select": {"return": "first"}}])",
         "layers.json: [0].select.return: not a rule pcvr build --layers can use"},
        {R"([{"name": "a", "select": {"intensity": [5, 1]}}])",
         "layers.json: [0].select.intensity: must be [lo, hi]"},
        {R"([{"name": "a", "select": {}}, {"name": "a", "select": {}}])",
         "layers.json: [1].name: \"a\" is given twice"},
        {R"([{"name": "rest", "select": {}}])", "layers.json: [0].name: \"rest\" names"},
        {R"([{"name": "a", "select": {}, "colour": 1}])", "layers.json: [0].colour: unknown key"},
    };
    for (const auto& c : cases) {
        auto rules = parseLayerFile(write(c.text));
        ASSERT_FALSE(rules.ok()) << c.text;
        EXPECT_EQ(rules.error().kind, ErrorKind::BadInput);
        EXPECT_NE(rules.error().message().find(c.message), std::string::npos)
            << c.text << " -> " << rules.error().message();
    }
    auto good = parseLayerFile(write(
        R"([{"name": "ground", "select": {"classes": [2]}, "visible": false},
            {"name": "bright", "select": {"intensity": [1000, 65535]}}])"));
    ASSERT_TRUE(good.ok()) << good.error().message();
    ASSERT_EQ(good->size(), 2u);
    EXPECT_EQ(layerIndexOf(*good, 2, 5000), 0u);
    EXPECT_EQ(layerIndexOf(*good, 6, 5000), 1u);
    EXPECT_EQ(layerIndexOf(*good, 6, 10), 2u);  // the rest
    EXPECT_EQ(layerIndexOf(*good, -1, -1), 2u);
    EXPECT_FALSE(layerClassSet(*good, 1));  // intensity decides it
    EXPECT_TRUE(layerClassSet(*good, 0));
}

}  // namespace
}  // namespace pcvr::cloud
