#pragma once
// Makes selected nodes of LOD sources resident in RAM: a byte-bounded LRU cache filled by IO
// threads in priority order, or synchronously for deterministic replays.

#include "cloud/store/LodSource.h"
#include "cloud/store/Store.h"
#include "core/Result.h"

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace pcvr::cloud {

/** How a streamer caches and loads. */
struct StreamerSettings {
    /** Bound on the decoded points held in RAM (NodePoints vectors), bytes. */
    std::uint64_t cacheBytes = std::uint64_t{512} << 20;
    /** IO threads in asynchronous mode (at least 1); none are started in synchronous mode. */
    unsigned ioThreads = 2;
    /** Synchronous mode: the nodes one request() lacks are read (decoded, checked, measured)
     *  on up to this many threads at once, the caller's among them (0: one per core), and
     *  kept in the request's order, so the cache is the same as when read one by one. */
    unsigned syncThreads = 0;
    /** true: request() returns only when every node it names is resident or has failed. */
    bool synchronous = false;
    /** true: each node loaded gets NodePoints::closingSpacingM (about a millisecond a node, on
     *  the IO threads; adaptive point sizes need it). */
    bool closingSpacing = false;
    /** A node whose read failed without damaged bytes (a URL's range that did not come after
     *  its own retries) is read again up to this many times: the first retryAfterRequests
     *  requests after the failure, twice as many after each next; then it is given up.
     *  Counted in requests (frames), not seconds, so that replays stay deterministic. Damaged
     *  bytes (BadInput) are never read again. */
    unsigned laterTries = 3;
    std::uint64_t retryAfterRequests = 90;  ///< a second of frames at 90 Hz
};

/** Counters since the streamer was made, and the cache's state now. */
struct StreamerStats {
    std::uint64_t residentNodes = 0;
    std::uint64_t residentBytes = 0;  ///< <= StreamerSettings::cacheBytes at all times
    std::uint64_t loads = 0;          ///< nodes read and decoded
    std::uint64_t evictions = 0;      ///< nodes dropped to make room
    std::uint64_t failures = 0;       ///< nodes whose read failed (each node at most once)
    std::uint64_t laterReads = 0;     ///< reads of failed nodes tried again
    std::uint64_t givenUp = 0;        ///< failed nodes given up after their later tries
    /** Loaded nodes left out because the pinned nodes alone filled the cache. */
    std::uint64_t noRoom = 0;
};

/** A RAM cache of node points over one or more open LOD sources (stores, COPC, EPT).
 *
 *  request() names the nodes a frame wants, most important first (a Selection in rank order);
 *  those nodes are pinned, never evicted, until a later request() leaves them out. Room for a new
 *  node is made by evicting the least recently requested unpinned nodes; among the nodes of one
 *  request the later (less important) ones count as older. A node that does not fit beside the
 *  pinned ones is not kept (StreamerStats::noRoom), so the byte bound always holds.
 *
 *  A node whose read fails (a damaged payload, an unknown key, a remote read that failed after
 *  its retries) is reported through takeErrors(); damaged bytes are never read again, other
 *  failures are tried again later (StreamerSettings::laterTries, with a backoff in requests)
 *  and, when those fail too, reported once more with "(given up after N reads)"; the others
 *  load as usual.
 *
 *  All member functions are thread-safe. The sources must outlive the streamer. */
class Streamer {
  public:
    Streamer(std::vector<const LodSource*> sources, const StreamerSettings& settings);
    /** Stops the IO threads; a read in progress is finished and dropped. */
    ~Streamer();
    Streamer(const Streamer&) = delete;
    Streamer& operator=(const Streamer&) = delete;

    /** Replaces the wanted nodes with these, in priority order. Synchronous mode: loads every
     *  missing one, in that order, before returning. Asynchronous mode: queues them for the IO
     *  threads (replacing what the previous request had queued and not started) and returns. */
    void request(std::span<const NodeKey> nodes);

    /** The node's points if resident, else null. The points stay valid for as long as the
     *  caller holds them, evicted or not. */
    std::shared_ptr<const NodePoints> find(NodeKey key) const;

    /** Waits until no load is queued or in progress (returns at once in synchronous mode). */
    void waitIdle();

    /** Errors of failed loads since the last call, oldest first. */
    std::vector<Error> takeErrors();

    StreamerStats stats() const;
    const StreamerSettings& settings() const { return mSettings; }
    /** StreamerSettings::closingSpacing for the nodes loaded from now on (any thread). */
    void setClosingSpacing(bool measure) { mClosingSpacing = measure; }
    std::span<const LodSource* const> sources() const { return mStores; }

  private:
    struct Entry {
        std::shared_ptr<const NodePoints> points;
        std::uint64_t bytes = 0;
        std::list<NodeKey>::iterator lru;  ///< position in mLru
    };

    /** Reads one node (without the lock) and inserts it (with it). */
    void load(NodeKey key);
    /** Reads one node and, where asked, measures its closing spacing; no lock, no state. */
    Result<NodePoints> read(NodeKey key) const;
    /** Records a read's outcome: inserts the points, or counts the failure; takes mMutex. */
    void keep(NodeKey key, Result<NodePoints> points);
    /** Keeps a loaded node when room can be made; needs mMutex held. */
    void insertLocked(NodeKey key, std::shared_ptr<const NodePoints> points);
    /** Evicts unpinned nodes, oldest first, until bytes more fit; false when they cannot. */
    bool makeRoomLocked(std::uint64_t bytes);
    void ioLoop();

    std::vector<const LodSource*> mStores;
    StreamerSettings mSettings;
    std::atomic<bool> mClosingSpacing{false};

    mutable std::mutex mMutex;
    std::condition_variable mWork;  ///< queue refilled or stopping
    std::condition_variable mIdle;  ///< a load finished
    std::unordered_map<NodeKey, Entry> mEntries;
    std::list<NodeKey> mLru;  ///< most recently requested first
    /** The last of the wanted nodes at the front of mLru; none when none is resident. */
    std::optional<std::list<NodeKey>::iterator> mLastWanted;
    std::unordered_set<NodeKey> mWanted;
    std::unordered_set<NodeKey> mInFlight;
    /** A node whose read failed: how often, and from which request on it may be read again
     *  (never once final). */
    struct Failure {
        unsigned reads = 0;
        std::uint64_t retryAt = 0;
        bool final = false;
    };
    /** Whether the node failed and may not be read yet; needs mMutex held. */
    bool failedLocked(NodeKey key) const;
    std::unordered_map<NodeKey, Failure> mFailed;
    std::uint64_t mRequests = 0;  ///< request() calls so far
    std::vector<NodeKey> mQueue;  ///< missing nodes of the latest request, priority order
    std::size_t mNext = 0;        ///< next entry of mQueue an IO thread takes
    std::vector<Error> mErrors;
    StreamerStats mStats;
    bool mStop = false;
    std::vector<std::thread> mThreads;
};

}  // namespace pcvr::cloud
