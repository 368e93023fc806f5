#include "cloud/store/Streamer.h"
#include "tests/cloud/test_StoreSupport.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

namespace pcvr::cloud {
namespace {

/** A store of 40 x 256 points with colour and intensity (nodes of 256 points) in a scratch
 *  folder. */
std::unique_ptr<Store> makeStore(const std::string& name, std::filesystem::path* file = nullptr) {
    PointChunk chunk;
    chunk.reset(kRgb | kIntensity);
    for (int i = 0; i < 40 * 256; ++i) {
        chunk.position.push_back({1e6 + (i % 101) * 0.37, 2e6 + (i / 101) * 0.41, (i % 13) * 0.1});
        chunk.rgb.push_back(glm::u16vec3(i % 256, (i / 256) % 256, 7));
        chunk.intensity.push_back(static_cast<std::uint16_t>(i));
    }
    const auto path = test::scratchDir(name) / "s.pcvrstore";
    BuildOptions options;
    options.nodePoints = 256;
    auto built = test::buildFromChunks({chunk}, path, options);
    EXPECT_TRUE(built.ok()) << built.error().message();
    if (file) *file = path;
    auto store = Store::open(path);
    EXPECT_TRUE(store.ok()) << store.error().message();
    return store ? std::move(store).value() : nullptr;
}

/** Decoded bytes of one full node of makeStore: offsets, RGBA8 and intensity. */
std::uint64_t nodeBytes(const Store& store) {
    auto p = store.readNode(0);
    EXPECT_TRUE(p.ok());
    return p->offsets.size() * 12 + p->rgba8.size() * 4 + p->rgba16.size() * 8 +
           p->intensity.size() * 2 + p->classification.size();
}

std::vector<NodeKey> keys(std::initializer_list<std::uint32_t> nodes) {
    std::vector<NodeKey> out;
    for (std::uint32_t n : nodes) out.push_back({0, n});
    return out;
}

bool resident(const Streamer& s, std::uint32_t node) {
    return s.find({0, node}) != nullptr;
}

StreamerSettings sync(std::uint64_t cacheBytes) {
    StreamerSettings s;
    s.synchronous = true;
    s.cacheBytes = cacheBytes;
    return s;
}

TEST(Streamer, SynchronousRequestLoadsBeforeReturning) {
    auto store = makeStore("streamer_sync");
    ASSERT_TRUE(store);
    ASSERT_GE(store->nodes().size(), 8u);
    Streamer streamer({store.get()}, sync(std::uint64_t{64} << 20));
    EXPECT_FALSE(resident(streamer, 3));
    const auto want = keys({0, 1, 2, 3, 7});
    streamer.request(want);
    for (const NodeKey& k : want) {
        auto p = streamer.find(k);
        ASSERT_TRUE(p) << "node " << k.node;
        auto direct = store->readNode(k.node);
        ASSERT_TRUE(direct.ok());
        EXPECT_EQ(p->origin, direct->origin);
        ASSERT_EQ(p->size(), direct->size());
        EXPECT_EQ(p->offsets, direct->offsets);
        EXPECT_EQ(p->rgba8, direct->rgba8);
        EXPECT_EQ(p->intensity, direct->intensity);
    }
    EXPECT_FALSE(resident(streamer, 4));
    const StreamerStats st = streamer.stats();
    EXPECT_EQ(st.loads, 5u);
    EXPECT_EQ(st.residentNodes, 5u);
    EXPECT_EQ(st.residentBytes, 5 * nodeBytes(*store));
    EXPECT_TRUE(streamer.takeErrors().empty());
    // Asking again reads nothing.
    streamer.request(want);
    EXPECT_EQ(streamer.stats().loads, 5u);
}

// A synchronous request reads the nodes it lacks on several threads and keeps them in its
// order: the cache, its order and the counters are those of reading them one by one.
TEST(Streamer, SynchronousReadsOnSeveralThreadsKeepTheRequestsOrder) {
    auto store = makeStore("streamer_sync_threads");
    ASSERT_TRUE(store);
    const std::uint64_t node = nodeBytes(*store);
    std::vector<std::vector<bool>> residentAfter;
    std::vector<StreamerStats> stats;
    for (const unsigned threads : {1u, 4u}) {
        StreamerSettings settings = sync(5 * node + node / 2);  // room for five nodes
        settings.syncThreads = threads;
        Streamer streamer({store.get()}, settings);
        streamer.request(keys({0, 1, 2, 3, 4, 5, 6, 7}));  // the last three find no room
        streamer.request(keys({8, 9, 0}));                 // evicts the two least important
        std::vector<bool> r;
        for (std::uint32_t n = 0; n < 10; ++n) r.push_back(resident(streamer, n));
        residentAfter.push_back(r);
        stats.push_back(streamer.stats());
        EXPECT_TRUE(streamer.takeErrors().empty());
    }
    EXPECT_EQ(residentAfter[0], residentAfter[1]);
    EXPECT_EQ(residentAfter[1],
              (std::vector<bool>{true, true, true, false, false, false, false, false, true, true}));
    EXPECT_EQ(stats[0].loads, stats[1].loads);
    EXPECT_EQ(stats[0].noRoom, stats[1].noRoom);
    EXPECT_EQ(stats[0].evictions, stats[1].evictions);
    EXPECT_EQ(stats[0].residentBytes, stats[1].residentBytes);
}

TEST(Streamer, ByteBoundHoldsAndLeastRecentGoesFirst) {
    auto store = makeStore("streamer_lru");
    ASSERT_TRUE(store);
    const std::uint64_t node = nodeBytes(*store);
    Streamer streamer({store.get()}, sync(3 * node + node / 2));  // room for three nodes
    for (std::uint32_t n : {0u, 1u, 2u}) streamer.request(keys({n}));
    EXPECT_EQ(streamer.stats().residentNodes, 3u);
    streamer.request(keys({0}));  // 0 is now the newest, 1 the oldest
    streamer.request(keys({3}));
    EXPECT_TRUE(resident(streamer, 0));
    EXPECT_FALSE(resident(streamer, 1));
    EXPECT_TRUE(resident(streamer, 2));
    EXPECT_TRUE(resident(streamer, 3));
    streamer.request(keys({4}));  // evicts 2
    EXPECT_FALSE(resident(streamer, 2));
    EXPECT_TRUE(resident(streamer, 0));

    // Within one request the less important nodes count as older.
    streamer.request(keys({5, 6, 7}));
    streamer.request(keys({8}));
    EXPECT_TRUE(resident(streamer, 5));
    EXPECT_TRUE(resident(streamer, 6));
    EXPECT_FALSE(resident(streamer, 7));
    EXPECT_TRUE(resident(streamer, 8));

    const StreamerStats st = streamer.stats();
    EXPECT_LE(st.residentBytes, 3 * node + node / 2);
    EXPECT_EQ(st.residentNodes, 3u);
    EXPECT_EQ(st.loads, 9u);
    EXPECT_EQ(st.evictions, 6u);
    EXPECT_EQ(st.noRoom, 0u);
}

TEST(Streamer, PinnedNodesAreNeverEvicted) {
    auto store = makeStore("streamer_pinned");
    ASSERT_TRUE(store);
    const std::uint64_t node = nodeBytes(*store);
    Streamer streamer({store.get()}, sync(2 * node));
    streamer.request(keys({0, 1, 2}));  // the third does not fit beside the first two
    EXPECT_TRUE(resident(streamer, 0));
    EXPECT_TRUE(resident(streamer, 1));
    EXPECT_FALSE(resident(streamer, 2));
    StreamerStats st = streamer.stats();
    EXPECT_EQ(st.noRoom, 1u);
    EXPECT_EQ(st.evictions, 0u);
    EXPECT_LE(st.residentBytes, 2 * node);
    // Once 1 is no longer wanted, it makes room for 2.
    streamer.request(keys({0, 2}));
    EXPECT_TRUE(resident(streamer, 0));
    EXPECT_FALSE(resident(streamer, 1));
    EXPECT_TRUE(resident(streamer, 2));
    // A cache smaller than one node keeps nothing.
    Streamer tiny({store.get()}, sync(node - 1));
    tiny.request(keys({0}));
    EXPECT_FALSE(resident(tiny, 0));
    EXPECT_EQ(tiny.stats().residentBytes, 0u);
}

TEST(Streamer, AsynchronousNodesBecomeResident) {
    auto store = makeStore("streamer_async");
    ASSERT_TRUE(store);
    StreamerSettings settings;
    settings.ioThreads = 2;
    Streamer streamer({store.get()}, settings);
    std::vector<NodeKey> all;
    for (std::uint32_t i = 0; i < store->nodes().size(); ++i) all.push_back({0, i});
    streamer.request(all);
    // Eventually, without waitIdle: poll for up to 20 s.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (streamer.stats().residentNodes < all.size() &&
           std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    for (const NodeKey& k : all) EXPECT_TRUE(streamer.find(k)) << "node " << k.node;
    EXPECT_EQ(streamer.stats().loads, all.size());

    // A new request replaces the queue; waitIdle returns once it has been served.
    Streamer second({store.get()}, settings);
    second.request(all);
    second.request(keys({5, 9}));
    second.waitIdle();
    EXPECT_TRUE(second.find({0, 5}));
    EXPECT_TRUE(second.find({0, 9}));
    EXPECT_TRUE(second.takeErrors().empty());
}

TEST(Streamer, DestroyedWithWorkQueued) {
    auto store = makeStore("streamer_destroy");
    ASSERT_TRUE(store);
    std::vector<NodeKey> all;
    for (std::uint32_t i = 0; i < store->nodes().size(); ++i) all.push_back({0, i});
    for (int round = 0; round < 20; ++round) {
        StreamerSettings settings;
        settings.ioThreads = 2;
        Streamer streamer({store.get()}, settings);
        streamer.request(all);
        EXPECT_TRUE(streamer.takeErrors().empty());
    }
}

TEST(Streamer, DamagedNodeIsReportedOnceAndOthersLoad) {
    std::filesystem::path file;
    auto original = makeStore("streamer_damaged", &file);
    ASSERT_TRUE(original);
    const StoreNode damagedNode = original->nodes()[3];
    original.reset();
    {
        // Flip one payload byte of node 3; the header and table stay valid.
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        f.seekg(static_cast<std::streamoff>(damagedNode.offset + 5));
        char c = 0;
        f.read(&c, 1);
        c = static_cast<char>(c ^ 0x5a);
        f.seekp(static_cast<std::streamoff>(damagedNode.offset + 5));
        f.write(&c, 1);
    }
    auto store = Store::open(file);
    ASSERT_TRUE(store.ok()) << store.error().message();

    for (const bool synchronous : {true, false}) {
        StreamerSettings settings;
        settings.synchronous = synchronous;
        Streamer streamer({store->get()}, settings);
        streamer.request(keys({2, 3, 4}));
        streamer.waitIdle();
        EXPECT_TRUE(resident(streamer, 2));
        EXPECT_FALSE(resident(streamer, 3));
        EXPECT_TRUE(resident(streamer, 4));
        std::vector<Error> errors = streamer.takeErrors();
        ASSERT_EQ(errors.size(), 1u);
        EXPECT_EQ(errors[0].kind, ErrorKind::BadInput);
        EXPECT_NE(errors[0].message().find("node 3"), std::string::npos) << errors[0].message();
        // Not retried: asking again reports nothing new.
        streamer.request(keys({3}));
        streamer.waitIdle();
        EXPECT_TRUE(streamer.takeErrors().empty());
        EXPECT_EQ(streamer.stats().failures, 1u);
    }
}

/** A store whose reads of some nodes fail as a URL's range that did not come (ErrorKind::Other)
 *  a given number of times, then succeed; it counts every read of a node. */
class FlakySource final : public LodSource {
  public:
    FlakySource(const Store& store, std::map<std::uint32_t, int> failures)
        : mStore(store), mFailures(std::move(failures)) {}
    const std::string& name() const override { return mStore.name(); }
    const char* kind() const override { return "pcvr-store"; }
    const StoreHeader& header() const override { return mStore.header(); }
    std::span<const StoreNode> nodes() const override { return mStore.nodes(); }
    Result<NodePoints> readNode(std::uint32_t index) const override {
        std::lock_guard lock(mMutex);
        ++mReads[index];
        if (auto it = mFailures.find(index); it != mFailures.end() && it->second > 0) {
            --it->second;
            return Error{ErrorKind::Other, "http://host/s.pcvr", "bytes 1-2", "HTTP 503"};
        }
        return mStore.readNode(index);
    }
    int reads(std::uint32_t index) const {
        std::lock_guard lock(mMutex);
        return mReads[index];
    }

