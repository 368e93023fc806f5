// pcvr info and pcvr replay on EPT datasets the test writes (tests/source/EptData.h): what info
// says of one, locally and over the tests' HTTP server, a damaged tile as `TILE: node D-X-Y-Z:
// what` with exit 2, and a replay that draws one in place.

#include "tests/app/RunPcvr.h"
#include "tests/source/EptData.h"
#include "tests/support/HttpServer.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace pcvr::test {
namespace {

using nlohmann::json;

TEST(CliEpt, InfoDescribesADatasetLocallyAndOverHttp) {
    const auto dir = scratchDir("cli_ept_info");
    const EptDataset d = writeBinaryEpt(dir, 3000);
    RunResult r = runPcvr({"info", "--json", d.json.string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    json j = json::parse(r.out);
    EXPECT_EQ(j["format"], "ept");
    EXPECT_EQ(j["points"], 3000);
    EXPECT_GT(j["nodes"].get<int>(), static_cast<int>(d.nodes.size()) - 1) << j.dump();

    HttpServer server(dir);
    const std::string url = server.url("ept.json");
    r = runPcvr({"info", "--json", url});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    j = json::parse(r.out);
    EXPECT_EQ(j["format"], "ept");
    EXPECT_EQ(j["points"], 3000);
    EXPECT_EQ(j["url"], url);
    EXPECT_TRUE(j["bytes"].is_null());
    // ept.json, two hierarchy pages and the root's tile: not every tile.
    EXPECT_LT(j["http"]["bytes_fetched"].get<std::uint64_t>(), d.bytes) << j.dump();
    r = runPcvr({"info", url});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.out.find("format:        ept"), std::string::npos) << r.out;
}

TEST(CliEpt, ADamagedTileIsBadInputNamingTheTileAndNode) {
    const auto dir = scratchDir("cli_ept_damaged");
    writeBinaryEpt(dir, 3000);
    const auto tile = dir / "ept-data" / "1-1-0-0.bin";
    ASSERT_TRUE(std::filesystem::exists(tile));
    std::filesystem::resize_file(tile, std::filesystem::file_size(tile) + 3);
    const RunResult r = runPcvr({"info", (dir / "ept.json").string()});
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_NE(r.err.find(tile.string() + ": node 1-1-0-0: "), std::string::npos) << r.err;
    writeText(dir / "ept.json", "[1, 2]");
    const RunResult bad = runPcvr({"info", (dir / "ept.json").string()});
    EXPECT_EQ(bad.exitCode, 2) << bad.err;
    EXPECT_NE(bad.err.find((dir / "ept.json").string() + ": not a JSON object"), std::string::npos)
        << bad.err;
}

TEST(CliEpt, AReplayDrawsADatasetInPlace) {
    const auto dir = scratchDir("cli_ept_replay");
    const EptDataset d = writeBinaryEpt(dir / "ept", 3000);
    const RunResult r =
        runPcvr({"replay", d.json.string(), "--trace", writeShortTrace(dir).string(), "--out",
                 (dir / "out").string(), "--no-images"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find(d.json.string() + ": ept opened in place, 3000 points"), std::string::npos)
        << r.err;
    EXPECT_TRUE(std::filesystem::exists(dir / "out/frames.csv"));
    // Nothing written beside the dataset (no store built, no cache).
    std::size_t files = 0;
    for (const auto& f : std::filesystem::recursive_directory_iterator(dir / "ept"))
        files += f.is_regular_file();
    EXPECT_EQ(files, d.nodes.size() + 3);
}

}  // namespace
}  // namespace pcvr::test
