// pcvr info and pcvr build on LAZ and COPC files: what info reports, and the exit code and
// message of a damaged file.

#include "tests/app/RunPcvr.h"
#include "tests/support/TestData.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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

}  // namespace
}  // namespace pcvr::test
