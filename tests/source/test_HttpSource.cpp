// LOD sources over HTTP from the project's own test server (tests/support/HttpServer, 127.0.0.1,
// started and stopped here): the same nodes and points as the local files, fewer bytes than the
// file for a view of a part, every injected fault class recovered or reported with the URL and
// byte range, damaged bytes never taken for points, a bounded disk cache of ranges.

#include "cloud/source/Http.h"
#include "cloud/source/Sources.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreCopy.h"
#include "tests/support/HttpServer.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace pcvr::cloud {
namespace {

const std::filesystem::path kLazDir = test::sharedData("laz");
const std::string kCopcName = "1.2-with-color.copc.laz";

/** Fast retries for tests: 10 ms, then 20, 40. The stall timeout stays the default (15 s): a
 *  loaded machine's slow answer must not count as a fault. */
SourceOptions quick(int retries = 3) {
    SourceOptions o;
    o.http.retries = retries;
    o.http.backoffS = 0.01;
    return o;
}

std::unique_ptr<LodSource> openOrFail(const std::string& path, const SourceOptions& options) {
    auto s = openSource(path, options);
    EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message());
    return s.ok() ? std::move(s).value() : nullptr;
}

void expectSameNode(const LodSource& a, const LodSource& b, std::uint32_t i) {
    auto pa = a.readNode(i);
    auto pb = b.readNode(i);
    ASSERT_TRUE(pa.ok()) << pa.error().message();
    ASSERT_TRUE(pb.ok()) << pb.error().message();
    EXPECT_EQ(pa->offsets, pb->offsets) << "node " << i;
    EXPECT_EQ(pa->rgba16, pb->rgba16) << "node " << i;
    EXPECT_EQ(pa->rgba8, pb->rgba8) << "node " << i;
    EXPECT_EQ(pa->intensity, pb->intensity) << "node " << i;
}

/** The first node below the root with points whose chunk lies past byte 4096 (beyond the
 *  header reads). */
std::uint32_t deepNode(const LodSource& s) {
    for (std::uint32_t i = 1; i < s.nodes().size(); ++i)
        if (s.nodes()[i].points > 8 && s.nodes()[i].offset > 4096) return i;
    ADD_FAILURE() << "no such node";
    return 0;
}

TEST(HttpSource, CopcOverHttpHasTheLocalFilesNodesAndPoints) {
    test::HttpServer server(kLazDir);
    auto local = openOrFail((kLazDir / kCopcName).string(), quick());
    auto remote = openOrFail(server.url(kCopcName), quick());
    ASSERT_TRUE(local && remote);
    EXPECT_EQ(remote->name(), server.url(kCopcName));
    ASSERT_EQ(local->nodes().size(), remote->nodes().size());
    for (std::uint32_t i = 0; i < local->nodes().size(); ++i) {
        EXPECT_EQ(local->nodes()[i].bounds.min, remote->nodes()[i].bounds.min);
        EXPECT_EQ(local->nodes()[i].points, remote->nodes()[i].points);
        EXPECT_EQ(local->nodeSpacingM(i), remote->nodeSpacingM(i));
        expectSameNode(*local, *remote, i);
    }
    EXPECT_EQ(local->header().ranges, remote->header().ranges);
    // Sequential reads reuse one connection.
    EXPECT_LT(server.connections(), server.requests() / 4);
}

TEST(HttpSource, OpeningAndOneNodeFetchFewerBytesThanTheFile) {
    test::HttpServer server(kLazDir);
    auto remote = openOrFail(server.url(kCopcName), quick());
    ASSERT_TRUE(remote);
    ASSERT_TRUE(remote->readNode(0).ok());
    const std::uint64_t file = std::filesystem::file_size(kLazDir / kCopcName);
    // Header, VLRs, hierarchy and the root's chunk: a part of the file.
    EXPECT_LT(server.bytesServed(), file * 3 / 4) << server.bytesServed() << " of " << file;
    EXPECT_GT(server.bytesServed(), remote->nodes()[0].byteSize);
}

TEST(HttpSource, StoreOverHttpReadsAndChecksItsPayloads) {
    const auto dir = test::scratchDir("http_store");
    auto copc = openOrFail((kLazDir / kCopcName).string(), quick());
    ASSERT_TRUE(copc);
    ASSERT_TRUE(copyToStore(*copc, dir / "copy.pcvr").ok());
    auto local = openOrFail((dir / "copy.pcvr").string(), quick());
    test::HttpServer server(dir);
    auto remote = openOrFail(server.url("copy.pcvr"), quick());
    ASSERT_TRUE(local && remote);
    EXPECT_STREQ(remote->kind(), "pcvr-store");
    for (std::uint32_t i = 0; i < local->nodes().size(); ++i) expectSameNode(*local, *remote, i);

    // A damaged copy on the server: the store's checksum refuses the node, by URL and node.
    const std::uint32_t victim = deepNode(*local);
    const StoreNode& v = local->nodes()[victim];
    test::HttpFaults faults;
    faults.corrupt = std::make_pair(v.offset + 3, v.offset + 3);
    server.setFaults(faults);
    auto damaged = openOrFail(server.url("copy.pcvr"), quick());
    ASSERT_TRUE(damaged);
    auto read = damaged->readNode(victim);
    ASSERT_FALSE(read.ok());
    EXPECT_NE(read.error().message().find(server.url("copy.pcvr")), std::string::npos);
    EXPECT_NE(read.error().message().find("node " + std::to_string(victim) + ": checksum mismatch"),
              std::string::npos)
        << read.error().message();
}

/** Opens the COPC URL with these faults on the next requests after opening, reads the deep
 *  node and expects the local node's points. */
