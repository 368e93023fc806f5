// `pcvr profile` (app/session/Profile.h): a short profile of a real scan and a generated store
// gives a report with a row per technique and a column per scene whose every figure was measured,
// the reference rendering scoring perfectly against itself and the node order (which changes no
// pixel) scoring the same accuracy either way.

#include "app/session/Profile.h"

#include "render/Image.h"
#include "tests/support/ScopedEnv.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

namespace pcvr::session {
namespace {

/** The cells of the markdown table that follows `heading` (header row first). */
std::vector<std::vector<std::string>> tableAfter(const std::string& report,
                                                 const std::string& heading) {
    std::vector<std::vector<std::string>> rows;
    const std::size_t at = report.find(heading);
    if (at == std::string::npos) return rows;
    std::istringstream in(report.substr(at));
    std::string line;
    bool inTable = false;
    while (std::getline(in, line)) {
        if (line.rfind("|", 0) != 0) {
            if (inTable) break;
            continue;
        }
        inTable = true;
        if (line.rfind("|---", 0) == 0) continue;
        std::vector<std::string> cells;
        std::istringstream cellsIn(line.substr(1));
        for (std::string cell; std::getline(cellsIn, cell, '|');) {
            const auto b = cell.find_first_not_of(' ');
            const auto e = cell.find_last_not_of(' ');
            cells.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
        }
        rows.push_back(cells);
    }
    return rows;
}

const ProfileRow& rowOf(const ProfileResult& r, const std::string& scene,
                        const std::string& technique) {
    for (const ProfileRow& row : r.rows)
        if (row.scene == scene && row.technique == technique) return row;
    ADD_FAILURE() << "no row " << scene << " / " << technique;
    static const ProfileRow none;
    return none;
}

TEST(Profile, QuickReportOfARealScanAndAStore) {
    const auto dir = test::scratchDir("profile_quick");
    test::ScopedEnv cache("XDG_CACHE_HOME", (dir / "cache").c_str());
    std::vector<ProfileScene> scenes;
    auto autzen = openInputs({test::sharedData("las/autzen_trim.las").string()});
    ASSERT_TRUE(autzen.ok()) << autzen.error().message();
    scenes.push_back({"autzen", *autzen});
    const nlohmann::json doc = {
        {"format", "pcvr-scene"},
        {"version", 1},
        {"clouds", {{{"generate", {{"kind", "aerial"}, {"points", 60000}, {"seed", 3}}}}}},
        {"start", {{"bounds_fraction", {0.5, 0.0, 0.9}}}},
        {"budget", {{"points", 20000}}}};
    auto aerial = parseScene(doc, "aerial.json", dir);
    ASSERT_TRUE(aerial.ok()) << aerial.error().message();
    scenes.push_back({"aerial", *aerial});

    ProfileOptions options;
    options.quick = true;
    options.frames = 3;
    options.warmup = 1;
    options.resolutionScale = 0.06;
    auto result = runProfile(scenes, options);
    ASSERT_TRUE(result.ok()) << result.error().message();
    const std::vector<Technique> techniques = profileTechniques();
    ASSERT_EQ(result->rows.size(), 2 * techniques.size());
    EXPECT_FALSE(result->machine.glRenderer.empty());
    EXPECT_GT(result->machine.cores, 0u);

    // Every figure was measured: two counted frames per run, each with a time.
    for (const ProfileRow& row : result->rows) {
        EXPECT_EQ(row.frames.size(), 2u) << row.scene << " / " << row.technique;
        EXPECT_GT(row.ms.median, 0.0) << row.scene << " / " << row.technique;
        EXPECT_GE(row.ms.p95, row.ms.median) << row.scene << " / " << row.technique;
        EXPECT_GT(row.points, 0.0) << row.scene << " / " << row.technique;
        EXPECT_GT(row.ssim, 0.0) << row.scene << " / " << row.technique;
        EXPECT_TRUE(row.passMs.contains("points")) << row.scene << " / " << row.technique;
    }
    for (const std::string scene : {"autzen", "aerial"}) {
        const ProfileRow& ref = rowOf(*result, scene, "reference rendering");
        EXPECT_EQ(ref.psnrDb, INFINITY) << scene;
        EXPECT_EQ(ref.ssim, 1.0) << scene;
        EXPECT_EQ(ref.holes, 0.0) << scene;
        const ProfileRow& ordered = rowOf(*result, scene, "front-to-back nodes");
        const ProfileRow& unordered = rowOf(*result, scene, "unordered nodes");
        EXPECT_EQ(ordered.psnrDb, unordered.psnrDb) << scene;
        EXPECT_EQ(ordered.ssim, unordered.ssim) << scene;
        EXPECT_EQ(ordered.holes, unordered.holes) << scene;
        // Neither scene names a look: its default is the shipped one.
        const ProfileRow& def = rowOf(*result, scene, "default");
        const ProfileRow& shipped = rowOf(*result, scene, "shipped default");
        EXPECT_EQ(shipped.group, "baseline");
        EXPECT_EQ(shipped.ssim, def.ssim) << scene;
        EXPECT_EQ(shipped.holes, def.holes) << scene;
    }
    // The shipped look draws the reference's splats: a plain file, drawn whole, is its own
    // reference; the store's budget leaves detail out, which the figures see.
    EXPECT_EQ(rowOf(*result, "autzen", "default").ssim, 1.0);
    EXPECT_EQ(rowOf(*result, "autzen", "default").holes, 0.0);
    EXPECT_LT(rowOf(*result, "aerial", "default").ssim, 1.0);
    // The store is swept over budgets; the plain file has none to sweep.
    ASSERT_EQ(result->budgets.size(), 2u);
    for (const BudgetRow& b : result->budgets) EXPECT_EQ(b.scene, "aerial");
    EXPECT_LT(result->budgets[0].budget, result->budgets[1].budget);
    // Precision: camera-relative is exact at 1e7 m, the float pipeline is not.
    ASSERT_EQ(result->precision.size(), 8u);
    for (const PrecisionRow& p : result->precision) {
        if (p.coordinates == "camera-relative") {
            EXPECT_EQ(p.differing, 0.0) << p.scene;
        } else if (p.shiftM > 0.0) {
            EXPECT_GT(p.differing, 0.0) << p.scene;
        }
    }

    const auto out = dir / "report";
    ASSERT_TRUE(writeProfileReport(*result, out).ok());
    const std::string report = test::readFile(out / "report.md");
    // A row per technique and a column per scene, every cell a number.
    for (const char* heading : {"## Time per stereo frame", "## What it buys"}) {
        const auto table = tableAfter(report, heading);
        ASSERT_EQ(table.size(), techniques.size() + 1) << heading;
        EXPECT_EQ(table[0], (std::vector<std::string>{"technique", "autzen", "aerial"}));
        for (std::size_t i = 1; i < table.size(); ++i) {
            EXPECT_EQ(table[i][0], techniques[i - 1].name);
            ASSERT_EQ(table[i].size(), 3u);
            for (std::size_t c = 1; c < 3; ++c) {
                const std::string& cell = table[i][c];
                EXPECT_TRUE(cell.rfind("inf", 0) == 0 || std::isdigit(cell[0]))
                    << heading << ": " << table[i][0] << ": '" << cell << "'";
            }
        }
    }
    for (const char* f : {"results.csv", "passes.csv", "frames.csv", "budgets.csv", "precision.csv",
                          "results.json"})
        EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
    const auto json = nlohmann::json::parse(test::readFile(out / "results.json"));
    EXPECT_EQ(json["rows"].size(), 2 * techniques.size());
    for (const char* png :
         {"plots/frametime_autzen.png", "plots/pareto_autzen.png", "plots/frametime_aerial.png",
          "plots/pareto_aerial.png", "plots/budget_aerial.png"}) {
        auto image = render::readImage(out / png);
        ASSERT_TRUE(image.ok()) << png << ": " << image.error().message();
        EXPECT_GT(image->width, 100) << png;
    }
}

TEST(Profile, SpreadIsMedianAndNearestRank95th) {
    EXPECT_EQ(spreadOf({}).median, 0.0);
    const Spread one = spreadOf({4.0});
    EXPECT_EQ(one.median, 4.0);
    EXPECT_EQ(one.p95, 4.0);
    const Spread four = spreadOf({4.0, 1.0, 3.0, 2.0});
    EXPECT_EQ(four.median, 2.5);
    EXPECT_EQ(four.p95, 4.0);
    std::vector<double> hundred;
    for (int i = 100; i >= 1; --i) hundred.push_back(i);
    EXPECT_EQ(spreadOf(hundred).p95, 95.0);
    EXPECT_EQ(spreadOf({INFINITY, INFINITY}).median, INFINITY);
}

}  // namespace
}  // namespace pcvr::session
