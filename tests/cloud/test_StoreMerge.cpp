// Subset builds and merging (docs/store.md, "Subset builds and merging"): the tiling, the tiles
// of --subset I/N builds, and stores merged from them: every input point once, the store
// invariants, the upper tree's sampling, and tile sets that cannot be merged.

#include "cloud/store/Selector.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "cloud/store/StoreMerge.h"
#include "cloud/store/Streamer.h"
#include "cloud/store/Tiling.h"
#include "tests/cloud/test_StoreSupport.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>

namespace pcvr::cloud {
namespace {

using test::flipByte;
using test::idCloud;

/** A reader over points in memory whose header states a box (or none). */
class BoxedReader : public test::ChunkReader {
  public:
    BoxedReader(PointChunk points, std::optional<Box3d> box) : ChunkReader(std::move(points)) {
        mHeader = ChunkReader::header();
        mHeader.headerBounds = box;
    }
    const CloudHeader& header() const override { return mHeader; }

  private:
    CloudHeader mHeader;
};

Result<BuildStats> buildTile(const std::vector<PointChunk>& inputs, std::optional<Box3d> box,
                             const std::filesystem::path& store, BuildOptions options) {
    const InputOpener open = [&](std::size_t i) -> Result<std::unique_ptr<PointReader>> {
        return std::unique_ptr<PointReader>(std::make_unique<BoxedReader>(inputs[i], box));
    };
    return buildStore(inputs.size(), open, store, options);
}

/** Builds all N tiles into dir/tile-I.pcvr; returns their paths. */
std::vector<std::filesystem::path> buildTiles(const std::vector<PointChunk>& inputs,
                                              std::optional<Box3d> box,
                                              const std::filesystem::path& dir, std::uint32_t n,
                                              BuildOptions options) {
    std::vector<std::filesystem::path> tiles;
    for (std::uint32_t i = 0; i < n; ++i) {
        options.subset = Subset{i, n};
        tiles.push_back(dir / ("tile-" + std::to_string(i) + ".pcvr"));
        auto stats = buildTile(inputs, box, tiles.back(), options);
        EXPECT_TRUE(stats.ok()) << stats.error().message();
    }
    return tiles;
}

/** input as 4 tiles of K points per node merged into dir/m.pcvr, opened. */
std::unique_ptr<Store> mergedOfFour(const PointChunk& input, const std::filesystem::path& dir,
                                    std::uint32_t k) {
    BuildOptions options;
    options.nodePoints = k;
    const auto tiles = buildTiles({input}, std::nullopt, dir, 4, options);
    auto merged = mergeStores(tiles, dir / "m.pcvr");
    EXPECT_TRUE(merged.ok()) << merged.error().message();
    auto store = Store::open(dir / "m.pcvr");
    EXPECT_TRUE(store.ok()) << store.error().message();
    return store ? std::move(store).value() : nullptr;
}

void expectEveryPointOnce(const PointChunk& input, const Store& store) {
    auto stored = test::readAllNodes(store);
    ASSERT_TRUE(stored.ok()) << stored.error().message();
    ASSERT_EQ(stored->size(), input.size());
    std::vector<char> seen(input.size(), 0);
    for (const test::BuiltPoint& s : *stored) {
        const std::uint64_t id = s.intensity + (std::uint64_t{s.classification} << 16);
        ASSERT_LT(id, input.size());
        ASSERT_FALSE(seen[id]) << "point " << id << " stored twice";
        seen[id] = 1;
        for (int a = 0; a < 3; ++a)
            ASSERT_NEAR(s.position[a], input.position[id][a], 1e-4) << "point " << id;
        ASSERT_EQ(s.rgb, input.rgb[id]);
    }
}

TEST(Tiling, GridsAreClosestToSquareTiles) {
    Box3d square{{0, 0, 0}, {100, 100, 5}};
    EXPECT_EQ(makeTiling(4, square).gridX, 2u);
    EXPECT_EQ(makeTiling(4, square).gridY, 2u);
    Box3d wide{{0, 0, 0}, {400, 100, 5}};
    EXPECT_EQ(makeTiling(4, wide).gridX, 4u);
    Box3d tall{{0, 0, 0}, {100, 250, 5}};
    const Tiling six = makeTiling(6, tall);
    EXPECT_EQ(six.gridX, 2u);
    EXPECT_EQ(six.gridY, 3u);
    EXPECT_EQ(makeTiling(7, tall).gridY, 7u);  // a prime: strips across the longer side
    EXPECT_EQ(makeTiling(1, tall).count(), 1u);
    // Equally square either way: fewer columns.
    EXPECT_EQ(makeTiling(2, Box3d{{0, 0, 0}, {100, 100, 1}}).gridX, 1u);
    // A single point and a vertical line still give N tiles.
    Box3d point{{5, 5, 5}, {5, 5, 5}};
    EXPECT_EQ(makeTiling(4, point).count(), 4u);
    EXPECT_EQ(makeTiling(4, point).tileOf(5, 5), 0u);
}

TEST(Tiling, EveryPositionHasOneTileAndOutsidersGoToTheEdge) {
    const Tiling t = makeTiling(4, Box3d{{0, 0, 0}, {100, 100, 1}});
    EXPECT_EQ(t.tileOf(10, 10), 0u);
    EXPECT_EQ(t.tileOf(60, 10), 1u);
    EXPECT_EQ(t.tileOf(10, 60), 2u);
    EXPECT_EQ(t.tileOf(60, 60), 3u);
    EXPECT_EQ(t.tileOf(50, 50), 3u);  // a boundary belongs to the upper tile
    EXPECT_EQ(t.tileOf(100, 100), 3u);
    EXPECT_EQ(t.tileOf(-1e9, 1e9), 2u);
    EXPECT_EQ(t.tileOf(1e300, -1e300), 1u);
    EXPECT_EQ(t.tileOf(NAN, NAN), 0u);
    double x0, y0, x1, y1;
    t.tileBox(3, x0, y0, x1, y1);
    EXPECT_EQ(x0, 50.0);
    EXPECT_EQ(y1, 100.0);
}

TEST(Tiling, SubsetsParseOrSayWhy) {
    auto s = parseSubset("2/4", "--subset");
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s->index, 2u);
    EXPECT_EQ(s->count, 4u);
    for (const char* bad : {"4/4", "1", "/4", "1/", "-1/4", "1/0", "a/b", "1/4x", "0/70000"}) {
        auto r = parseSubset(bad, "--subset");
        ASSERT_FALSE(r.ok()) << bad;
        EXPECT_EQ(r.error().kind, ErrorKind::BadInput);
        EXPECT_NE(r.error().message().find("--subset"), std::string::npos);
    }
}

TEST(StoreMerge, FourSubsetsHoldEveryInputPointOnce) {
    const auto dir = test::scratchDir("StoreMerge.Four");
    // Two inputs; no header box, so the tiling comes from a pass over the points.
    const PointChunk a = idCloud(60'000, {1000, 2000, 10}, {400, 300, 20}, 3);
    PointChunk b = idCloud(40'000, {1100, 2100, 10}, {500, 250, 30}, 4);
    PointChunk all = a;
    for (std::size_t i = 0; i < b.size(); ++i) {
        const std::uint64_t id = a.size() + i;
        b.intensity[i] = static_cast<std::uint16_t>(id & 0xFFFF);
        b.classification[i] = static_cast<std::uint8_t>(id >> 16);
        all.appendFrom(b, i);
    }
    BuildOptions options;
    options.nodePoints = 1024;
    const auto tiles = buildTiles({a, b}, std::nullopt, dir, 4, options);
    std::uint64_t tilePoints = 0;
    for (const auto& t : tiles) {
        auto tile = Store::open(t);
        ASSERT_TRUE(tile.ok()) << tile.error().message();
        EXPECT_EQ((*tile)->header().subset.count, 4u);
        EXPECT_EQ((*tile)->header().inputPoints, 100'000u);
        EXPECT_GT((*tile)->header().points, 10'000u);  // the 2 x 2 grid splits the points
        tilePoints += (*tile)->header().points;
        test::expectTreeInvariants(**tile);
    }
    EXPECT_EQ(tilePoints, 100'000u);

    auto stats = mergeStores(tiles, dir / "merged.pcvr");
    ASSERT_TRUE(stats.ok()) << stats.error().message();
    EXPECT_EQ(stats->points, 100'000u);
    EXPECT_EQ(stats->tiles, 4u);
    EXPECT_EQ(stats->upperNodes, 3u);  // 2 x 2 tiles: a root over two halves
    auto merged = Store::open(dir / "merged.pcvr");
    ASSERT_TRUE(merged.ok()) << merged.error().message();
    const StoreHeader& h = (*merged)->header();
    EXPECT_TRUE(h.merged);
    EXPECT_EQ(h.mergedTiles, 4u);
    EXPECT_EQ(h.subset.count, 0u);
    expectEveryPointOnce(all, **merged);
    test::expectTreeInvariants(**merged);

    // The same bounds as one build of everything, and the root samples every tile.
    options.subset.reset();
    ASSERT_TRUE(test::buildFromChunks({a, b}, dir / "single.pcvr", options).ok());
    auto single = Store::open(dir / "single.pcvr");
    ASSERT_TRUE(single.ok());
    EXPECT_EQ(h.bounds.min, (*single)->header().bounds.min);
    EXPECT_EQ(h.bounds.max, (*single)->header().bounds.max);
    // Every tile keeps the ranges of all the inputs' points, so colours match across tiles.
    ASSERT_TRUE(h.ranges);
    EXPECT_EQ(h.ranges, (*single)->header().ranges);
    auto root = (*merged)->readNode(0);
    ASSERT_TRUE(root.ok());
    EXPECT_EQ(root->size(), 1024u);  // half of each half, whose roots gave half of each tile's
    const Tiling tiling = h.tiling;
    int perTile[4] = {0, 0, 0, 0};
    for (std::size_t i = 0; i < root->size(); ++i)
        ++perTile[tiling.tileOf(root->position(i).x, root->position(i).y)];
    for (int n : perTile) EXPECT_GT(n, 150);
}

TEST(StoreMerge, OutOfCoreTilesWithAWrongHeaderBox) {
    const auto dir = test::scratchDir("StoreMerge.OutOfCore");
    const PointChunk input = idCloud(120'000, {-300, 50, 0}, {600, 200, 10}, 9);
    // The header's box misses part of the points: those go to the edge tiles.
    const Box3d stated{{-200, 60, 0}, {200, 200, 10}};
    BuildOptions options;
    options.nodePoints = 512;
    options.maxMemoryBytes = 1;  // raised to the floor: out of core
    options.tempDir = dir;
    const auto tiles = buildTiles({input}, stated, dir, 6, options);
    auto first = Store::open(tiles[0]);
    ASSERT_TRUE(first.ok());
    EXPECT_EQ((*first)->header().tiling.minX, -200.0);  // from the header
    auto stats = mergeStores(tiles, dir / "merged.pcvr");
    ASSERT_TRUE(stats.ok()) << stats.error().message();
    auto merged = Store::open(dir / "merged.pcvr");
    ASSERT_TRUE(merged.ok()) << merged.error().message();
    expectEveryPointOnce(input, **merged);
    test::expectTreeInvariants(**merged);
}

TEST(StoreMerge, EmptyTilesAreValidAndSkipped) {
    const auto dir = test::scratchDir("StoreMerge.Empty");
    // All points in the lower left quarter of the stated box: three of four tiles are empty.
    const PointChunk input = idCloud(5'000, {0, 0, 0}, {40, 40, 5}, 5);
    const Box3d stated{{0, 0, 0}, {100, 100, 5}};
    BuildOptions options;
    options.nodePoints = 256;
    const auto tiles = buildTiles({input}, stated, dir, 4, options);
    auto empty = Store::open(tiles[3]);
    ASSERT_TRUE(empty.ok()) << empty.error().message();
    EXPECT_EQ((*empty)->header().points, 0u);
    EXPECT_TRUE((*empty)->nodes().empty());
    auto stats = mergeStores(tiles, dir / "merged.pcvr");
    ASSERT_TRUE(stats.ok()) << stats.error().message();
    EXPECT_EQ(stats->emptyTiles, 3u);
    EXPECT_EQ(stats->upperNodes, 0u);
    auto merged = Store::open(dir / "merged.pcvr");
    ASSERT_TRUE(merged.ok()) << merged.error().message();
    expectEveryPointOnce(input, **merged);
}

TEST(StoreMerge, TinyTilesGiveNodesOfOneOrNoPoint) {
    const auto dir = test::scratchDir("StoreMerge.Tiny");
    // One point per tile of a 4 x 1 grid: the nodes above them take half of one point, none.
    PointChunk input;
    input.reset(kIntensity | kClassification | kRgb);
    for (int i = 0; i < 4; ++i) {
        input.position.push_back(glm::dvec3(10.0 * i + 5.0, 1.0, 0.0));
        input.intensity.push_back(static_cast<std::uint16_t>(i));
        input.classification.push_back(0);
        input.rgb.push_back(glm::u16vec3(i));
    }
    BuildOptions options;
    options.nodePoints = 64;
    const auto tiles = buildTiles({input}, Box3d{{0, 0, 0}, {40, 2, 0}}, dir, 4, options);
    auto stats = mergeStores(tiles, dir / "merged.pcvr");
    ASSERT_TRUE(stats.ok()) << stats.error().message();
    auto merged = Store::open(dir / "merged.pcvr");
    ASSERT_TRUE(merged.ok()) << merged.error().message();
    EXPECT_EQ((*merged)->nodes()[0].points, 0u);
    expectEveryPointOnce(input, **merged);
}

TEST(StoreMerge, TileSetsThatCannotBeMergedSayWhyAndWriteNothing) {
    const auto dir = test::scratchDir("StoreMerge.Bad");
    const PointChunk input = idCloud(20'000, {0, 0, 0}, {100, 100, 5}, 6);
    BuildOptions options;
    options.nodePoints = 256;
    const auto tiles = buildTiles({input}, std::nullopt, dir, 4, options);
    const auto out = dir / "m.pcvr";
    const auto fails = [&](std::vector<std::filesystem::path> set, const std::string& says) {
        auto r = mergeStores(set, out);
        ASSERT_FALSE(r.ok()) << says;
        EXPECT_EQ(r.error().kind, ErrorKind::BadInput);
        EXPECT_NE(r.error().message().find(says), std::string::npos) << r.error().message();
        EXPECT_FALSE(std::filesystem::exists(out));
        EXPECT_FALSE(std::filesystem::exists(dir / "m.pcvr.partial"));
    };
    fails({tiles[0], tiles[1], tiles[2]}, "1 of the 4 tiles missing (3)");
    fails({tiles[0], tiles[1], tiles[2], tiles[2]}, "tile 2 is given twice");
    options.subset.reset();
    ASSERT_TRUE(test::buildFromChunks({input}, dir / "plain.pcvr", options).ok());
    fails({tiles[0], dir / "plain.pcvr"}, "not a tile of a subset build");
    std::filesystem::create_directories(dir / "other");
    const auto other = buildTiles({input}, std::nullopt, dir / "other", 2, options);
    fails({tiles[0], tiles[1], other[1], tiles[3]}, "a tile of another build");
    // A damaged payload below a tile's root is found while copying, with the tile's name.
    auto tile = Store::open(tiles[1]);
    ASSERT_TRUE(tile.ok());
    ASSERT_GT((*tile)->nodes().size(), 2u);
    const std::uint64_t at = (*tile)->nodes()[2].offset + 5;
    tile->reset();
    flipByte(tiles[1], at, 0x40);
    auto r = mergeStores(tiles, out);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message().find(tiles[1].string()), std::string::npos);
    EXPECT_NE(r.error().message().find("node 2: checksum mismatch"), std::string::npos)
        << r.error().message();
    EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(StoreMerge, DamagedMergedStoresAreDetectedLikeOthers) {
    const auto dir = test::scratchDir("StoreMerge.Damaged");
    std::unique_ptr<Store> merged =
        mergedOfFour(idCloud(20'000, {0, 0, 0}, {100, 100, 5}, 8), dir, 256);
    ASSERT_TRUE(merged);
    const std::uint64_t payload = merged->nodes()[7].offset + 3;
    const std::uint64_t table = 256 + 112 * 5 + 72;  // node 5's point count
    merged.reset();
    const auto flip = [](const std::filesystem::path& file, std::uint64_t at) {
        flipByte(file, at, 0x10);
    };
    std::filesystem::copy_file(dir / "m.pcvr", dir / "p.pcvr");
    flip(dir / "p.pcvr", payload);
    auto p = Store::open(dir / "p.pcvr");
    ASSERT_TRUE(p.ok());
    auto node = (*p)->readNode(7);
    ASSERT_FALSE(node.ok());
    EXPECT_NE(node.error().message().find("node 7: checksum mismatch"), std::string::npos);
    flip(dir / "m.pcvr", table);
    auto t = Store::open(dir / "m.pcvr");
    ASSERT_FALSE(t.ok());
    EXPECT_NE(t.error().message().find("node table checksum mismatch"), std::string::npos);
}

// A merged store selects and streams like any other (the render tests draw one too:
// StoreCloudsTest/Merged).
TEST(StoreMerge, MergedStoresSelectAndStream) {
    const auto dir = test::scratchDir("StoreMerge.Select");
    std::unique_ptr<Store> store =
        mergedOfFour(idCloud(40'000, {5e5, 5.7e6, 100}, {200, 200, 10}, 11), dir, 512);
    ASSERT_TRUE(store);
    const auto nodes = store->nodes();

    // From high above, looking down with a budget above the store: every node, parents first.
    View view;
    view.eyeInWorld.position = {5e5 + 100, 5.7e6 + 100, 2000};
    view.eyeInWorld.orientation =
        glm::quatLookAtRH(glm::dvec3(0, 0, -1), glm::dvec3(0.0, 1.0, 0.0));
    view.width = view.height = 4000;
    SelectorSettings settings;
    settings.pointBudget = 1'000'000;
    settings.pointsPerPixel = 1e9;  // refine everywhere
    Selector selector(settings);
    const std::span<const StoreNode> clouds[1] = {nodes};
    Selection s;
    selector.select(clouds, std::span(&view, 1), s);
    EXPECT_EQ(s.nodes.size(), nodes.size());
    EXPECT_EQ(s.points, 40'000u);
    std::vector<char> seen(nodes.size(), 0);
    for (const SelectedNode& n : s.nodes) {
        if (n.node != 0) {
            EXPECT_TRUE(seen[nodes[n.node].parent]) << "node " << n.node;
        }
        seen[n.node] = 1;
    }
    // A budget of a few nodes takes the upper tree first.
    settings.pointBudget = 2000;
    Selector small(settings);
    small.select(clouds, std::span(&view, 1), s);
    ASSERT_FALSE(s.nodes.empty());
    EXPECT_EQ(s.nodes[0].node, 0u);
    EXPECT_LE(s.points, 2000u);

    StreamerSettings stream;
    stream.synchronous = true;
    stream.cacheBytes = std::uint64_t{256} << 20;
    Streamer streamer({store.get()}, stream);
    std::vector<NodeKey> all;
    for (std::uint32_t i = 0; i < nodes.size(); ++i) all.push_back({0, i});
    streamer.request(all);
    for (const NodeKey& k : all) {
        auto p = streamer.find(k);
        ASSERT_TRUE(p) << "node " << k.node;
        EXPECT_EQ(p->size(), nodes[k.node].points);
    }
    EXPECT_TRUE(streamer.takeErrors().empty());
}

}  // namespace
}  // namespace pcvr::cloud