void expectRecovers(const test::HttpFaults& faults, const char* what,
                    const SourceOptions& options = quick()) {
    SCOPED_TRACE(what);
    test::HttpServer server(kLazDir);
    auto local = openOrFail((kLazDir / kCopcName).string(), options);
    auto remote = openOrFail(server.url(kCopcName), options);
    ASSERT_TRUE(local && remote);
    const std::uint64_t retries = httpStats().retries;
    server.setFaults(faults);
    expectSameNode(*local, *remote, deepNode(*local));
    EXPECT_GT(httpStats().retries, retries);
}

TEST(HttpSource, EveryTransientFaultIsRetriedToTheSamePoints) {
    test::HttpFaults f;
    f.unavailable = 2;
    expectRecovers(f, "503 twice");
    f = {};
    f.dropMidBody = 1;
    expectRecovers(f, "connection dropped in the middle of the body");
    f = {};
    f.shortBody = 1;
    expectRecovers(f, "a whole response of half the range");
    f = {};
    f.longBody = 1;
    expectRecovers(f, "a response longer than the range");
    f = {};
    f.wrongRange = 1;
    expectRecovers(f, "another range than asked");
    // A stall of a minute (cut short when the server stops) against a 1 s stall timeout: the
    // timeout fires however loaded the machine is.
    f = {};
    f.slow = 1;
    f.slowSeconds = 60;
    SourceOptions stalling = quick();
    stalling.http.stallTimeoutS = 1.0;
    expectRecovers(f, "a response that stalls", stalling);
}

TEST(HttpSource, ARangeThatNeverComesIsReportedByUrlAndRange) {
    test::HttpServer server(kLazDir);
    auto remote = openOrFail(server.url(kCopcName), quick(2));
    ASSERT_TRUE(remote);
    const std::uint32_t victim = deepNode(*remote);
    const StoreNode& v = remote->nodes()[victim];
    test::HttpFaults f;
    f.alwaysUnavailable = std::make_pair(v.offset, v.offset + v.byteSize - 1);
    server.setFaults(f);
    auto read = remote->readNode(victim);
    ASSERT_FALSE(read.ok());
    const std::string m = read.error().message();
    EXPECT_NE(m.find(server.url(kCopcName)), std::string::npos) << m;
    EXPECT_NE(m.find("bytes " + std::to_string(v.offset) + "-" +
                     std::to_string(v.offset + v.byteSize - 1)),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("HTTP 503 (after 3 tries)"), std::string::npos) << m;
    EXPECT_EQ(read.error().kind, ErrorKind::Other);
    // The other nodes still read.
    auto root = remote->readNode(0);
    EXPECT_TRUE(root.ok()) << root.error().message();
}

TEST(HttpSource, DamagedChunksOnTheServerAreNeverTakenForPoints) {
    test::HttpServer server(kLazDir);
    auto local = openOrFail((kLazDir / kCopcName).string(), quick());
    ASSERT_TRUE(local);
    const std::uint32_t victim = deepNode(*local);
    const StoreNode& v = local->nodes()[victim];
    test::HttpFaults f;
    f.corrupt = std::make_pair(v.offset + v.byteSize / 2, v.offset + v.byteSize / 2 + 7);
    server.setFaults(f);
    auto remote = openOrFail(server.url(kCopcName), quick());
    ASSERT_TRUE(remote);
    auto read = remote->readNode(victim);
    ASSERT_FALSE(read.ok()) << "decoded from damaged bytes";
    EXPECT_EQ(read.error().kind, ErrorKind::BadInput);
    EXPECT_NE(read.error().message().find("node " + std::to_string(victim)), std::string::npos);
}

TEST(HttpSource, MissingFileIsBadInputNamingTheUrl) {
    test::HttpServer server(kLazDir);
    auto s = openSource(server.url("nope.copc.laz"), quick());
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().kind, ErrorKind::BadInput);
    EXPECT_NE(s.error().message().find(server.url("nope.copc.laz")), std::string::npos);
    EXPECT_NE(s.error().message().find("HTTP 404"), std::string::npos) << s.error().message();
}

TEST(HttpSource, DiskCacheServesRepeatedRangesWithinItsBound) {
    const auto cache = test::scratchDir("http_cache");
    test::HttpServer server(kLazDir);
    SourceOptions o = quick();
    o.http.cacheDir = cache;
    {
        auto first = openOrFail(server.url(kCopcName), o);
        ASSERT_TRUE(first);
        for (std::uint32_t i = 0; i < first->nodes().size(); ++i)
            ASSERT_TRUE(first->readNode(i).ok());
    }
    const std::uint64_t served = server.bytesServed();
    const std::uint64_t hits = httpStats().cacheHits;
    auto second = openOrFail(server.url(kCopcName), o);
    ASSERT_TRUE(second);
    for (std::uint32_t i = 0; i < second->nodes().size(); ++i)
        ASSERT_TRUE(second->readNode(i).ok());
    // Only the probe of the size goes out again.
    EXPECT_LE(server.bytesServed() - served, 1u);
    EXPECT_GT(httpStats().cacheHits, hits);

    // A small bound: the least recently used ranges go, the total stays within it.
    const auto small = test::scratchDir("http_cache_small");
    o.http.cacheDir = small;
    o.http.cacheBytes = 8192;
    auto bounded = openOrFail(server.url(kCopcName), o);
    ASSERT_TRUE(bounded);
    for (std::uint32_t i = 0; i < bounded->nodes().size(); ++i)
        ASSERT_TRUE(bounded->readNode(i).ok());
    std::uint64_t total = 0;
    for (const auto& e : std::filesystem::directory_iterator(small)) total += e.file_size();
    EXPECT_LE(total, 8192u);
    EXPECT_GT(total, 0u);
}

}  // namespace
}  // namespace pcvr::cloud
