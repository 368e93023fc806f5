#pragma once
// The session loop shared by replay, demo and view: headset -> rig -> views -> renderer -> files.

#include "app/Scene.h"
#include "cloud/Selector.h"
#include "cloud/Store.h"
#include "cloud/Streamer.h"
#include "hmd/Hmd.h"
#include "locomotion/Locomotion.h"
#include "locomotion/SurfacePick.h"
#include "render/ChunkPool.h"
#include "render/StereoRenderer.h"

#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace pcvr::app {

/** What a replay writes and how. */
struct ReplayOptions {
    std::filesystem::path outDir;
    bool writeImages = true;      ///< frames/NNNNNN_left.png and _right.png
    int imageEvery = 1;           ///< write images of every Nth frame (1: all)
    std::int64_t frameLimit = 0;  ///< > 0: stop after that many frames
};

/** Summary of a finished replay. */
struct ReplaySummary {
    std::int64_t frames = 0;
    std::uint64_t pointsLoaded = 0;
    double meanCpuMs = 0.0;
    double meanGpuMs = 0.0;
    /** Wall time from opening the clouds to the end of the first frame's render (stores: only
     *  the nodes that frame selects are read). */
    double firstFrameMs = 0.0;
};

/** A scene's LOD stores on their way to the screen. Each frame selects nodes for all its views
 *  under the scene's point budget (cloud::Selector), asks the streamer for them in priority
 *  order, uploads what the GPU chunk pool lacks and draws the resident ones front to back.
 *  Synchronous (replays): every selected node is read and uploaded before the frame is drawn, so
 *  a replay does not depend on disk speed. Asynchronous (live sessions): IO threads read in the
 *  background, a few uploads per frame, and nodes not yet resident are left out of the frame. */
class StoreClouds {
  public:
    /** Needs the renderer's GL context current (it allocates the chunk pool) and stays bound to
     *  it. Reads every store's root for its colouring; read errors are returned. */
    static Result<std::unique_ptr<StoreClouds>> create(
        std::vector<std::unique_ptr<cloud::Store>> stores, std::uint64_t budgetPoints,
        bool synchronous);
    ~StoreClouds();
    StoreClouds(const StoreClouds&) = delete;
    StoreClouds& operator=(const StoreClouds&) = delete;

    /** Selects, streams, uploads and draws one frame; the first failed node read is the error
     *  (BadInput `store: byte N: node I: what` for a damaged store). */
    Result<render::FrameTimes> render(render::StereoRenderer& renderer,
                                      std::span<const View> views);
    /** The last frame's selection. */
    const cloud::Selection& selection() const { return mSelection; }

    /** Where the last render() spent its wall time (profiling only; logic never reads it). */
    struct Times {
        double selectMs = 0.0;  ///< cloud::Selector
        double streamMs = 0.0;  ///< Streamer::request: disk reads in synchronous mode
        double uploadMs = 0.0;  ///< packing and uploading into the chunk pool
        std::uint32_t uploads = 0;
    };
    const Times& lastTimes() const { return mTimes; }

  private:
    StoreClouds() = default;

    std::vector<std::unique_ptr<cloud::Store>> mStores;
    std::vector<std::span<const cloud::StoreNode>> mTables;
    std::vector<render::NodeColoring> mColoring;
    bool mSynchronous = true;
    cloud::Selector mSelector;
    cloud::Selection mSelection;
    std::unique_ptr<cloud::Streamer> mStreamer;
    std::unique_ptr<render::ChunkPool> mPool;
    std::vector<cloud::NodeKey> mKeys;  ///< the selection in rank order
    std::vector<render::DrawNode> mDraw;
    Times mTimes;
};

/** A scene's clouds loaded for a session (replay or live), with the locomotion bounded by them.
 *  Plain files are read whole and handed to the renderer (at most kMaxPlainPoints each; a larger
 *  one is BadInput naming `pcvr build`); LOD stores are opened and drawn through StoreClouds.
 *  Movable; the locomotion's surface pick lives on the heap, so it stays valid across moves. */
struct SessionClouds {
    /** Points a plain file may hold here; larger clouds have to be built into a LOD store. */
    static constexpr std::size_t kMaxPlainPoints = std::size_t{200} << 20;

    /** Needs the renderer's GL context current. loco is the scene's locomotion (with any
     *  command-line override); without its own box, moves are bounded by the clouds' bounds.
     *  synchronous is passed on to StoreClouds::create: true for replays, false for live
     *  sessions, which must not wait on disk reads. Read errors are returned. */
    static Result<SessionClouds> load(const Scene& scene, const locomotion::Config& loco,
                                      render::StereoRenderer& renderer, bool synchronous);

    /** Draws one frame: through the stores when the scene has any (plain files are drawn with
     *  them), else the renderer's resident clouds. Errors are StoreClouds::render's. */
    Result<render::FrameTimes> render(render::StereoRenderer& renderer,
                                      std::span<const View> views);

    Box3d bounds;                         ///< of all the scene's clouds, world metres
    std::uint64_t pointsLoaded = 0;       ///< plain files' points plus the stores' full sizes
    std::unique_ptr<StoreClouds> stores;  ///< null when the scene names no store
    /** The surface pick when the scene snaps targets to the surface (a store gives its top
     *  levels), else null; declared before locomotion, which points at it. */
    std::unique_ptr<locomotion::PointSetPick> pick;
    std::unique_ptr<locomotion::Locomotion> locomotion;  ///< never null after load()
};

/** Runs a whole replay headlessly: loads the scene's clouds, steps the headset until it ends,
 *  moves the rig each frame through the scene's locomotion, renders both eyes per frame and
 *  writes DIR/frames.csv, DIR/poses.csv and the frame images.
 *  CSV files are written under temporary names and renamed when the replay completes, so an
 *  interrupted replay leaves no CSV that looks complete. */
Result<ReplaySummary> runReplay(const Scene& scene, hmd::Hmd& hmd, const ReplayOptions& options);

/** The rig at the first frame: the scene's start, or (without one) the centre of the clouds'
 *  bounds at the height of their lowest point. */
Rig startRig(const Scene& scene, const Box3d& cloudBounds);

}  // namespace pcvr::app
