#include "render/StoreClouds.h"

#include "core/Log.h"
#include "core/RayBox.h"
#include "render/Layers.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>

namespace pcvr::render {
namespace {

/** Decoded RAM bytes per store point at most: float offsets, RGBA16, intensity, class. */
constexpr std::uint64_t kDecodedBytesPerPoint = 12 + 8 + 2 + 1;
// A pool vertex: float offsets and RGBA8 (ChunkPool).
constexpr std::uint64_t kPoolBytesPerPoint = 16;

/** The spacing of the points drawn in node d's box when d and all its ancestors are drawn: the
 *  source's own where it defines one (an octree level's), else each ancestor adds its points
 *  spread over its own box, so d's box holds d's points plus that share of every ancestor's. */
double drawnSpacingM(const cloud::LodSource& source, std::uint32_t d) {
    if (const double own = source.nodeSpacingM(d); own > 0.0) return own;
    const std::span<const cloud::StoreNode> table = source.nodes();
    const double area = coveredArea(table[d].bounds);
    double points = 0.0;
    for (std::int32_t a = static_cast<std::int32_t>(d); a >= 0; a = table[a].parent) {
        const double own = coveredArea(table[a].bounds);
        if (own > 0.0) points += table[a].points * std::min(1.0, area / own);
    }
    return pointSpacingM(table[d].bounds, points);
}

}  // namespace

Result<std::unique_ptr<StoreClouds>> StoreClouds::create(
    std::vector<std::unique_ptr<cloud::LodSource>> sources, const StoreCloudsSettings& settings) {
    assert(!sources.empty());
    std::unique_ptr<StoreClouds> s(new StoreClouds());
    s->mSettings = settings;
    s->mStores = std::move(sources);
    std::uint32_t minK = ~0u, maxK = 1;
    std::uint64_t totalPoints = 0, nodesWithPoints = 0;
    std::vector<const cloud::LodSource*> raw;
    for (const auto& store : s->mStores) {
        raw.push_back(store.get());
        totalPoints += store->header().points;
        s->mTables.push_back(store->nodes());
        // The nodes of a source's own tree (COPC, EPT) vary in size: where nodes hold on average
        // much less than the largest, a frame takes about as many nodes as the budget holds
        // nodes of their mean size, each in a chunk of the largest. An octree's splits and
        // empty ancestors hold no points and take no chunk, so they do not count (with them a
        // 10 M point COPC's pool was 848 MiB, which llvmpipe zeroes before the first frame).
        const std::uint64_t k = std::max(1u, store->header().nodePoints);
        const auto withPoints = static_cast<std::uint64_t>(
            std::count_if(store->nodes().begin(), store->nodes().end(),
                          [](const cloud::StoreNode& n) { return n.points > 0; }));
        nodesWithPoints += withPoints;
        const std::uint64_t mean = std::max<std::uint64_t>(
            1, store->header().points / std::max<std::uint64_t>(1, withPoints));
        minK = std::min<std::uint32_t>(minK, static_cast<std::uint32_t>(2 * mean < k ? mean : k));
        maxK = std::max(maxK, store->header().nodePoints);
        // The root samples the whole cloud: it fixes the intensity scale for every node.
        auto root = store->readNode(0);
        if (!root) return root.error();
        NodeColoring coloring = coloringFor(store->header(), *root, settings.color);
        const std::size_t index = s->mColoring.size();
        coloring.layers =
            nodeLayersFor(store->header(), *root, coloring, settings.layers,
                          index < settings.sceneClouds.size() ? settings.sceneClouds[index] : -1);
        s->mColoring.push_back(std::move(coloring));
        if (settings.adaptiveSpacing) {
            s->mSelectedIndex.emplace_back(store->nodes().size(), std::int32_t{-1});
            s->mClosing.emplace_back(store->nodes().size(), -1.0f);
        }
    }
    const std::uint64_t budget = std::max(settings.maxBudgetPoints, settings.budgetPoints);
    s->mSettings.maxBudgetPoints = budget;
    s->setBudget(settings.budgetPoints);
    s->setLayers(settings.layers);

    // A frame takes at most budget / K nodes plus one partial leaf per store; twice that keeps
    // the last frames' nodes on the GPU while the view moves. No pool need hold more nodes than
    // the stores have with points (a budget above their size: a reference rendering).
    std::uint64_t chunks = settings.poolChunks;
    std::uint64_t first = chunks;
    if (chunks == 0) {
        const std::uint64_t frameNodes = budget / minK + s->mStores.size();
        chunks = std::min(2 * frameNodes + 16, nodesWithPoints + 16);
        if (chunks * maxK > kMaxPoolPoints) {
            chunks = std::max<std::uint64_t>(1, kMaxPoolPoints / maxK);
            logWarn("stores of " + std::to_string(minK) + " to " + std::to_string(maxK) +
                    " points per node: the GPU pool holds " + std::to_string(chunks) +
                    " nodes, fewer than a frame may select");
        }
        // Where nodes vary in size (minK < maxK) the pool starts at what a frame of the largest
        // nodes takes, twice over, and grows (prepare) to what frames select, up to chunks: a
        // 10 M point COPC's frames of 2 M points take 142 of its nodes, not the 448 of their
        // mean size, and the pool is allocated (and zeroed, on llvmpipe) before the first frame.
        first = std::min(chunks, 2 * (budget / maxK + s->mStores.size()) + 16);
    }
    auto pool = ChunkPool::create(maxK, static_cast<std::uint32_t>(first));
    if (!pool) return pool.error();
    s->mPool = std::move(pool).value();
    s->mPoolMaxChunks = static_cast<std::uint32_t>(chunks);

    cloud::StreamerSettings stream;
    stream.synchronous = settings.synchronous;
    stream.closingSpacing = settings.adaptiveSpacing;
    stream.cacheBytes = std::max<std::uint64_t>(
        std::uint64_t{64} << 20,
        3 * (std::min(budget, totalPoints) + s->mStores.size() * maxK) * kDecodedBytesPerPoint);
    // The two bounds on what streaming holds, stated once: a long session stays inside them.
    logInfo("stores: RAM cache bound " + std::to_string(stream.cacheBytes >> 20) +
            " MiB of decoded points; GPU pool " + std::to_string(first) + " chunks of " +
            std::to_string(maxK) + " points, " +
            std::to_string((first * maxK * kPoolBytesPerPoint) >> 20) + " MiB, bound " +
            std::to_string(chunks) + " chunks, " +
            std::to_string((chunks * maxK * kPoolBytesPerPoint) >> 20) + " MiB");
    s->mStreamer = std::make_unique<cloud::Streamer>(std::move(raw), stream);
    s->mStreamer->setClosingSpacing(settings.adaptiveSpacing);
    return s;
}

StoreClouds::~StoreClouds() = default;

void StoreClouds::setBudget(std::uint64_t points) {
    mBudget =
        std::clamp<std::uint64_t>(points, 1, std::max<std::uint64_t>(1, mSettings.maxBudgetPoints));
    cloud::SelectorSettings select;
    select.pointBudget = mBudget;
    select.pointsPerPixel = mSettings.pointsPerPixel;
    mSelector.setSettings(select);
}

void StoreClouds::setLayers(const std::vector<LayerSettings>& layers) {
    mSettings.layers = layers;
    mHidden.assign(mStores.size(), {});
    bool any = false;
    for (std::size_t s = 0; s < mStores.size(); ++s) {
        const cloud::StoreHeader& h = mStores[s]->header();
        if (h.layers.empty()) continue;
        const int sceneCloud = s < mSettings.sceneClouds.size() ? mSettings.sceneClouds[s] : -1;
        const std::vector<bool> off = hiddenStoreLayers(layers, sceneCloud, h.layers);
        if (std::find(off.begin(), off.end(), true) == off.end()) continue;
        const std::vector<std::uint8_t> of = cloud::storeNodeLayers(h, mTables[s]);
        mHidden[s].resize(of.size());
        for (std::size_t i = 0; i < of.size(); ++i)
            mHidden[s][i] = of[i] != cloud::kNoStoreLayer && off[of[i]];
        any = true;
    }
    if (!any) mHidden.clear();
    mSelector.setHidden(mHidden);
    mReleaseHidden = any;
}

void StoreClouds::setAdaptiveSpacing(bool adaptive) {
    mSettings.adaptiveSpacing = adaptive;
    mStreamer->setClosingSpacing(adaptive);
    // buildSizeTree's per-node tables, made at create() only for adaptive settings.
    if (adaptive && mSelectedIndex.size() != mTables.size()) {
        mSelectedIndex.clear();
        mClosing.clear();
        for (const std::span<const cloud::StoreNode> table : mTables) {
            mSelectedIndex.emplace_back(table.size(), std::int32_t{-1});
            mClosing.emplace_back(table.size(), -1.0f);
        }
    }
}

void StoreClouds::buildSizeTree(const glm::dvec3& origin) {
    // An entry per drawn node; each links to the entries of its drawn children. A node without
    // points (an octree's split) takes no chunk, and counts as drawn: the tree goes through it.
    mSizeTree.origin = origin;
    mSizeTree.nodes.clear();
    const std::vector<cloud::SelectedNode>& nodes = mSelection.nodes;
    mEntry.assign(nodes.size(), -1);
    for (std::size_t i = 0; i < nodes.size(); ++i) {
        const cloud::SelectedNode& n = nodes[i];
        const cloud::StoreNode& node = mTables[n.cloud][n.node];
        if (!mChunks[i] && node.points > 0) continue;
        mSelectedIndex[n.cloud][n.node] = static_cast<std::int32_t>(mSizeTree.nodes.size());
        mEntry[i] = static_cast<std::int32_t>(mSizeTree.nodes.size());
        float& closing = mClosing[n.cloud][n.node];
        if (closing < 0.0f) {
            // Loaded before adaptive sizes were switched on: measured here, once.
            const std::shared_ptr<const cloud::NodePoints> points = mStreamer->find(mKeys[i]);
            if (points)
                closing = static_cast<float>(
                    points->closingSpacingM >= 0.0
                        ? points->closingSpacingM
                        : cloud::nodeClosingSpacingM(*mStores[n.cloud], n.node, points->offsets));
        }
        SizeNode e;
        // Widened by a thousandth, so that float rounding never drops a point out of its own box.
        const glm::dvec3 margin = 1e-3 * (node.bounds.max - node.bounds.min) + glm::dvec3(1e-6);
        const glm::vec3 lo(node.bounds.min - margin - origin),
            hi(node.bounds.max + margin - origin);
        for (int a = 0; a < 3; ++a) {
            e.lo[a] = lo[a];
            e.hi[a] = hi[a];
        }
        e.spacingM = static_cast<float>(
            std::max(drawnSpacingM(*mStores[n.cloud], n.node), static_cast<double>(closing)));
        mSizeTree.nodes.push_back(e);
    }
    for (std::size_t i = 0; i < nodes.size(); ++i) {
        if (mEntry[i] < 0) continue;
        const cloud::StoreNode& node = mTables[nodes[i].cloud][nodes[i].node];
        SizeNode& e = mSizeTree.nodes[static_cast<std::size_t>(mEntry[i])];
        for (std::uint32_t c = 0; c < node.childCount && c < 2; ++c)
            e.children[c] =
                mSelectedIndex[nodes[i].cloud][static_cast<std::size_t>(node.firstChild) + c];
    }
    for (const cloud::SelectedNode& n : nodes) mSelectedIndex[n.cloud][n.node] = -1;
}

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
    std::optional<Error> damaged;
    for (Error& e : mStreamer->takeErrors()) {
        // Damaged bytes are bad input, as a damaged file is; bytes that did not come say
        // nothing of the source, so the session goes on with what it has.
        if (e.kind == ErrorKind::BadInput) {
            if (!damaged) damaged = std::move(e);
            continue;
        }
        logWarn(e.message() + " (the node is left out)");
    }
    if (damaged) {
        mTimes = StoreFrameTimes{ms(t0, t1), ms(t1, t2), 0.0, 0};
        return *damaged;
    }

