#include "render/StoreClouds.h"

#include "core/Log.h"

#include <algorithm>
#include <chrono>
#include <string>

namespace pcvr::render {
namespace {

/** Decoded RAM bytes per store point at most: float offsets, RGBA16, intensity, class. */
constexpr std::uint64_t kDecodedBytesPerPoint = 12 + 8 + 2 + 1;

}  // namespace

Result<std::unique_ptr<StoreClouds>> StoreClouds::create(
    std::vector<std::unique_ptr<cloud::Store>> stores, const StoreCloudsSettings& settings) {
    assert(!stores.empty());
    std::unique_ptr<StoreClouds> s(new StoreClouds());
    s->mSettings = settings;
    s->mStores = std::move(stores);
    std::uint32_t minK = ~0u, maxK = 1;
    std::vector<const cloud::Store*> raw;
    for (const auto& store : s->mStores) {
        raw.push_back(store.get());
        s->mTables.push_back(store->nodes());
        minK = std::min(minK, std::max(1u, store->header().nodePoints));
        maxK = std::max(maxK, store->header().nodePoints);
        // The root samples the whole cloud: it fixes the intensity scale for every node.
        auto root = store->readNode(0);
        if (!root) return root.error();
        s->mColoring.push_back(coloringFor(store->header(), *root));
    }
    const std::uint64_t budget = settings.budgetPoints;
    cloud::SelectorSettings select;
    select.pointBudget = budget;
    s->mSelector.setSettings(select);

    // A frame takes at most budget / K nodes plus one partial leaf per store; twice that keeps
    // the last frames' nodes on the GPU while the view moves.
    std::uint64_t chunks = settings.poolChunks;
    if (chunks == 0) {
        const std::uint64_t frameNodes = budget / minK + s->mStores.size();
        chunks = 2 * frameNodes + 16;
        if (chunks * maxK > kMaxPoolPoints) {
            chunks = std::max<std::uint64_t>(1, kMaxPoolPoints / maxK);
            logWarn("stores of " + std::to_string(minK) + " to " + std::to_string(maxK) +
                    " points per node: the GPU pool holds " + std::to_string(chunks) +
                    " nodes, fewer than a frame may select");
        }
    }
    auto pool = ChunkPool::create(maxK, static_cast<std::uint32_t>(chunks));
    if (!pool) return pool.error();
    s->mPool = std::move(pool).value();

    cloud::StreamerSettings stream;
    stream.synchronous = settings.synchronous;
    stream.cacheBytes = std::max<std::uint64_t>(
        std::uint64_t{64} << 20, 3 * (budget + s->mStores.size() * maxK) * kDecodedBytesPerPoint);
    s->mStreamer = std::make_unique<cloud::Streamer>(std::move(raw), stream);
    return s;
}

StoreClouds::~StoreClouds() = default;

Status StoreClouds::prepare(std::span<const View> views) {
    using Clock = std::chrono::steady_clock;
    const auto ms = [](Clock::time_point a, Clock::time_point b) {
        return std::chrono::duration<double, std::milli>(b - a).count();
    };
    const auto t0 = Clock::now();
    mSelector.select(mTables, views, mSelection);
    mKeys.clear();
    for (const cloud::SelectedNode& n : mSelection.nodes) mKeys.push_back(n.key());
    const auto t1 = Clock::now();
    mStreamer->request(mKeys);
    const auto t2 = Clock::now();
    mDraw.clear();
    if (std::vector<Error> errors = mStreamer->takeErrors(); !errors.empty()) {
        mTimes = StoreFrameTimes{ms(t0, t1), ms(t1, t2), 0.0, 0};
        return errors.front();
    }

    // One pool lookup per node: pin every resident one first, so that no upload of this frame
    // evicts one of them. Live sessions then upload the most important missing nodes, a few per
    // frame, so that one frame never stalls on a burst of uploads; replays upload all of them.
    mPool->beginFrame();
    mChunks.resize(mKeys.size());
    for (std::size_t i = 0; i < mKeys.size(); ++i) mChunks[i] = mPool->use(mKeys[i]);
    std::uint32_t uploads = 0;
    for (std::size_t i = 0; i < mKeys.size(); ++i) {
        if (mChunks[i]) continue;
        if (!mSettings.synchronous && uploads >= mSettings.uploadsPerFrame) break;
        const std::shared_ptr<const cloud::NodePoints> points = mStreamer->find(mKeys[i]);
        if (!points) continue;
        mChunks[i] = mPool->upload(mKeys[i], *points, mColoring[mKeys[i].store]);
        if (mChunks[i]) ++uploads;
    }
    mTimes = StoreFrameTimes{ms(t0, t1), ms(t1, t2), ms(t2, Clock::now()), uploads};
    for (const std::uint32_t i : mSelection.frontToBack)
        if (mChunks[i]) mDraw.push_back(mPool->drawNode(*mChunks[i]));
    return Ok{};
}

Result<FrameTimes> StoreClouds::render(StereoRenderer& renderer, std::span<const View> views) {
    PCVR_TRY(prepare(views));
    return renderer.render(views, *mPool, mDraw);
}

}  // namespace pcvr::render
