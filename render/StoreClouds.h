#pragma once
// A scene's LOD sources (stores, COPC files, EPT datasets) on their way to the screen: selection ->
// streaming -> GPU pool -> draw list.

#include "cloud/store/LodSource.h"
#include "cloud/store/Selector.h"
#include "cloud/store/Store.h"
#include "cloud/store/Streamer.h"
#include "core/Result.h"
#include "render/ChunkPool.h"
#include "render/PointPick.h"
#include "render/StereoRenderer.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace pcvr::render {

/** How StoreClouds streams. */
struct StoreCloudsSettings {
    /** Points drawn per frame from all stores together (both eyes see the same selection). */
    std::uint64_t budgetPoints = 2'000'000;
    /** true (replays): every selected node is read and uploaded before the frame is drawn, so a
     *  replay does not depend on disk speed. false (live sessions): IO threads read in the
     *  background, at most uploadsPerFrame uploads per frame, and nodes not yet resident are
     *  left out of the frame. */
    bool synchronous = true;
    std::uint32_t uploadsPerFrame = 32;  ///< asynchronous only: 32 nodes of 16 Ki points, 8 MiB
    /** GPU pool chunks; 0: twice what a frame may select at maxBudgetPoints, within
     *  kMaxPoolPoints (where nodes vary in size, a COPC's or EPT's, the pool starts at what
     *  frames of the largest nodes take and grows to what frames select, up to that). */
    std::uint32_t poolChunks = 0;
    /** The largest budget setBudget() will be given (sizes the pool and RAM cache); 0: the
     *  initial budgetPoints. */
    std::uint64_t maxBudgetPoints = 0;
    NodeOrder order = NodeOrder::FrontToBack;
    ColorSettings color;  ///< which attribute colours the nodes
    /** The scene's layers (RenderSettings::layers): each node's points get their layer at
     *  upload; empty: none. */
    std::vector<LayerSettings> layers;
    /** Per store (the order create() is given them): its index in the scene's clouds list, as
     *  a layer's select.cloud names it; missing entries: -1. */
    std::vector<int> sceneClouds;
    /** Adaptive point sizes: each frame's drawn nodes become a SizeTree (sizeTree()), each
     *  node's spacing the larger of the mean spacing of the points drawn in its box (pointSpacingM
     *  over its box of its points plus, for each ancestor, its points times the share of its
     *  box's area that the node's box covers) and its points' closing spacing (the gap between
     *  scan lines, cloud::closingSpacingM, which the streamer measures as it loads a node).
     *  Off, DrawNode::spacingM stays 0, sizeNode -1, and nothing is computed. */
    bool adaptiveSpacing = false;
    /** The selector's detail test (cloud::SelectorSettings::pointsPerPixel): 1 refines to about
     *  a point per pixel; a reference rendering asks for far more, so that it draws every point
     *  the budget allows. */
    double pointsPerPixel = 1.0;
};

/** Where the last prepare() spent its wall time (profiling only; logic never reads it). */
struct StoreFrameTimes {
    double selectMs = 0.0;  ///< cloud::Selector
    double streamMs = 0.0;  ///< Streamer::request: disk reads in synchronous mode
    double uploadMs = 0.0;  ///< packing and uploading into the chunk pool
    std::uint32_t uploads = 0;
};

/** Each frame selects nodes of every store for all its views under one point budget
 *  (cloud::Selector), asks the streamer for them in priority order, uploads what the GPU chunk
 *  pool lacks (most important first) and lists the resident ones in draw order, front to back.
 *  Every resident selected node is pinned in the pool before any upload of the frame, so an
 *  upload never evicts a node the frame draws. Needs the GL context current that was current at
 *  create(), and must be destroyed before it. */
class StoreClouds {
  public:
    /** Largest GPU chunk pool, in points (16 bytes each): 4 GiB. */
    static constexpr std::uint64_t kMaxPoolPoints = std::uint64_t{1} << 28;

    /** Takes the open sources (at least one: stores, COPC, EPT) and reads every root for its
     *  colouring; read errors are returned, GL allocation failures are Other. */
    static Result<std::unique_ptr<StoreClouds>> create(
        std::vector<std::unique_ptr<cloud::LodSource>> sources,
        const StoreCloudsSettings& settings);
    ~StoreClouds();
    StoreClouds(const StoreClouds&) = delete;
    StoreClouds& operator=(const StoreClouds&) = delete;

