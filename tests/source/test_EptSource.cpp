// EPT datasets opened in place (cloud::openEpt, cloud::openSource on a path ending in ept.json):
// a binary dataset the test writes (three levels, a sub-page), a laszip dataset whose tile is a
// real LAZ file, and malformed ept.json, hierarchy pages and tiles reported as `file: where:
// what`.

#include "cloud/io/Reader.h"
#include "cloud/source/Sources.h"
#include "tests/source/EptData.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>

namespace pcvr::cloud {
namespace {

using test::EptPoint;

std::unique_ptr<LodSource> openOk(const std::filesystem::path& json) {
    auto source = openSource(json);
    EXPECT_TRUE(source.ok()) << source.error().message();
    return source ? std::move(source).value() : nullptr;
}

TEST(EptSource, ABinaryDatasetOpensAsItsOctreeWithEveryPoint) {
    const auto dir = test::scratchDir("ept_binary");
    const test::EptDataset d = test::writeBinaryEpt(dir);
    auto source = openOk(d.json);
    ASSERT_TRUE(source);
    EXPECT_STREQ(source->kind(), "ept");
    EXPECT_EQ(source->name(), d.json.string());
    const StoreHeader& h = source->header();
    EXPECT_EQ(h.points, d.points);
    EXPECT_EQ(h.attributes, kRgb | kIntensity | kClassification);
    EXPECT_EQ(h.colorDepth, 16);
    EXPECT_TRUE(h.ranges.has_value());
    // The conforming bounds are the points' own.
    EXPECT_GE(h.bounds.min.x, 0.5 - 1e-9);
    EXPECT_LE(h.bounds.max.z, 31.5 + 1e-9);
    EXPECT_EQ(h.depth >= 2, true);
    // Root spacing: the cube's width over span, halved per level.
    EXPECT_DOUBLE_EQ(source->nodeSpacingM(0), test::kEptCube / test::kEptSpan);

    // Every node with points is one of the dataset's, its points those of its tile in order,
    // inside the node's box; together every point once (nodes from the sub-page too).
    std::uint64_t seen = 0;
    std::size_t withPoints = 0;
    const auto nodes = source->nodes();
    for (std::uint32_t i = 0; i < nodes.size(); ++i) {
        auto pts = source->readNode(i);
        ASSERT_TRUE(pts.ok()) << pts.error().message();
        ASSERT_EQ(pts->size(), nodes[i].points);
        if (pts->size() == 0) continue;
        ++withPoints;
        // Which tile: the one whose first point is this node's first.
        const std::vector<EptPoint>* tile = nullptr;
        for (const auto& [key, points] : d.nodes)
            if (points.size() == pts->size() &&
                glm::distance(points[0].position, pts->position(0)) < 1e-4)
                tile = &points;
        ASSERT_NE(tile, nullptr) << "node " << i;
        for (std::size_t k = 0; k < pts->size(); ++k) {
            const glm::dvec3 p = pts->position(k);
            ASSERT_LT(glm::distance(p, (*tile)[k].position), 1e-4)
                << "node " << i << " point " << k;
            EXPECT_EQ(pts->rgba16[k], glm::u16vec4((*tile)[k].rgb, 65535));
            EXPECT_EQ(pts->intensity[k], (*tile)[k].intensity);
            EXPECT_EQ(pts->classification[k], (*tile)[k].classification);
            for (int a = 0; a < 3; ++a) {
                EXPECT_GE(p[a], nodes[i].bounds.min[a] - 1e-3);
                EXPECT_LE(p[a], nodes[i].bounds.max[a] + 1e-3);
            }
        }
        seen += pts->size();
    }
    EXPECT_EQ(seen, d.points);
    EXPECT_EQ(withPoints, d.nodes.size());
}

TEST(EptSource, ALaszipTileIsTheLazFilesPoints) {
    const auto dir = test::scratchDir("ept_laszip");
    const auto laz = test::sharedData("laz/simple.laz");
    const std::uint64_t points = test::writeLazEpt(dir, laz);
    ASSERT_GT(points, 0u);
    auto source = openOk(dir / "ept.json");
    ASSERT_TRUE(source);
    EXPECT_EQ(source->header().points, points);
    auto node = source->readNode(0);
    ASSERT_TRUE(node.ok()) << node.error().message();
    auto all = readAll(laz, 1u << 20);
    ASSERT_TRUE(all.ok());
    ASSERT_EQ(node->size(), all->size());
    for (std::size_t i = 0; i < all->size(); ++i) {
        // Float offsets from the node's centre, the scan hundreds of units across.
        ASSERT_LT(glm::distance(node->position(i), all->position[i]), 1e-3) << "point " << i;
        EXPECT_EQ(node->rgba16[i], glm::u16vec4(all->rgb[i], 65535));
        EXPECT_EQ(node->intensity[i], all->intensity[i]);
    }
}

/** The message of opening dir/ept.json and, where it opens, of reading every node. */
std::string failure(const std::filesystem::path& dir) {
    auto source = openSource(dir / "ept.json");
    if (!source) {
        EXPECT_EQ(source.error().kind, ErrorKind::BadInput);
        return source.error().message();
    }
    for (std::uint32_t i = 0; i < (*source)->nodes().size(); ++i)
        if (auto n = (*source)->readNode(i); !n) {
            EXPECT_EQ(n.error().kind, ErrorKind::BadInput);
            return n.error().message();
        }
    return "";
}

TEST(EptSource, MalformedDatasetsAreBadInputNamingFileAndPlace) {
    const auto dir = test::scratchDir("ept_malformed");
    const std::string json = (dir / "ept.json").string();
    const auto edit = [&](const std::function<void(nlohmann::json&)>& change) {
        test::writeBinaryEpt(dir, 300);
        std::ifstream in(dir / "ept.json");
        nlohmann::json j = nlohmann::json::parse(in);
        change(j);
        test::writeText(dir / "ept.json", j.dump());
    };
    test::writeBinaryEpt(dir, 300);
    test::writeText(dir / "ept.json", "{\"bounds\": [0, 0");
    EXPECT_EQ(failure(dir), json + ": not JSON");
    edit([](nlohmann::json& j) { j["bounds"] = {0, 0, 0, 64, 64, 32}; });
    EXPECT_EQ(failure(dir), json + ": bounds: not a cube");
    edit([](nlohmann::json& j) { j.erase("bounds"); });
    EXPECT_EQ(failure(dir), json + ": bounds: missing");  // was a read past the JSON (fuzz_ept)
    edit([](nlohmann::json& j) { j["bounds"] = {0, 0, 0, 64, 64}; });
    EXPECT_EQ(failure(dir), json + ": bounds: not an array of 6 numbers");
    edit([](nlohmann::json& j) { j["dataType"] = "zstandard"; });
    EXPECT_EQ(failure(dir), json + ": dataType: zstandard is not supported (laszip, binary)");
    edit([](nlohmann::json& j) { j["schema"].erase(0); });
    EXPECT_EQ(failure(dir), json + ": schema: no X, Y and Z dimensions");
    edit([](nlohmann::json& j) { j["schema"][3]["size"] = 3; });
    EXPECT_EQ(failure(dir), json + ": schema[3]: size 3 is not one of its type's");

    const std::string root = (dir / "ept-hierarchy" / "0-0-0-0.json").string();
    test::writeBinaryEpt(dir, 300);
    test::writeText(root, "{\"0-0-0-0\": 100, \"1-0-0\": 3}");
    EXPECT_EQ(failure(dir), root + ": 1-0-0: not a key D-X-Y-Z");
    test::writeText(root, "{\"0-0-0-0\": 100, \"1-2-0-0\": 3}");
    EXPECT_EQ(failure(dir), root + ": 1-2-0-0: key outside the octree");
    test::writeText(root, "{\"0-0-0-0\": 100, \"1-1-0-0\": \"3\"}");
    EXPECT_EQ(failure(dir), root + ": 1-1-0-0: the count is not -1 or a point count");
    test::writeText(root, "{\"0-0-0-0\": -1}");
    EXPECT_EQ(failure(dir), root + ": 0-0-0-0: the page names itself as a sub-page");
    std::filesystem::remove(dir / "ept-hierarchy" / "1-0-0-0.json");
    test::writeText(root, "{\"0-0-0-0\": 100, \"1-0-0-0\": -1}");
    EXPECT_NE(failure(dir).find((dir / "ept-hierarchy" / "1-0-0-0.json").string() + ": "),
              std::string::npos);

    // A tile one byte short: reported by the tile and its node, at open for the root.
    const test::EptDataset d = test::writeBinaryEpt(dir, 300);
    const auto tile = dir / "ept-data" / "1-1-1-0.bin";
    ASSERT_TRUE(std::filesystem::exists(tile));
    std::filesystem::resize_file(tile, std::filesystem::file_size(tile) - 1);
    const std::size_t n = d.nodes.at("1-1-1-0").size();
    EXPECT_EQ(failure(dir), tile.string() +
                                ": node 1-1-1-0: " + std::to_string(n * test::kEptRecord - 1) +
                                " bytes, not " + std::to_string(n) + " points of 29 bytes");
    // A point outside its cube: node 2-0-0-0's tile as node 2-3-3-1's (with its count).
    test::writeBinaryEpt(dir, 300);
    std::filesystem::copy_file(dir / "ept-data" / "2-0-0-0.bin", dir / "ept-data" / "2-3-3-1.bin",
                               std::filesystem::copy_options::overwrite_existing);
    {
        std::ifstream in(root);
        nlohmann::json page = nlohmann::json::parse(in);
        ASSERT_TRUE(page.contains("2-3-3-1"));
        page["2-3-3-1"] = d.nodes.at("2-0-0-0").size();
        in.close();
        test::writeText(root, page.dump());
    }
    EXPECT_EQ(failure(dir), (dir / "ept-data" / "2-3-3-1.bin").string() +
                                ": node 2-3-3-1: point 0 lies outside its octree cube");
    test::writeBinaryEpt(dir, 300);
    std::filesystem::remove(dir / "ept-data" / "0-0-0-0.bin");
    EXPECT_NE(failure(dir).find((dir / "ept-data" / "0-0-0-0.bin").string() + ": node 0-0-0-0: "),
              std::string::npos);

    // A laszip tile whose header count is not the hierarchy's.
    const auto lazDir = test::scratchDir("ept_malformed_laz");
    const std::uint64_t points = test::writeLazEpt(lazDir, test::sharedData("laz/simple.laz"));
    test::writeText(lazDir / "ept-hierarchy" / "0-0-0-0.json",
                    "{\"0-0-0-0\": " + std::to_string(points + 1) + "}");
    EXPECT_EQ(failure(lazDir), (lazDir / "ept-data" / "0-0-0-0.laz").string() +
                                   ": node 0-0-0-0: the LAZ header declares " +
                                   std::to_string(points) + " points, the hierarchy " +
                                   std::to_string(points + 1));
}

}  // namespace
}  // namespace pcvr::cloud