  private:
    const Store& mStore;
    mutable std::mutex mMutex;
    mutable std::map<std::uint32_t, int> mFailures;
    mutable std::map<std::uint32_t, int> mReads;
};

TEST(Streamer, AReadThatFailedIsTriedAgainLaterWithBackoffThenGivenUp) {
    auto store = makeStore("streamer_later");
    ASSERT_TRUE(store);
    // Node 2 fails twice, then comes; node 3 never comes.
    FlakySource flaky(*store, {{2, 2}, {3, 1000}});
    StreamerSettings settings = sync(std::uint64_t{64} << 20);
    settings.laterTries = 3;
    settings.retryAfterRequests = 2;
    Streamer streamer({&flaky}, settings);
    // Request r reads a failed node again from request retryAt = (request of the failure) + 2,
    // + 4, + 8: node 2 fails at 1 and 3, comes at 7; node 3 fails at 1, 3, 7, 15, then is
    // given up.
    std::vector<int> reads2, reads3;
    for (int r = 1; r <= 20; ++r) {
        streamer.request(keys({2, 3}));
        reads2.push_back(flaky.reads(2));
        reads3.push_back(flaky.reads(3));
        if (r < 7) EXPECT_FALSE(resident(streamer, 2)) << "request " << r;
        if (r >= 7) EXPECT_TRUE(resident(streamer, 2)) << "request " << r;
        EXPECT_FALSE(resident(streamer, 3));
    }
    EXPECT_EQ(reads2,
              (std::vector<int>{1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3}));
    EXPECT_EQ(reads3,
              (std::vector<int>{1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 3, 3, 3, 3, 4, 4, 4, 4, 4, 4}));
    const std::vector<Error> errors = streamer.takeErrors();
    // Each node's first failure, and node 3 given up.
    ASSERT_EQ(errors.size(), 3u);
    EXPECT_EQ(errors[0].message(), "http://host/s.pcvr: bytes 1-2: HTTP 503");
    EXPECT_EQ(errors[1].message(), "http://host/s.pcvr: bytes 1-2: HTTP 503");
    EXPECT_EQ(errors[2].message(),
              "http://host/s.pcvr: bytes 1-2: HTTP 503 (given up after 4 reads)");
    const StreamerStats stats = streamer.stats();
    EXPECT_EQ(stats.failures, 2u);
    EXPECT_EQ(stats.laterReads, 2u + 3u);
    EXPECT_EQ(stats.givenUp, 1u);
}

TEST(Streamer, UnknownNodesAreErrorsNotCrashes) {
    auto store = makeStore("streamer_unknown");
    ASSERT_TRUE(store);
    Streamer streamer({store.get()}, sync(std::uint64_t{64} << 20));
    const std::vector<NodeKey> bad{{0, 100000}, {7, 0}, {0, 1}};
    streamer.request(bad);
    EXPECT_TRUE(resident(streamer, 1));
    EXPECT_EQ(streamer.takeErrors().size(), 2u);
}

}  // namespace
}  // namespace pcvr::cloud
