// pcvr info and pcvr build on LAZ and COPC files: what info reports, and the exit code and
// message of a damaged file; pcvr build -o X.copc.laz.

#include "tests/app/RunPcvr.h"
#include "tests/support/TestData.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace pcvr::test {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

TEST(CliLaz, InfoDescribesAPointwiseLazFile) {
    const RunResult r = runPcvr({"info", "--json", sharedData("laz/autzen_trim.laz").string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const json j = json::parse(r.out);
    EXPECT_EQ(j["format"], "LAZ");
    EXPECT_EQ(j["points"], 110000);
    EXPECT_EQ(j["crs"], true);
    EXPECT_EQ(j["laz"]["compressor"], "pointwise chunked");
    EXPECT_EQ(j["laz"]["chunk_size"], 50000);
    EXPECT_EQ(j["laz"]["chunks"], 3);
    EXPECT_TRUE(j["copc"].is_null());
}

TEST(CliLaz, InfoReportsTheCopcInfoAndHierarchy) {
    const std::string file = sharedData("laz/1.2-with-color.copc.laz").string();
    const RunResult r = runPcvr({"info", "--json", file});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const json j = json::parse(r.out);
    EXPECT_EQ(j["version"], "1.4");
    EXPECT_EQ(j["point_format"], 7);
    EXPECT_EQ(j["points"], 1065);
    EXPECT_EQ(j["laz"]["compressor"], "layered chunked");
    EXPECT_TRUE(j["laz"]["chunk_size"].is_null());
    EXPECT_EQ(j["copc"]["node_points"], 1065);
    EXPECT_EQ(j["copc"]["nodes"], j["laz"]["chunks"]);
    EXPECT_EQ(j["copc"]["center"].size(), 3u);
    const RunResult text = runPcvr({"info", file});
    ASSERT_EQ(text.exitCode, 0) << text.err;
    EXPECT_THAT(text.out, HasSubstr("COPC:"));
    EXPECT_THAT(text.out, HasSubstr("hierarchy:     1 pages,"));
}

TEST(CliLaz, DamagedChunkIsBadInputNamingTheChunk) {
    std::string bytes = readFile(sharedData("laz/autzen_trim.laz"));
    for (std::size_t i = 300000; i < 300016; ++i) bytes[i] = static_cast<char>(bytes[i] ^ 0x5A);
    const auto file = scratchDir("CliLaz_Damaged") / "damaged.laz";
    writeFile(file, bytes);
    const RunResult r = runPcvr({"info", file.string()});
    EXPECT_EQ(r.exitCode, 2);
    EXPECT_THAT(r.err, HasSubstr(file.string() + ": byte "));
    EXPECT_THAT(r.err, HasSubstr(": chunk 1 of 3 is damaged"));
    EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(CliLaz, BuildReadsCopcLikeAnyLaz) {
    const auto dir = scratchDir("CliLaz_Build");
    const auto store = dir / "copc.pcvr";
    const RunResult r = runPcvr(
        {"build", sharedData("laz/1.2-with-color.copc.laz").string(), "-o", store.string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const RunResult info = runPcvr({"info", "--json", store.string()});
    ASSERT_EQ(info.exitCode, 0) << info.err;
    EXPECT_EQ(json::parse(info.out)["points"], 1065);
}

TEST(CliLaz, BuildWritesCopcInMemoryAndOutOfCoreWithTheInputsCrs) {
    const auto dir = scratchDir("CliLaz_BuildCopc");
    const std::string input = sharedData("las/autzen_trim.las").string();
    const RunResult source = runPcvr({"info", "--json", input});
    ASSERT_EQ(source.exitCode, 0) << source.err;
    const json in = json::parse(source.out);
    // In memory, and under a bound that routes subtrees through temporary files.
    for (const char* memory : {"1G", "2M"}) {
        const auto out = dir / (std::string("autzen_") + memory + ".copc.laz");
        const RunResult r = runPcvr({"build", input, "-o", out.string(), "--max-memory", memory,
                                     "--temp-dir", dir.string()});
        ASSERT_EQ(r.exitCode, 0) << memory << ": " << r.err;
        EXPECT_THAT(r.err, HasSubstr("COPC, 110000 points")) << memory;
        if (std::string(memory) == "2M")
            EXPECT_THAT(r.err, HasSubstr("subtrees through temporary files"));
        const RunResult info = runPcvr({"info", "--json", out.string()});
        ASSERT_EQ(info.exitCode, 0) << info.err;
        const json j = json::parse(info.out);
        EXPECT_EQ(j["format"], "LAZ") << memory;
        EXPECT_EQ(j["point_format"], 7) << memory;
        EXPECT_EQ(j["points"], 110000) << memory;
        EXPECT_EQ(j["copc"]["node_points"], 110000) << memory;
        EXPECT_EQ(j["copc"]["nodes"], j["laz"]["chunks"]) << memory;
        EXPECT_EQ(j["crs_name"], in["crs_name"]) << memory;
        // The same coordinates (another offset may round them differently in the last bit).
        for (const char* end : {"min", "max"})
            for (int a = 0; a < 3; ++a)
                EXPECT_NEAR(j["bounds"][end][a].get<double>(), in["bounds"][end][a].get<double>(),
                            1e-6)
                    << memory << " " << end << a;
    }
    // Only the two outputs are left: no partial files, no temporary files.
    int files = 0;
    for (const auto& f : std::filesystem::directory_iterator(dir)) {
        ++files;
        EXPECT_THAT(f.path().filename().string(), HasSubstr(".copc.laz"));
    }
    EXPECT_EQ(files, 2);
}

TEST(CliLaz, BuildCopcOfBadInputOrOutputIsExit2AndLeavesNoFile) {
    const auto dir = scratchDir("CliLaz_BuildCopcBad");
    std::string bytes = readFile(sharedData("las/1.2-with-color.las"));
    bytes.resize(bytes.size() / 2);
    writeFile(dir / "cut.las", bytes);
    const RunResult cut =
        runPcvr({"build", (dir / "cut.las").string(), "-o", (dir / "cut.copc.laz").string()});
    EXPECT_EQ(cut.exitCode, 2) << cut.err;
    EXPECT_THAT(cut.err, HasSubstr("cut.las"));
    const RunResult folder = runPcvr({"build", sharedData("las/1.2-with-color.las").string(), "-o",
                                      (dir / "no" / "such" / "a.copc.laz").string()});
    EXPECT_EQ(folder.exitCode, 2) << folder.err;
    EXPECT_THAT(folder.err, HasSubstr("a.copc.laz: output: its folder"));
    for (const auto& f : std::filesystem::directory_iterator(dir))
        EXPECT_EQ(f.path().filename(), "cut.las");
}

TEST(CliLaz, BuildCopcOfAGeoTiffOnlyFileCarriesItsCrsAsWkt) {
    // mvk-thin.las has GeoTIFF keys only (EPSG:26995, metres, with US survey feet units); COPC
    // carries WKT only: the one PROJ writes for the keys, in feet.
    const auto dir = scratchDir("CliLaz_BuildCopcGeoTiff");
    const std::string input = sharedData("las/mvk-thin.las").string();
    const auto out = dir / "mvk.copc.laz";
    const RunResult r = runPcvr({"build", input, "-o", out.string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const RunResult a = runPcvr({"info", "--json", input});
    const RunResult b = runPcvr({"info", "--json", out.string()});
    ASSERT_EQ(b.exitCode, 0) << b.err;
    const json in = json::parse(a.out);
    const json copc = json::parse(b.out);
    EXPECT_EQ(copc["crs"], true);
    EXPECT_EQ(copc["crs_name"], in["crs_name"]);
    EXPECT_EQ(copc["crs_info"]["kind"], "projected");
    EXPECT_EQ(copc["units"], in["units"]);
}

}  // namespace
}  // namespace pcvr::test