    // One pool lookup per node: pin every resident one first, so that no upload of this frame
    // evicts one of them. Live sessions then upload the most important missing nodes, a few per
    // frame, so that one frame never stalls on a burst of uploads; replays upload all of them.
    std::uint32_t needed = 0;
    for (const cloud::NodeKey& k : mKeys) needed += mTables[k.store][k.node].points > 0 ? 1 : 0;
    if (needed > mPool->chunkCount()) {
        if (Status grown =
                mPool->reserve(std::max(needed, 2 * mPool->chunkCount()), mPoolMaxChunks);
            !grown)
            logWarn(grown.error().message() + " (the frame draws the nodes the pool holds)");
    }
    mPool->beginFrame();
    if (mReleaseHidden) {
        // Hidden layers are never selected again while hidden: their chunks serve the others.
        mPool->release([this](cloud::NodeKey k) {
            return k.store < mHidden.size() && k.node < mHidden[k.store].size() &&
                   mHidden[k.store][k.node] != 0;
        });
        mReleaseHidden = false;
    }
    mChunks.resize(mKeys.size());
    for (std::size_t i = 0; i < mKeys.size(); ++i) mChunks[i] = mPool->use(mKeys[i]);
    std::uint32_t uploads = 0;
    for (std::size_t i = 0; i < mKeys.size(); ++i) {
        // A node without points (an octree's split or empty ancestor) has nothing to draw.
        if (mChunks[i] || mTables[mKeys[i].store][mKeys[i].node].points == 0) continue;
        if (!mSettings.synchronous && uploads >= mSettings.uploadsPerFrame) break;
        const std::shared_ptr<const cloud::NodePoints> points = mStreamer->find(mKeys[i]);
        if (!points) continue;
        mChunks[i] = mPool->upload(mKeys[i], *points, mColoring[mKeys[i].store]);
        if (mChunks[i]) ++uploads;
    }
    mTimes = StoreFrameTimes{ms(t0, t1), ms(t1, t2), ms(t2, Clock::now()), uploads};
    if (mSettings.adaptiveSpacing)
        buildSizeTree(views.empty() ? glm::dvec3(0.0) : views[0].eyeInWorld.position);
    const auto draw = [&](std::uint32_t i) {
        if (!mChunks[i]) return;
        mDraw.push_back(mPool->drawNode(*mChunks[i]));
        if (mSettings.adaptiveSpacing) {
            mDraw.back().sizeNode = mEntry[i];
            mDraw.back().spacingM = mSizeTree.nodes[static_cast<std::size_t>(mEntry[i])].spacingM;
        }
    };
    if (mSettings.order == NodeOrder::FrontToBack)
        for (const std::uint32_t i : mSelection.frontToBack) draw(i);
    else
        for (std::uint32_t i = 0; i < mKeys.size(); ++i) draw(i);
    return Ok{};
}

