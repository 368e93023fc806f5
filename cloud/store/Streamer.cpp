#include "cloud/store/Streamer.h"

#include "cloud/store/Spacing.h"

#include <algorithm>
#include <atomic>
#include <optional>
#include <string>

namespace pcvr::cloud {
namespace {

std::uint64_t bytesOf(const NodePoints& p) {
    return p.offsets.size() * sizeof(glm::vec3) + p.rgba8.size() * sizeof(glm::u8vec4) +
           p.rgba16.size() * sizeof(glm::u16vec4) + p.intensity.size() * sizeof(std::uint16_t) +
           p.classification.size() * sizeof(std::uint8_t);
}

}  // namespace

Streamer::Streamer(std::vector<const LodSource*> sources, const StreamerSettings& settings)
    : mStores(std::move(sources)), mSettings(settings), mClosingSpacing(settings.closingSpacing) {
    if (mSettings.synchronous) return;
    const unsigned threads = std::max(1u, mSettings.ioThreads);
    for (unsigned i = 0; i < threads; ++i) mThreads.emplace_back([this] { ioLoop(); });
}

Streamer::~Streamer() {
    {
        std::lock_guard lock(mMutex);
        mStop = true;
    }
    mWork.notify_all();
    for (std::thread& t : mThreads) t.join();
}

void Streamer::request(std::span<const NodeKey> nodes) {
    std::vector<NodeKey> missing;
    {
        std::lock_guard lock(mMutex);
        ++mRequests;
        mWanted.clear();
        for (const NodeKey& key : nodes) mWanted.insert(key);
        // Touch from the least important to the most, so the first node ends up newest and,
        // among this request's nodes, the last is evicted first once they are unpinned.
        mLastWanted.reset();
        for (auto it = nodes.rbegin(); it != nodes.rend(); ++it) {
            auto entry = mEntries.find(*it);
            if (entry == mEntries.end()) continue;
            mLru.splice(mLru.begin(), mLru, entry->second.lru);
            if (!mLastWanted) mLastWanted = entry->second.lru;
        }
        std::unordered_set<NodeKey> queued;
        for (const NodeKey& k : nodes) {
            if (mEntries.count(k) || failedLocked(k) || mInFlight.count(k)) continue;
            if (!queued.insert(k).second) continue;
            missing.push_back(k);
        }
        if (!mSettings.synchronous) {
            mQueue = std::move(missing);
            mNext = 0;
        }
    }
    if (!mSettings.synchronous) {
        mWork.notify_all();
        mIdle.notify_all();
        return;
    }
    // A frame's missing nodes are read at once, on several threads (a COPC node is a LAZ chunk
    // to decode: 228 nodes of 2 M points took 1.8 s on one core), then kept in order.
    const unsigned cores = mSettings.syncThreads
                               ? mSettings.syncThreads
                               : std::max(1u, std::thread::hardware_concurrency());
    const std::size_t threads = std::min<std::size_t>(cores, missing.size());
    if (threads <= 1) {
        for (const NodeKey& key : missing) load(key);
        return;
    }
    std::vector<std::optional<Result<NodePoints>>> results(missing.size());
    std::atomic<std::size_t> next{0};
    const auto work = [&] {
        for (std::size_t i = next++; i < missing.size(); i = next++) results[i] = read(missing[i]);
    };
    std::vector<std::thread> helpers;
    for (std::size_t t = 1; t < threads; ++t) helpers.emplace_back(work);
    work();
    for (std::thread& t : helpers) t.join();
    for (std::size_t i = 0; i < missing.size(); ++i) keep(missing[i], std::move(*results[i]));
}

void Streamer::load(NodeKey key) {
    keep(key, read(key));
}

Result<NodePoints> Streamer::read(NodeKey key) const {
    if (key.store >= mStores.size() || key.node >= mStores[key.store]->nodes().size())
        return Error{ErrorKind::Other, "streamer", "store " + std::to_string(key.store),
                     "node " + std::to_string(key.node) + " does not exist"};
    Result<NodePoints> points = mStores[key.store]->readNode(key.node);
    if (points && mClosingSpacing)
        points->closingSpacingM =
            nodeClosingSpacingM(*mStores[key.store], key.node, points->offsets);
    return points;
}

void Streamer::keep(NodeKey key, Result<NodePoints> points) {
    if (!points) {
        std::lock_guard lock(mMutex);
        Failure& f = mFailed[key];
        if (f.final) return;
        ++f.reads;
        if (f.reads == 1) {
            mErrors.push_back(points.error());
            ++mStats.failures;
        } else {
            ++mStats.laterReads;
        }
        if (points.error().kind == ErrorKind::BadInput || f.reads > mSettings.laterTries) {
            f.final = true;
            if (f.reads > 1) {
                Error e = points.error();
                e.what += " (given up after " + std::to_string(f.reads) + " reads)";
                mErrors.push_back(std::move(e));
                ++mStats.givenUp;
            }
        } else {
            // The first later read retryAfterRequests requests on, then twice as far each time.
            f.retryAt = mRequests + (mSettings.retryAfterRequests << std::min(f.reads - 1, 20u));
        }
        return;
    }
    std::lock_guard lock(mMutex);
    ++mStats.loads;
    if (mFailed.erase(key)) ++mStats.laterReads;
    insertLocked(key, std::make_shared<const NodePoints>(std::move(points).value()));
}

bool Streamer::failedLocked(NodeKey key) const {
    const auto it = mFailed.find(key);
    return it != mFailed.end() && (it->second.final || mRequests < it->second.retryAt);
}

void Streamer::insertLocked(NodeKey k, std::shared_ptr<const NodePoints> points) {
    if (mEntries.count(k)) return;
    const std::uint64_t bytes = bytesOf(*points);
    if (!makeRoomLocked(bytes)) {
        ++mStats.noRoom;
        return;
    }
    // Loads follow priority order, so a wanted node goes right behind the wanted nodes already
    // resident: the wanted block stays most important first. A node that a newer request dropped
    // while it was being read is kept as the oldest, first to go.
    std::list<NodeKey>::iterator it;
    if (!mWanted.count(k)) {
        it = mLru.insert(mLru.end(), k);
    } else {
        it = mLru.insert(mLastWanted ? std::next(*mLastWanted) : mLru.begin(), k);
        mLastWanted = it;
    }
    mEntries.emplace(k, Entry{std::move(points), bytes, it});
    mStats.residentBytes += bytes;
    mStats.residentNodes = mEntries.size();
}

bool Streamer::makeRoomLocked(std::uint64_t bytes) {
    if (bytes > mSettings.cacheBytes) return false;
    while (mStats.residentBytes + bytes > mSettings.cacheBytes) {
        // The oldest unpinned node; pinned ones gather at the front, so the walk is short.
        auto victim = mLru.end();
        for (auto it = mLru.rbegin(); it != mLru.rend(); ++it)
            if (!mWanted.count(*it)) {
                victim = std::prev(it.base());
                break;
            }
        if (victim == mLru.end()) return false;
        auto entry = mEntries.find(*victim);
        mStats.residentBytes -= entry->second.bytes;
        mEntries.erase(entry);
        mLru.erase(victim);
        ++mStats.evictions;
    }
    mStats.residentNodes = mEntries.size();
    return true;
}

void Streamer::ioLoop() {
    std::unique_lock lock(mMutex);
    for (;;) {
        mWork.wait(lock, [&] { return mStop || mNext < mQueue.size(); });
        if (mStop) return;
        const NodeKey k = mQueue[mNext++];
        if (mEntries.count(k) || failedLocked(k) || mInFlight.count(k)) {
            mIdle.notify_all();  // the queue may just have run dry
            continue;
        }
        mInFlight.insert(k);
        lock.unlock();
        load(k);
        lock.lock();
        mInFlight.erase(k);
        mIdle.notify_all();
    }
}

std::shared_ptr<const NodePoints> Streamer::find(NodeKey key) const {
    std::lock_guard lock(mMutex);
    auto it = mEntries.find(key);
    return it == mEntries.end() ? nullptr : it->second.points;
}

void Streamer::waitIdle() {
    std::unique_lock lock(mMutex);
    mIdle.wait(lock,
               [&] { return mThreads.empty() || (mNext >= mQueue.size() && mInFlight.empty()); });
}

std::vector<Error> Streamer::takeErrors() {
    std::lock_guard lock(mMutex);
    return std::exchange(mErrors, {});
}

StreamerStats Streamer::stats() const {
    std::lock_guard lock(mMutex);
    return mStats;
}

}  // namespace pcvr::cloud
