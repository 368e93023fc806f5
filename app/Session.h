#pragma once
// The session loop shared by replay, demo and view: headset -> rig -> views -> renderer -> files.

#include "app/Scene.h"
#include "hmd/Hmd.h"

#include <filesystem>
#include <optional>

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
