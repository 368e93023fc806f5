// pcvr build --layers (docs/layers.md, "Layered stores"): info lists the layers with their points
// and nodes; a bad --layers value or layer file is `file: where: what`, exit 2, and no store.

#include "tests/app/RunPcvr.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <string>

namespace pcvr::test {
namespace {

TEST(CliLayers, InfoListsTheLayersOfALayeredBuild) {
    const auto dir = scratchDir("cli_layers");
    const auto las = (dir / "aerial.las").string();
    RunResult r = runPcvr({"gen", "aerial", "--points", "50000", "--seed", "3", "-o", las});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto file = dir / "layers.json";
    std::ofstream(file) << R"([{"name": "ground", "select": {"classes": [2]}},
                               {"name": "vegetation", "select": {"classes": [3, 4, 5]}}])";
    const auto store = (dir / "a.pcvr").string();
    r = runPcvr(
        {"build", las, "-o", store, "--layers", file.string(), "--node-points", "1024", "--quiet"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    r = runPcvr({"info", store, "--json"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j["layers"].size(), 3u) << r.out;
    EXPECT_EQ(j["layers"][0]["name"], "ground");
    EXPECT_EQ(j["layers"][1]["select"], nlohmann::json::parse(R"({"classes": [3, 4, 5]})"));
    EXPECT_EQ(j["layers"][2]["name"], "rest");
    std::uint64_t points = 0;
    for (const auto& l : j["layers"]) {
        EXPECT_GT(l["points"].get<std::uint64_t>(), 0u);
        EXPECT_EQ(l["nodes"].get<std::uint64_t>(),
                  (l["points"].get<std::uint64_t>() + 1023) / 1024);
        points += l["points"].get<std::uint64_t>();
    }
    EXPECT_EQ(points, 50'000u);
    r = runPcvr({"info", store});
    EXPECT_NE(r.out.find("layer:         vegetation {\"classes\":[3,4,5]}"), std::string::npos)
        << r.out;

    // Without --layers: no layers.
    r = runPcvr({"build", las, "-o", (dir / "b.pcvr").string(), "--quiet"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    r = runPcvr({"info", (dir / "b.pcvr").string(), "--json"});
    EXPECT_TRUE(nlohmann::json::parse(r.out)["layers"].is_null());

    // Bad values and files: exit 2, the place named, no store.
    std::ofstream(dir / "bad.json") << R"([{"name": "x", "select": {"elevation": [0, 1]}}])";
    const std::pair<std::string, std::string> bad[] = {
        {"colours", "colours: --layers: neither \"classification\" nor a layer file"},
        {(dir / "bad.json").string(), "bad.json: [0].select.elevation: not a rule"},
    };
    for (const auto& [value, message] : bad) {
        const auto out = dir / "c.pcvr";
        r = runPcvr({"build", las, "-o", out.string(), "--layers", value, "--quiet"});
        EXPECT_EQ(r.exitCode, 2) << r.err;
        EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
        EXPECT_FALSE(std::filesystem::exists(out));
    }
}

}  // namespace
}  // namespace pcvr::test
