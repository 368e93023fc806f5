// pcvr info and pcvr replay on http:// URLs from the tests' own server (tests/support/HttpServer,
// 127.0.0.1 on a port the OS picks, started and stopped here): what info says of a COPC file and
// a store from a part of their bytes, replays that draw the local file's frames with faults
// injected, and a range that never comes reported by URL and range while the replay goes on.

#include "render/Image.h"
#include "tests/app/RunPcvr.h"
#include "tests/source/EptData.h"
#include "tests/support/HttpServer.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

namespace pcvr::test {
namespace {

using nlohmann::json;

const std::filesystem::path kCopc = sharedData("laz/1.2-with-color.copc.laz");

TEST(CliHttp, InfoDescribesACopcFileAndAStoreFromAPartOfTheirBytes) {
    HttpServer server(kCopc.parent_path());
    const std::string url = server.url(kCopc.filename().string());
    RunResult r = runPcvr({"info", "--json", url});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    json j = json::parse(r.out);
    EXPECT_EQ(j["format"], "copc");
    EXPECT_EQ(j["url"], url);
    EXPECT_EQ(j["points"], 1065);
    EXPECT_EQ(j["bytes"], std::filesystem::file_size(kCopc));
    // The header, the VLRs, the hierarchy and the root's chunk.
    EXPECT_GT(j["http"]["bytes_fetched"].get<std::uint64_t>(), 0u);
    EXPECT_LT(j["http"]["bytes_fetched"].get<std::uint64_t>(),
              std::filesystem::file_size(kCopc) / 2)
        << j.dump();
    EXPECT_EQ(server.bytesServed(), j["http"]["bytes_fetched"].get<std::uint64_t>());

    r = runPcvr({"info", url});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.out.find("format:        copc"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("fetched:"), std::string::npos) << r.out;

    const auto dir = scratchDir("cli_http_store");
    r = runPcvr({"build", kCopc.string(), "-o", (dir / "s.pcvr").string(), "--node-points", "64",
                 "--quiet"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    HttpServer stores(dir);
    r = runPcvr({"info", "--json", stores.url("s.pcvr")});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    j = json::parse(r.out);
    EXPECT_EQ(j["format"], "pcvr-store");
    EXPECT_EQ(j["points"], 1065);
    EXPECT_GT(j["nodes"].get<int>(), 1) << j.dump();
}

TEST(CliHttp, AMissingUrlIsBadInputNamingIt) {
    HttpServer server(kCopc.parent_path());
    const std::string url = server.url("nope.copc.laz");
    const RunResult r = runPcvr({"info", url});
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_NE(r.err.find(url), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("HTTP 404"), std::string::npos) << r.err;
}

/** Both eyes of the last frame of the short trace, as two images. */
std::vector<render::Image> lastFrame(const std::filesystem::path& out) {
    std::vector<render::Image> eyes;
    for (const char* eye : {"left", "right"}) {
        auto img = render::readImage(out / "frames" / (std::string("000002_") + eye + ".png"));
        EXPECT_TRUE(img.ok()) << (img ? "" : img.error().message());
        if (img) eyes.push_back(std::move(img).value());
    }
    return eyes;
}

std::string readText(const std::filesystem::path& file) {
    std::ifstream in(file);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(CliHttp, ReplayOverHttpDrawsTheLocalFilesFramesThroughFaults) {
    const auto dir = scratchDir("cli_http_replay");
    const auto trace = writeShortTrace(dir).string();
    RunResult r =
        runPcvr({"replay", kCopc.string(), "--trace", trace, "--out", (dir / "local").string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;

    HttpServer server(kCopc.parent_path());
    // From the first request on: a 503, a dropped connection, a short body, another range than
    // asked. Each is retried (after 0.25 s, 0.5 s...); all four may meet the first range, which
    // has five tries.
    HttpFaults faults;
    faults.unavailable = 1;
    faults.dropMidBody = 1;
    faults.shortBody = 1;
    faults.wrongRange = 1;
    server.setFaults(faults);
    const std::string url = server.url(kCopc.filename().string());
    r = runPcvr({"replay", url, "--trace", trace, "--out", (dir / "remote").string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find(url + ": copc opened over HTTP, 1065 points"), std::string::npos) << r.err;
    const std::vector<render::Image> a = lastFrame(dir / "local");
    const std::vector<render::Image> b = lastFrame(dir / "remote");
    ASSERT_EQ(a.size(), 2u);
    ASSERT_EQ(b.size(), 2u);
    for (std::size_t eye = 0; eye < 2; ++eye) {
        EXPECT_EQ(a[eye].width, b[eye].width);
        EXPECT_EQ(a[eye].pixels, b[eye].pixels) << "eye " << eye;
    }
    // The same points and nodes each frame (the CPU and GPU times differ).
    const auto columns = [](const std::string& csv) {
        std::vector<std::string> rows;
        std::istringstream in(csv);
        for (std::string line; std::getline(in, line);) {
            std::vector<std::string> cols;
            std::istringstream row(line);
            for (std::string c; std::getline(row, c, ',');) cols.push_back(c);
            rows.push_back(cols.size() > 6 ? cols[4] + "," + cols[5] + "," + cols[6] : line);
        }
        return rows;
    };
    EXPECT_EQ(columns(readText(dir / "local/frames.csv")),
              columns(readText(dir / "remote/frames.csv")));
}

TEST(CliHttp, ARangeThatNeverComesIsReportedAndTheReplayGoesOn) {
    const auto dir = scratchDir("cli_http_missing_range");
    HttpServer server(kCopc.parent_path());
    // A byte in the middle of the file lies in one node's chunk (the header and VLRs are at its
    // start, the hierarchy at its end): that range answers 503 to every try.
    const std::uint64_t middle = std::filesystem::file_size(kCopc) / 2;
    HttpFaults faults;
    faults.alwaysUnavailable = std::make_pair(middle, middle);
    server.setFaults(faults);
    const std::string url = server.url(kCopc.filename().string());
    const RunResult r = runPcvr({"replay", url, "--trace", writeShortTrace(dir).string(), "--out",
                                 (dir / "out").string(), "--no-images"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find(url + ": bytes "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("HTTP 503 (after 5 tries) (the node is left out)"), std::string::npos)
        << r.err;
    EXPECT_TRUE(std::filesystem::exists(dir / "out/frames.csv"));
}

TEST(CliHttp, AReplayFetchesEachRangeOnce) {
    // The session opens the URL once: the scene's units and the drawing take the same source,
    // so the header, the VLRs, the hierarchy and the root's chunk come once. The replay draws
    // the whole file at the default budget: every chunk is fetched, once.
    const auto dir = scratchDir("cli_http_once");
    HttpServer server(kCopc.parent_path());
    const std::string url = server.url(kCopc.filename().string());
    const RunResult r = runPcvr({"replay", url, "--trace", writeShortTrace(dir).string(), "--out",
                                 (dir / "out").string(), "--no-images"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const std::vector<HttpServer::Served> served = server.served();
    ASSERT_FALSE(served.empty());
    std::uint64_t bytes = 0;
    for (std::size_t i = 0; i < served.size(); ++i) {
        bytes += served[i].last - served[i].first + 1;
        for (std::size_t j = 0; j < i; ++j)
            EXPECT_FALSE(served[i] == served[j])
                << "bytes " << served[i].first << "-" << served[i].last << " sent twice";
    }
    EXPECT_EQ(bytes, server.bytesServed());
    // Opening reads the header and the VLRs in two 4 KiB blocks that reach into the first
    // chunks, fetched again as their nodes are: the file and at most those two blocks (opened
    // twice, it was 51,310 bytes of 33,684).
    EXPECT_LE(bytes, std::filesystem::file_size(kCopc) + 2 * 4096);
}

// An EPT dataset whose heights are in metres and x, y in feet (EPSG:2992+5703) is opened over
// HTTP once, z found to need scaling as it opens: no file probed or range fetched twice (each
// of its files is its own URL, so opening it again would send every request again), and the
// same for the colour COPC (heights in feet, x and y in metres).
TEST(CliHttp, AUrlWithHeightsInAnotherUnitIsOpenedOnce) {
    const auto dir = scratchDir("cli_http_z_once");
    const EptDataset d = writeBinaryEpt(dir / "ept", 3000);
    nlohmann::json j = nlohmann::json::parse(readText(d.json));
    j["srs"] = {{"authority", "EPSG"}, {"horizontal", "2992+5703"}};
    writeText(d.json, j.dump(1));
    RunResult info = runPcvr({"info", "--json", d.json.string()});
    ASSERT_EQ(info.exitCode, 0) << info.err;
    const json units = json::parse(info.out)["units"];
    ASSERT_NE(units["horizontal_m"], units["vertical_m"]) << units.dump();

    const std::string trace = writeShortTrace(dir).string();
    HttpServer eptServer(dir / "ept");
    HttpServer copcServer(kCopc.parent_path());
    for (const auto& [server, url] :
         {std::pair{&eptServer, eptServer.url("ept.json")},
          std::pair{&copcServer, copcServer.url(kCopc.filename().string())}}) {
        SCOPED_TRACE(url);
        const RunResult r = runPcvr(
            {"replay", url, "--trace", trace, "--out", (dir / "out").string(), "--no-images"});
        ASSERT_EQ(r.exitCode, 0) << r.err;
        EXPECT_NE(r.err.find("z is scaled"), std::string::npos) << r.err;
        const std::vector<HttpServer::Served> served = server->served();
        ASSERT_FALSE(served.empty());
        for (std::size_t a = 0; a < served.size(); ++a)
            for (std::size_t b = 0; b < a; ++b)
                EXPECT_FALSE(served[a] == served[b])
                    << served[a].target << ": bytes " << served[a].first << "-" << served[a].last
                    << " sent twice";
        EXPECT_EQ(server->requests(), served.size());
    }
}

}  // namespace
}  // namespace pcvr::test
