// pcvr replay through a LOD store: `pcvr build`, a scene naming the store with a point budget,
// frames.csv counting the points drawn, determinism, bad budgets and damaged stores.

#include "cloud/store/Store.h"
#include "render/Image.h"
#include "tests/app/RunPcvr.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

namespace pcvr::test {
namespace {

using nlohmann::json;

/** The small coloured Autzen file (1065 points) as a store of 64-point nodes. */
std::filesystem::path buildStore(const std::filesystem::path& dir) {
    const auto store = dir / "autzen.pcvr";
    const RunResult r = runPcvr({"build", sharedData("las/1.2-with-color.las").string(), "-o",
                                 store.string(), "--node-points", "64", "--quiet"});
    EXPECT_EQ(r.exitCode, 0) << r.err;
    return store;
}

/** The points column of frames.csv, one entry per frame. */
std::vector<std::uint64_t> pointsColumn(const std::filesystem::path& csv) {
    std::ifstream in(csv);
    std::vector<std::uint64_t> out;
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line.substr(0, 48), "frame,t_ns,cpu_ms,gpu_ms,points,budget,nodes,tar");
    while (std::getline(in, line)) {
        std::vector<std::string> cols;
        std::stringstream row(line);
        for (std::string c; std::getline(row, c, ',');) cols.push_back(c);
        EXPECT_GE(cols.size(), 9u) << line;
        if (cols.size() < 9) continue;
        out.push_back(std::stoull(cols[4]));
        // A fixed budget: the scene's, and at most that many points per eye.
        EXPECT_LE(out.back(), 2 * std::stoull(cols[5])) << line;
        EXPECT_GT(std::stoull(cols[6]), 0u) << line;
    }
    return out;
}

RunResult replay(const std::filesystem::path& scene, const std::filesystem::path& trace,
                 const std::filesystem::path& out) {
    return runPcvr({"replay", scene.string(), "--trace", trace.string(), "--out", out.string()});
}

TEST(StoreReplay, DrawsTheSelectionUnderTheBudget) {
    const auto dir = scratchDir("store_replay");
    const auto store = buildStore(dir);
    const auto trace = writeShortTrace(dir);

    // A budget above the store's size: every visible node, at most all points in both eyes.
    RunResult r =
        replay(writeAutzenScene(dir, "all.json", store, {{"points", 100000}}), trace, dir / "all");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto all = pointsColumn(dir / "all/frames.csv");
    ASSERT_EQ(all.size(), 3u);
    for (std::uint64_t p : all) {
        EXPECT_GT(p, 0u);
        EXPECT_LE(p, 2u * 1065u);
    }
    // 300 points: at most four 64-point nodes, the same selection for both eyes.
    r = replay(writeAutzenScene(dir, "small.json", store, {{"points", 300}}), trace, dir / "small");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto small = pointsColumn(dir / "small/frames.csv");
    ASSERT_EQ(small.size(), 3u);
    for (std::size_t i = 0; i < small.size(); ++i) {
        EXPECT_GT(small[i], 0u);
        EXPECT_LE(small[i], 2u * 300u);
        EXPECT_LT(small[i], all[i]);
    }
    for (const char* eye : {"left", "right"}) {
        auto img = render::readImage(dir / "all/frames" / (std::string("000002_") + eye + ".png"));
        ASSERT_TRUE(img.ok()) << img.error().message();
        std::size_t lit = 0;
        for (int y = 0; y < img->height; ++y)
            for (int x = 0; x < img->width; ++x)
                if (img->at(x, y, 0) + img->at(x, y, 1) + img->at(x, y, 2) > 0) ++lit;
        EXPECT_GT(lit, 500u) << eye << " eye shows no points";
    }
}

TEST(StoreReplay, IsDeterministic) {
    const auto dir = scratchDir("store_replay_twice");
    const auto store = buildStore(dir);
    const auto trace = writeShortTrace(dir);
    const auto scene = writeAutzenScene(dir, "scene.json", store, {{"points", 500}});
    ASSERT_EQ(replay(scene, trace, dir / "a").exitCode, 0);
    ASSERT_EQ(replay(scene, trace, dir / "b").exitCode, 0);
    EXPECT_EQ(pointsColumn(dir / "a/frames.csv"), pointsColumn(dir / "b/frames.csv"));
    for (const char* eye : {"left", "right"}) {
        const std::string name = std::string("frames/000002_") + eye + ".png";
        auto a = render::readImage(dir / "a" / name);
        auto b = render::readImage(dir / "b" / name);
        ASSERT_TRUE(a.ok() && b.ok());
        EXPECT_EQ(a->pixels, b->pixels) << name;
    }
}

TEST(StoreReplay, BadBudgetIsBadInput) {
    const auto dir = scratchDir("store_replay_budget");
    const auto trace = writeShortTrace(dir);
    const auto las = sharedData("las/1.2-with-color.las");
    for (const json& budget : {json{{"points", 0}}, json{{"points", -5}}, json{{"points", 1.5}},
                               json{{"points", "many"}}, json{{"points", 1e12}}, json(7)}) {
        const auto scene = writeAutzenScene(dir, "scene.json", las, budget);
        const RunResult r = replay(scene, trace, dir / "out");
        EXPECT_EQ(r.exitCode, 2) << budget.dump();
        EXPECT_NE(r.err.find("budget"), std::string::npos) << r.err;
    }
}

TEST(StoreReplay, DamagedNodeIsBadInputNotACrash) {
    const auto dir = scratchDir("store_replay_damaged");
    const auto store = buildStore(dir);
    std::uint64_t rootPayload = 0;
    {
        auto opened = cloud::Store::open(store);
        ASSERT_TRUE(opened.ok()) << opened.error().message();
        rootPayload = (*opened)->nodes()[0].offset;
    }
    std::string bytes = readFile(store);
    bytes[rootPayload + 3] = static_cast<char>(bytes[rootPayload + 3] ^ 0x41);
    const auto damaged = dir / "damaged.pcvr";
    writeFile(damaged, bytes);
    const RunResult r = replay(writeAutzenScene(dir, "scene.json", damaged, nullptr),
                               writeShortTrace(dir), dir / "out");
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_NE(r.err.find("damaged.pcvr"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("node 0"), std::string::npos) << r.err;
}

// docs/store.md, "Subset builds and merging": four `build --subset I/4` jobs and `merge` give a
// store with every point that draws the image of one build, when the budget takes every point.
TEST(StoreReplay, MergedSubsetsDrawLikeOneBuild) {
    const auto dir = scratchDir("store_replay_merged");
    const auto las = sharedData("las/1.2-with-color.las").string();
    std::vector<std::string> merge = {"merge"};
    for (int i = 0; i < 4; ++i) {
        const auto tile = (dir / ("tile" + std::to_string(i) + ".pcvr")).string();
        const RunResult r = runPcvr({"build", las, "-o", tile, "--node-points", "64", "--subset",
                                     std::to_string(i) + "/4", "--quiet"});
        ASSERT_EQ(r.exitCode, 0) << r.err;
        EXPECT_NE(r.err.find("tile " + std::to_string(i) + " of 4"), std::string::npos) << r.err;
        merge.push_back(tile);
    }
    const auto merged = dir / "merged.pcvr";
    merge.insert(merge.end(), {"-o", merged.string()});
    RunResult r = runPcvr(merge);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find("1065 points from 4 tiles"), std::string::npos) << r.err;
    r = runPcvr({"info", merged.string(), "--json"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const json info = json::parse(r.out);
    EXPECT_EQ(info["points"], 1065);
    EXPECT_EQ(info["merged_tiles"], 4);
    EXPECT_EQ(info["tiling"]["input_points"], 1065);
    // A bad subset and a missing tile are bad input that names what is wrong.
    r = runPcvr({"build", las, "-o", (dir / "x.pcvr").string(), "--subset", "4/4"});
    EXPECT_EQ(r.exitCode, 2);
    EXPECT_NE(r.err.find("--subset"), std::string::npos) << r.err;
    r = runPcvr({"merge", merge[1], merge[2], "-o", (dir / "x.pcvr").string()});
    EXPECT_EQ(r.exitCode, 2);
    EXPECT_NE(r.err.find("2 of the 4 tiles missing"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "x.pcvr"));

    const auto single = buildStore(dir);
    const auto trace = writeShortTrace(dir);
    const json budget = {{"points", 100000}};
    ASSERT_EQ(
        replay(writeAutzenScene(dir, "one.json", single, budget), trace, dir / "one").exitCode, 0);
    ASSERT_EQ(
        replay(writeAutzenScene(dir, "merged.json", merged, budget), trace, dir / "m").exitCode, 0);
    for (const char* eye : {"left", "right"}) {
        const std::string name = std::string("frames/000002_") + eye + ".png";
        auto a = render::readImage(dir / "one" / name);
        auto b = render::readImage(dir / "m" / name);
        ASSERT_TRUE(a.ok() && b.ok());
        ASSERT_EQ(a->pixels.size(), b->pixels.size());
        // Points of equal depth may win in another order; nothing else differs.
        std::size_t differ = 0, lit = 0;
        for (int y = 0; y < a->height; ++y)
            for (int x = 0; x < a->width; ++x) {
                bool same = true, on = false;
                for (int c = 0; c < 3; ++c) {
                    same = same && a->at(x, y, c) == b->at(x, y, c);
                    on = on || a->at(x, y, c) > 0;
                }
                differ += !same;
                lit += on;
            }
        EXPECT_GT(lit, 500u) << eye;
        EXPECT_LE(differ, lit / 100) << eye << ": " << differ << " of " << lit << " pixels differ";
    }
}

}  // namespace
}  // namespace pcvr::test