Result<std::vector<PickPoint>> StoreClouds::pickPoints(const PickQuery& query) const {
    const Ray ray{query.rayWorld.origin, glm::normalize(query.rayWorld.direction)};
    // The window is a square of half-width radius about the axis: within radius * sqrt(2).
    // Points up to one spacing beyond it answer too: the surface pass's splats reach 0.75 of a
    // spacing into it, and the scan-point pick's window is at least a spacing wide
    // (nearestScanPoint).
    const double reach = query.radiusM * std::sqrt(2.0);
    constexpr double kMargin = 1.0;
    struct Met {
        double t;
        std::uint32_t store, node;
    };
    std::vector<Met> met;
    // Per store, per node: its drawn spacing once computed (0: not yet), for the nodes met
    // and, as points need them, the deeper nodes around those points.
    std::vector<std::vector<double>> spacing(mTables.size());
    for (std::uint32_t s = 0; s < mTables.size(); ++s) {
        const std::span<const cloud::StoreNode> table = mTables[s];
        spacing[s].assign(table.size(), 0.0);
        if (table.empty()) continue;
        std::vector<std::uint32_t> stack{0};
        while (!stack.empty()) {
            const std::uint32_t n = stack.back();
            stack.pop_back();
            const cloud::StoreNode& node = table[n];
            const double own = drawnSpacingM(*mStores[s], n);
            const double margin = reach + kMargin * own;
            Box3d grown = node.bounds;
            grown.min -= glm::dvec3(margin);
            grown.max += glm::dvec3(margin);
            const auto t = rayBoxEntry(ray, grown, query.maxDistanceM);
            if (!t) continue;
            spacing[s][n] = std::max(own, 1e-12);
            met.push_back({*t, s, n});
            for (std::uint32_t c = 0; c < node.childCount; ++c)
                stack.push_back(static_cast<std::uint32_t>(node.firstChild) + c);
        }
    }
    std::sort(met.begin(), met.end(), [](const Met& a, const Met& b) {
        return a.t < b.t ||
               (a.t == b.t && (a.store < b.store || (a.store == b.store && a.node < b.node)));
    });
    if (met.size() > kMaxPickNodes) {
        logWarn("a pick meets " + std::to_string(met.size()) + " store nodes; the nearest " +
                std::to_string(kMaxPickNodes) + " answer it");
        met.resize(kMaxPickNodes);
    }

    std::vector<PickPoint> out;
    for (const Met& m : met) {
        const std::span<const cloud::StoreNode> table = mTables[m.store];
        std::shared_ptr<const cloud::NodePoints> points = mStreamer->find({m.store, m.node});
        if (!points) {
            auto read = mStores[m.store]->readNode(m.node);
            if (!read) return read.error();
            points = std::make_shared<const cloud::NodePoints>(std::move(read).value());
        }
        // A node's own spacing bounds its descendants' (deeper is denser), so it filters
        // first; survivors take the spacing of the deepest node whose box holds them, met or
        // not (a point beside the window in a coarse node is as dense as its deepest node
        // says, and so too far from the axis to answer).
        const double widest = spacing[m.store][m.node];
        // Points of hidden layers answer nothing: their layers decided as at upload.
        std::vector<std::uint8_t> layers;
        if ((query.hiddenLayers != 0 || query.lens) && !mSettings.layers.empty())
            layers = layersOf(
                mSettings.layers,
                m.store < mSettings.sceneClouds.size() ? mSettings.sceneClouds[m.store] : -1,
                *points);
        for (std::size_t i = 0; i < points->size(); ++i) {
            if (!layers.empty() && !pickable(layers[i], query.hiddenLayers)) continue;
            const glm::dvec3 p = points->position(i);
            const glm::dvec3 rel = p - ray.origin;
            const double along = glm::dot(rel, ray.direction);
            if (along < -kMargin * widest || along > query.maxDistanceM + kMargin * widest)
                continue;
            const double side = glm::length(rel - ray.direction * along);
            if (side > reach + kMargin * widest) continue;
            // Context points inside the lens the pick looks through answer nothing either.
            if (query.lens && lensSkips(*query.lens, layers.empty() ? kNoLayer : layers[i], p))
                continue;
            std::uint32_t at = m.node;
            for (bool deeper = true; deeper;) {
                deeper = false;
                const cloud::StoreNode& node = table[at];
                for (std::uint32_t c = 0; c < node.childCount; ++c) {
                    const auto child = static_cast<std::uint32_t>(node.firstChild) + c;
                    if (table[child].bounds.contains(p)) {
                        at = child;
                        deeper = true;
                        break;
                    }
                }
            }
            double& sp = spacing[m.store][at];
            if (!(sp > 0.0)) sp = std::max(drawnSpacingM(*mStores[m.store], at), 1e-12);
            if (side > reach + kMargin * sp) continue;
            out.push_back({p, sp});
        }
    }
    return out;
}

Result<FrameTimes> StoreClouds::render(StereoRenderer& renderer, std::span<const View> views) {
    PCVR_TRY(prepare(views));
    return renderer.render(views, *mPool, mDraw, mSettings.adaptiveSpacing ? &mSizeTree : nullptr);
}

}  // namespace pcvr::render
