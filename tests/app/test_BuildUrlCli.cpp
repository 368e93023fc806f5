// pcvr build with http:// inputs from the tests' own server (tests/support/HttpServer, 127.0.0.1
// on a port the OS picks, started and stopped here): the store built from a URL is byte for byte
// the one built from the local file, in memory and out of core, through injected faults; the
// file comes in ranges, never whole; a range that never comes fails the build naming the URL and
// the range, exit 2, with no store left behind.

#include "tests/app/RunPcvr.h"
#include "tests/support/HttpServer.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

namespace pcvr::test {
namespace {

std::string fileBytes(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

/** Builds input from its local path and from its URL on a server of its folder with faults
 *  (extra are more build options) and expects the same store, read in ranges of at most
 *  maxRange bytes. */
void expectSameStore(const std::filesystem::path& input, const std::string& name,
                     const std::vector<std::string>& extra, std::uint64_t maxRange) {
    const auto dir = scratchDir("cli_build_url_" + name);
    std::vector<std::string> local = {
        "build",         input.string(), "-o",     (dir / "local.pcvr").string(),
        "--node-points", "4096",         "--quiet"};
    local.insert(local.end(), extra.begin(), extra.end());
    RunResult r = runPcvr(local);
    ASSERT_EQ(r.exitCode, 0) << r.err;

    HttpServer server(input.parent_path());
    // Each is retried: a 503, a connection dropped in the middle of a body, a short body.
    HttpFaults faults;
    faults.unavailable = 1;
    faults.dropMidBody = 1;
    faults.shortBody = 1;
    server.setFaults(faults);
    const std::string url = server.url(input.filename().string());
    std::vector<std::string> remote = {
        "build", url, "-o", (dir / "remote.pcvr").string(), "--node-points", "4096", "--quiet"};
    remote.insert(remote.end(), extra.begin(), extra.end());
    r = runPcvr(remote);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const std::string a = fileBytes(dir / "local.pcvr");
    ASSERT_GT(a.size(), 0u);
    EXPECT_TRUE(a == fileBytes(dir / "remote.pcvr")) << name << ": the stores differ";

    // Read by ranges: no body is the whole file.
    const std::uint64_t size = std::filesystem::file_size(input);
    std::uint64_t bytes = 0;
    for (const HttpServer::Served& s : server.served()) {
        EXPECT_LE(s.last - s.first + 1, maxRange) << "bytes " << s.first << "-" << s.last;
        bytes += s.last - s.first + 1;
    }
    EXPECT_GE(bytes, size - 4096) << "every point is read";
}

TEST(CliBuildUrl, AStoreFromALasUrlIsTheLocalFilesStore) {
    // The LAS reader reads blocks of at most 1 MiB of records.
    expectSameStore(sharedData("las/autzen_trim.las"), "las", {}, std::uint64_t{1} << 20);
}

TEST(CliBuildUrl, AStoreFromALazUrlIsTheLocalFilesStore) {
    // One range per LAZ chunk (autzen_trim.laz: 50,000 points a chunk, about 270 KB).
    const std::filesystem::path laz = sharedData("laz/autzen_trim.laz");
    expectSameStore(laz, "laz", {}, std::filesystem::file_size(laz) / 2);
}

TEST(CliBuildUrl, OutOfCoreTheInputIsReadAgainByRanges) {
    // At the memory floor the builder reads its inputs several times: each time by ranges.
    const RunResult probe = runPcvr({"build", sharedData("las/autzen_trim.las").string(), "-o",
                                     (scratchDir("cli_build_url_probe") / "p.pcvr").string(),
                                     "--max-memory", "1M", "--node-points", "4096", "--quiet"});
    ASSERT_EQ(probe.exitCode, 0) << probe.err;
    ASSERT_NE(probe.err.find("out of core"), std::string::npos) << probe.err;
    expectSameStore(sharedData("las/autzen_trim.las"), "ooc", {"--max-memory", "1M"},
                    std::uint64_t{1} << 20);
}

TEST(CliBuildUrl, ARangeThatNeverComesFailsTheBuildNamingItAndLeavesNoStore) {
    const std::filesystem::path las = sharedData("las/autzen_trim.las");
    const auto dir = scratchDir("cli_build_url_missing");
    HttpServer server(las.parent_path());
    // A byte in the middle of the point records: its block answers 503 to every try.
    const std::uint64_t middle = std::filesystem::file_size(las) / 2;
    HttpFaults faults;
    faults.alwaysUnavailable = std::make_pair(middle, middle);
    server.setFaults(faults);
    const std::string url = server.url(las.filename().string());
    const RunResult r = runPcvr({"build", url, "-o", (dir / "s.pcvr").string(), "--quiet",
                                 "--temp-dir", (dir / "tmp").string()});
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_NE(r.err.find("pcvr: " + url + ": bytes "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("HTTP 503 (after 5 tries)"), std::string::npos) << r.err;
    // Nothing under the store's name, no temporary file left.
    EXPECT_FALSE(std::filesystem::exists(dir / "s.pcvr"));
    std::vector<std::filesystem::path> left;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
        if (e.is_regular_file()) left.push_back(e.path());
    EXPECT_TRUE(left.empty()) << left.size() << " files left, the first " << left.front();
}

TEST(CliBuildUrl, AUrlOfAnotherFormatThanLasOrLazIsBadInput) {
    const std::filesystem::path ply = sharedData("ply");
    std::filesystem::path first;
    for (const auto& e : std::filesystem::directory_iterator(ply))
        if (e.path().extension() == ".ply") first = e.path();
    ASSERT_FALSE(first.empty());
    HttpServer server(ply);
    const std::string url = server.url(first.filename().string());
    const auto dir = scratchDir("cli_build_url_ply");
    const RunResult r = runPcvr({"build", url, "-o", (dir / "s.pcvr").string(), "--quiet"});
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_NE(r.err.find(url + ": byte 0: not a LAS or LAZ file"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "s.pcvr"));
}

}  // namespace
}  // namespace pcvr::test
