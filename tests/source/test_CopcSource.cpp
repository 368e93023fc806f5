// COPC files opened in place as LOD sources: the octree as the store's binary node table, every
// point once, the octree's own spacing, damaged chunks named and never shown, and a store copy
// of the same tree.

#include "cloud/io/Reader.h"
#include "cloud/io/Transformed.h"
#include "cloud/source/Sources.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreCopy.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <tuple>

namespace pcvr::cloud {
namespace {

const std::filesystem::path kColourCopc = test::sharedData("laz/1.2-with-color.copc.laz");

std::unique_ptr<LodSource> openOrFail(const std::filesystem::path& file,
                                      const SourceOptions& options = {}) {
    auto source = openSource(file, options);
    EXPECT_TRUE(source.ok()) << (source.ok() ? "" : source.error().message());
    return source.ok() ? std::move(source).value() : nullptr;
}

/** Every node's points as (x, y, z, r, g, b, intensity, class) on the file's 0.01 grid, sorted. */
using Key = std::tuple<long long, long long, long long, int, int, int, int, int>;
std::vector<Key> pointsOf(const LodSource& s) {
    std::vector<Key> out;
    for (std::uint32_t i = 0; i < s.nodes().size(); ++i) {
        auto node = s.readNode(i);
        EXPECT_TRUE(node.ok()) << node.error().message();
        if (!node) continue;
        EXPECT_EQ(node->size(), s.nodes()[i].points);
        for (std::size_t k = 0; k < node->size(); ++k) {
            const glm::dvec3 p = node->position(k);
            const glm::u16vec4 c = node->rgba16.empty() ? glm::u16vec4(0) : node->rgba16[k];
            out.emplace_back(std::llround(p.x * 100), std::llround(p.y * 100),
                             std::llround(p.z * 100), c.r, c.g, c.b,
                             node->intensity.empty() ? 0 : node->intensity[k],
                             node->classification.empty() ? 0 : node->classification[k]);
        }
    }
    std::sort(out.begin(), out.end());
    return out;
}

TEST(CopcSource, OctreeBecomesABreadthFirstBinaryTableHoldingEveryPointOnce) {
    auto s = openOrFail(kColourCopc);
    ASSERT_TRUE(s);
    EXPECT_STREQ(s->kind(), "copc");
    const std::span<const StoreNode> nodes = s->nodes();
    ASSERT_FALSE(nodes.empty());
    EXPECT_EQ(s->header().points, 1065u);
    EXPECT_EQ(s->header().colorDepth, 16);
    EXPECT_EQ(s->header().attributes, kRgb | kIntensity | kClassification);
    std::uint64_t points = 0;
    for (std::uint32_t i = 0; i < nodes.size(); ++i) {
        const StoreNode& n = nodes[i];
        points += n.points;
        EXPECT_LE(n.childCount, 2u);
        EXPECT_EQ(n.childCount == 0, n.firstChild < 0);
        if (n.points == 0) EXPECT_GT(n.childCount, 0u) << "node " << i;  // splits only
        for (std::uint32_t c = 0; c < n.childCount; ++c) {
            const StoreNode& child = nodes[static_cast<std::size_t>(n.firstChild) + c];
            EXPECT_GT(n.firstChild, static_cast<std::int32_t>(i));
            EXPECT_EQ(child.parent, static_cast<std::int32_t>(i));
            EXPECT_EQ(child.depth, n.depth + 1);
            for (int a = 0; a < 3; ++a) {
                EXPECT_GE(child.bounds.min[a], n.bounds.min[a]);
                EXPECT_LE(child.bounds.max[a], n.bounds.max[a]);
            }
        }
    }
    EXPECT_EQ(points, 1065u);
    // The same points as the whole file read by the LAZ reader (colours as stored).
    auto all = readAll(kColourCopc, 1u << 20);
    ASSERT_TRUE(all.ok());
    std::vector<Key> file;
    for (std::size_t k = 0; k < all->size(); ++k)
        file.emplace_back(std::llround(all->position[k].x * 100),
                          std::llround(all->position[k].y * 100),
                          std::llround(all->position[k].z * 100), all->rgb[k].r, all->rgb[k].g,
                          all->rgb[k].b, all->intensity[k], all->classification[k]);
    std::sort(file.begin(), file.end());
    EXPECT_TRUE(pointsOf(*s) == file);
}

TEST(CopcSource, NodesKeepTheOctreesSpacingAndPointsLieInTheirBoxes) {
    auto header = openReader(kColourCopc);
    ASSERT_TRUE(header.ok());
    const double rootSpacing = (*header)->header().copc->spacing;
    auto s = openOrFail(kColourCopc);
    ASSERT_TRUE(s);
    EXPECT_DOUBLE_EQ(s->nodeSpacingM(0), rootSpacing);
    bool deeper = false;
    for (std::uint32_t i = 0; i < s->nodes().size(); ++i) {
        const StoreNode& n = s->nodes()[i];
        const double spacing = s->nodeSpacingM(i);
        // A power-of-two fraction of the root's: an octree level's.
        const double levels = std::log2(rootSpacing / spacing);
        EXPECT_NEAR(levels, std::round(levels), 1e-9) << "node " << i;
        if (n.parent >= 0)
            EXPECT_LE(spacing, s->nodeSpacingM(static_cast<std::uint32_t>(n.parent)));
        deeper = deeper || levels >= 1.0;
        auto points = s->readNode(i);
        ASSERT_TRUE(points.ok()) << points.error().message();
        for (std::size_t k = 0; k < points->size(); ++k) {
            const glm::dvec3 p = points->position(k);
            const glm::dvec3 pad = 1e-3 * (n.bounds.max - n.bounds.min) + glm::dvec3(1e-6);
            EXPECT_TRUE(glm::all(glm::greaterThanEqual(p, n.bounds.min - pad)) &&
                        glm::all(glm::lessThanEqual(p, n.bounds.max + pad)))
                << "node " << i << " point " << k;
        }
    }
    EXPECT_TRUE(deeper);
}

TEST(CopcSource, ZScaleAppliesToPointsBoxesAndRanges) {
    auto plain = openOrFail(kColourCopc);
    SourceOptions options;
    options.zScale = 0.5;
    auto scaled = openOrFail(kColourCopc, options);
    ASSERT_TRUE(plain && scaled);
    EXPECT_DOUBLE_EQ(scaled->header().bounds.max.z, plain->header().bounds.max.z * 0.5);
    EXPECT_DOUBLE_EQ(scaled->nodes()[0].bounds.min.z, plain->nodes()[0].bounds.min.z * 0.5);
    ASSERT_TRUE(plain->header().ranges && scaled->header().ranges);
    EXPECT_DOUBLE_EQ(scaled->header().ranges->z->hi, plain->header().ranges->z->hi * 0.5);
    auto a = plain->readNode(0);
    auto b = scaled->readNode(0);
    ASSERT_TRUE(a.ok() && b.ok());
    ASSERT_EQ(a->size(), b->size());
    for (std::size_t k = 0; k < a->size(); ++k)
        EXPECT_NEAR(b->position(k).z, a->position(k).z * 0.5, 1e-4);
}

// zIntoHorizontalUnit: the factor comes from the file's own CRS (heights in feet, x and y in
// metres) as the source opens, the same source as one opened with that factor given, and the
// bytes read once: as many reads as an open with the factor given.
TEST(CopcSource, ZIntoTheHorizontalUnitIsFoundAsTheFileOpens) {
    auto reader = openReader(kColourCopc);
    ASSERT_TRUE(reader.ok());
    const std::optional<LinearUnits>& u = (*reader)->header().units;
    ASSERT_TRUE(u && u->horizontalM && u->verticalM);
    const double factor = zScaleFor(*u->horizontalM, *u->verticalM);
    ASSERT_NE(factor, 1.0);

    /** The file's bytes, counting the reads. */
    struct Counting final : ByteSource {
        std::shared_ptr<const ByteSource> inner;
        mutable std::atomic<int> reads{0};
        const std::string& name() const override { return inner->name(); }
        std::uint64_t size() const override { return inner->size(); }
        Status read(std::uint64_t offset, void* dst, std::size_t bytes) const override {
            ++reads;
            return inner->read(offset, dst, bytes);
        }
    };
    const auto openCounting = [](const SourceOptions& options) {
        auto counting = std::make_shared<Counting>();
        auto file = openFileBytes(kColourCopc);
        EXPECT_TRUE(file.ok());
        counting->inner = std::move(file).value();
        auto source = openSource(std::shared_ptr<const ByteSource>(counting), options);
        EXPECT_TRUE(source.ok()) << source.error().message();
        return std::pair{std::move(source).value(), counting->reads.load()};
    };
    SourceOptions given;
    given.zScale = factor;
    SourceOptions found;
    found.zScale = 0.25;  // not taken: the file's own factor is
    found.zIntoHorizontalUnit = true;
    auto [a, readsGiven] = openCounting(given);
    auto [b, readsFound] = openCounting(found);
    EXPECT_EQ(readsFound, readsGiven);
    EXPECT_GT(readsGiven, 0);
    ASSERT_EQ(a->nodes().size(), b->nodes().size());
    for (std::size_t i = 0; i < a->nodes().size(); ++i) {
        EXPECT_EQ(a->nodes()[i].bounds.min, b->nodes()[i].bounds.min) << i;
        EXPECT_EQ(a->nodes()[i].bounds.max, b->nodes()[i].bounds.max) << i;
    }
    ASSERT_TRUE(b->header().units);
    EXPECT_EQ(b->header().units->zScaled, factor);
    EXPECT_EQ(b->header().units->verticalM, b->header().units->horizontalM);
    EXPECT_EQ(b->header().bounds.max.z, a->header().bounds.max.z);
    auto pa = a->readNode(0);
    auto pb = b->readNode(0);
    ASSERT_TRUE(pa.ok() && pb.ok());
    ASSERT_EQ(pa->size(), pb->size());
    for (std::size_t k = 0; k < pa->size(); ++k) EXPECT_EQ(pa->position(k), pb->position(k));
}

TEST(CopcSource, ChannelSwitchingFileGivesLaszipsColoursInPlace) {
    // The PDAL file whose colours LASzip's reference decode fixes (tests/cloud/data).
    auto s = openOrFail(test::sourcePath("tests/cloud/data/autzen_clip_native.copc.laz"));
    ASSERT_TRUE(s);
    auto all = readAll(test::sourcePath("tests/cloud/data/autzen_clip_native.copc.laz"), 1000);
    ASSERT_TRUE(all.ok());
    std::vector<std::tuple<int, int, int>> want, got;
    for (const glm::u16vec3& c : all->rgb) want.emplace_back(c.r, c.g, c.b);
    for (const Key& k : pointsOf(*s))
        got.emplace_back(std::get<3>(k), std::get<4>(k), std::get<5>(k));
    std::sort(want.begin(), want.end());
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, want);
    EXPECT_EQ(got.size(), 43u);
}

TEST(CopcSource, DamagedChunkIsNamedByNodeAndByteAndNeverShown) {
    auto s = openOrFail(kColourCopc);
    ASSERT_TRUE(s);
    // The deepest node with points: flip bytes in the middle of its chunk.
    std::uint32_t victim = 0;
    for (std::uint32_t i = 0; i < s->nodes().size(); ++i)
        if (s->nodes()[i].points > 8) victim = i;
    const StoreNode v = s->nodes()[victim];
    std::string bytes = test::readFile(kColourCopc);
    for (std::uint64_t k = v.offset + v.byteSize / 2; k < v.offset + v.byteSize / 2 + 16; ++k)
        bytes[k] = static_cast<char>(bytes[k] ^ 0x5A);
    const auto damaged = test::scratchDir("copc_damaged") / "damaged.copc.laz";
    test::writeFile(damaged, bytes);
    auto d = openOrFail(damaged);
    ASSERT_TRUE(d);
    auto read = d->readNode(victim);
    ASSERT_FALSE(read.ok());
    const std::string message = read.error().message();
    EXPECT_NE(message.find("node " + std::to_string(victim)), std::string::npos) << message;
    EXPECT_NE(message.find("byte " + std::to_string(v.offset)), std::string::npos) << message;
    EXPECT_EQ(read.error().kind, ErrorKind::BadInput);
    // The other nodes read as before.
    for (std::uint32_t i = 0; i < d->nodes().size(); ++i)
        if (i != victim) EXPECT_TRUE(d->readNode(i).ok()) << "node " << i;
}

TEST(CopcSource, MalformedFilesAreBadInput) {
    const auto dir = test::scratchDir("copc_malformed");
    std::string bytes = test::readFile(kColourCopc);
    // Cut inside the point data: the hierarchy (an EVLR at the end) is gone.
    test::writeFile(dir / "cut.copc.laz", bytes.substr(0, bytes.size() / 2));
    auto cut = openSource(dir / "cut.copc.laz");
    ASSERT_FALSE(cut.ok());
    EXPECT_EQ(cut.error().kind, ErrorKind::BadInput) << cut.error().message();
    // A hierarchy entry whose key has a negative level (a fuzzer's find: the key check itself
    // shifted by it). The COPC info VLR comes first, after the 375-byte LAS 1.4 header and its
    // 54-byte VLR header; its root_hier_offset is at byte 40 of it.
    std::uint64_t hierarchy = 0;
    std::memcpy(&hierarchy, bytes.data() + 375 + 54 + 40, sizeof hierarchy);
    std::string negative = bytes;
    const std::int32_t level = -42008577;
    std::memcpy(negative.data() + hierarchy, &level, sizeof level);
    test::writeFile(dir / "negative_level.copc.laz", negative);
    auto neg = openSource(dir / "negative_level.copc.laz");
    ASSERT_FALSE(neg.ok());
    EXPECT_EQ(neg.error().kind, ErrorKind::BadInput) << neg.error().message();
    EXPECT_NE(neg.error().message().find("outside the octree"), std::string::npos)
        << neg.error().message();
    // An entry whose chunk would run past the end of the file (bytes at 24 of the entry).
    std::string longChunk = bytes;
    const std::int32_t chunkBytes = 0x7FFFFFF0;
    std::memcpy(longChunk.data() + hierarchy + 24, &chunkBytes, sizeof chunkBytes);
    test::writeFile(dir / "long_chunk.copc.laz", longChunk);
    auto past = openSource(dir / "long_chunk.copc.laz");
    ASSERT_FALSE(past.ok());
    EXPECT_NE(past.error().message().find("does not fit the file"), std::string::npos)
        << past.error().message();
    // More points in the nodes than the file holds (points at 28 of the entry).
    std::string morePoints = bytes;
    const std::int32_t points = 1 << 30;
    std::memcpy(morePoints.data() + hierarchy + 28, &points, sizeof points);
    test::writeFile(dir / "more_points.copc.laz", morePoints);
    auto more = openSource(dir / "more_points.copc.laz");
    ASSERT_FALSE(more.ok());
    EXPECT_NE(more.error().message().find("in the file"), std::string::npos)
        << more.error().message();
    // A LAZ file that is not COPC.
    auto plain = openSource(test::sharedData("laz/simple.laz"));
    ASSERT_FALSE(plain.ok());
    EXPECT_NE(plain.error().message().find("not a COPC file"), std::string::npos)
        << plain.error().message();
}

TEST(StoreCopy, ASourcesTreeIsWrittenAsAStoreNodeForNode) {
    auto s = openOrFail(kColourCopc);
    ASSERT_TRUE(s);
    const auto store = test::scratchDir("copc_store_copy") / "copy.pcvr";
    auto copied = copyToStore(*s, store);
    ASSERT_TRUE(copied.ok()) << copied.error().message();
    EXPECT_EQ(copied->points, 1065u);
    auto opened = Store::open(store);
    ASSERT_TRUE(opened.ok()) << opened.error().message();
    const Store& c = **opened;
    EXPECT_TRUE(c.header().sourceTree);
    ASSERT_EQ(c.nodes().size(), s->nodes().size());
    for (std::uint32_t i = 0; i < c.nodes().size(); ++i) {
        const StoreNode& a = s->nodes()[i];
        const StoreNode& b = c.nodes()[i];
        EXPECT_EQ(a.points, b.points);
        EXPECT_EQ(a.firstChild, b.firstChild);
        EXPECT_EQ(a.childCount, b.childCount);
        EXPECT_EQ(a.bounds.min, b.bounds.min) << "node " << i;
        EXPECT_EQ(a.bounds.max, b.bounds.max) << "node " << i;
    }
    EXPECT_TRUE(pointsOf(c) == pointsOf(*s));
    EXPECT_EQ(c.header().ranges, s->header().ranges);
}

}  // namespace
}  // namespace pcvr::cloud