    /** Selects, streams and uploads one frame for views; the draw list is then drawList(). A
     *  node whose bytes are damaged (BadInput `store: byte N: node I: what`) is reported once,
     *  by the first prepare() after it, as the error, and that frame uploads nothing and draws
     *  nothing; later frames go on without the node. A node whose bytes never came (any other
     *  error: a URL unreachable after its retries, `URL: bytes A-B: what`) is logged as a
     *  warning once and left out, and the frame goes on with the rest (the source may be
     *  fine: docs/sources.md). */
    Status prepare(std::span<const View> views);
    /** Points the next frames select (a budget controller's output), clamped to 1 ..
     *  maxBudgetPoints. */
    void setBudget(std::uint64_t points);
    std::uint64_t budget() const { return mBudget; }
    /** The scene's layers changed (a layer shown or hidden at run time): from the next
     *  prepare() on, the subtrees of a layered store's layers that they hide wholly
     *  (hiddenStoreLayers, docs/layers.md "Layered stores") are not selected, so the budget
     *  goes to the visible layers, and their nodes leave the GPU pool (its chunks freed for
     *  the others). create() applies StoreCloudsSettings::layers the same way. */
    void setLayers(const std::vector<LayerSettings>& layers);
    /** StoreCloudsSettings::adaptiveSpacing from the next prepare() on (a size mode switched at
     *  run time). */
    void setAdaptiveSpacing(bool adaptive);

    /** The stores' points that may answer a pick (PointPick::pick, PointPick::pickPoint):
     *  those within the query's window and one spacing of it, from every node, at any depth, whose
     * box the window meets within maxDistanceM (at most kMaxPickNodes, those the ray enters first),
     * whether or not a frame drew it. Each has the spacing of the deepest node around it (the
     *  spacing of the points there when every level is drawn), so nodes drawn with fixed
     *  pixel sizes pick like any other. Positions are exactly as stored (node origin + float
     *  offset, formed in double). Nodes the streamer does not hold are read at once
     *  (the pick waits for them); a read error is returned. */
    Result<std::vector<PickPoint>> pickPoints(const PickQuery& query) const;
    /** Nodes pickPoints reads at most. */
    static constexpr std::size_t kMaxPickNodes = 1024;

    /** prepare(views), then renderer.render(views, pool(), drawList()). */
    Result<FrameTimes> render(StereoRenderer& renderer, std::span<const View> views);

    /** The last frame's selection: nodes in priority order, frontToBack its draw order. */
    const cloud::Selection& selection() const { return mSelection; }
    /** The last frame's resident selected nodes in the settings' order (a subset of the
     *  selection), each with its spacing when adaptiveSpacing. */
    std::span<const DrawNode> drawList() const { return mDraw; }
    const ChunkPool& pool() const { return *mPool; }
    /** The last frame's drawn nodes for adaptive sizes (adaptiveSpacing; empty otherwise). */
    const SizeTree& sizeTree() const { return mSizeTree; }
    const cloud::Streamer& streamer() const { return *mStreamer; }
    /** Waits until the streamer's IO threads have read what was requested (returns at once when
     *  synchronous); for tests and benchmarks, which want the next frame to find them. */
    void waitForStreaming() { mStreamer->waitIdle(); }
    const StoreFrameTimes& lastTimes() const { return mTimes; }
    const StoreCloudsSettings& settings() const { return mSettings; }

  private:
    StoreClouds() = default;
    void buildSizeTree(const glm::dvec3& origin);

    StoreCloudsSettings mSettings;
    std::vector<std::unique_ptr<cloud::LodSource>> mStores;
    std::vector<std::span<const cloud::StoreNode>> mTables;
    std::vector<NodeColoring> mColoring;
    cloud::Selector mSelector;
    cloud::Selection mSelection;
    std::unique_ptr<cloud::Streamer> mStreamer;
    std::unique_ptr<ChunkPool> mPool;
    std::uint32_t mPoolMaxChunks = 0;                   ///< what the pool may grow to (prepare)
    std::vector<cloud::NodeKey> mKeys;                  ///< the selection in priority order
    std::vector<std::optional<std::uint32_t>> mChunks;  ///< pool chunk per selected node
    std::vector<DrawNode> mDraw;
    SizeTree mSizeTree;                ///< adaptiveSpacing: the frame's drawn nodes
    std::vector<std::int32_t> mEntry;  ///< per selected node: its SizeTree entry, -1 if not drawn
    /** Per store, per node: its SizeTree entry while a tree is built, else -1 (adaptiveSpacing). */
    std::vector<std::vector<std::int32_t>> mSelectedIndex;
    /** Per store, per node: NodePoints::closingSpacingM once seen, -1 before (adaptiveSpacing). */
    std::vector<std::vector<float>> mClosing;
    std::uint64_t mBudget = 0;
    StoreFrameTimes mTimes;
    /** Per store, per node: 1 in a hidden layer's subtree (setLayers); empty: none hidden. */
    std::vector<std::vector<std::uint8_t>> mHidden;
    bool mReleaseHidden = false;  ///< the next prepare() frees the hidden nodes' pool chunks
};

}  // namespace pcvr::render
