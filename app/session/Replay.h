#pragma once
// Headless replays: a session on a simulated headset, written to frames.csv, poses.csv and PNGs.

#include "app/session/Scene.h"
#include "app/session/Session.h"
#include "core/Result.h"
#include "hmd/Hmd.h"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

namespace pcvr::session {

/** What a replay writes and how. */
struct ReplayOptions {
    std::filesystem::path outDir;
    bool writeImages = true;  ///< frames/NNNNNN_left.png and _right.png
    int imageEvery = 1;       ///< write images of every Nth frame (1: all)
    /** SessionOptions::server: a server whose measurements the replay shares (`--server`).
     *  The poses stay those of the replay alone; measurements.json gains the others'. */
    std::shared_ptr<MeasurementLink> server;
};

/** Summary of a finished replay. */
struct ReplaySummary {
    std::int64_t frames = 0;
    std::uint64_t pointsLoaded = 0;
    double meanCpuMs = 0.0;
    double meanGpuMs = 0.0;
    /** Session::firstFrameMs of the replay. */
    double firstFrameMs = 0.0;
    std::int64_t missedFrames = 0;  ///< frames whose GPU time exceeded the target
    /** The scene asked for a dynamic budget or quality: frames depend on the machine's speed. */
    bool machineDependent = false;
    /** Median and 95th percentile of the frames' wall times, ms. */
    double medianCpuMs = 0.0;
    double p95CpuMs = 0.0;
    /** With render.accuracy: medians of the frames' figures against the reference. */
    double medianHoles = 0.0;
    double medianPsnrDb = 0.0;
    double medianSsim = 0.0;
};

/** The files of one replay in DIR: frames.csv (frame, t_ns, cpu_ms, gpu_ms (the renderer's
 *  passes), points, budget, nodes, target_ms, missed, then gpu_ms_<pass> for each of the
 *  renderer's passes and each further pass that ran in some frame, in the order first seen:
 *  effects switched on at run time, the overlay's "overlay", "labels", "vignette", "menu"; 0 in a
 *  frame it did not run; then with accuracy holes, psnr_db and ssim of the left eye:
 *  FrameResult::accuracy; written at commit()), poses.csv
 *  (head, rig and controllers in world coordinates, full double precision) and the images.
 *  CSV files are written as AtomicFile (FILE.partial, renamed by commit()), so an interrupted
 *  replay leaves no CSV that looks complete. */
class ReplayFiles {
  public:
    /** Creates DIR/frames (when images are written) and the CSV files' temporaries. Other on I/O
     *  failure. */
    static Result<std::unique_ptr<ReplayFiles>> create(const ReplayOptions& options,
                                                       std::vector<std::string> passNames = {},
                                                       bool accuracy = false);
    ~ReplayFiles();
    ReplayFiles(const ReplayFiles&) = delete;
    ReplayFiles& operator=(const ReplayFiles&) = delete;

    /** Appends one frame's rows; writes its images from the renderer's eyes when this frame is
     *  due (ReplayOptions::imageEvery). */
    Status add(const hmd::FrameInput& input, const FrameResult& frame,
               const render::StereoRenderer& renderer);
    /** Renames the CSV files into place. */
    Status commit();

  private:
    struct Files;
    explicit ReplayFiles(const ReplayOptions& options);

    ReplayOptions mOptions;
    std::vector<std::string> mPassNames;
    bool mAccuracy = false;
    std::unique_ptr<Files> mFiles;
};

/** Runs a whole replay headlessly: creates a headless GL context and a replay Session (fixed
 *  budget, synchronous streaming), runs it until the headset ends and writes ReplayFiles. */
Result<ReplaySummary> runReplay(const Scene& scene, hmd::Hmd& hmd, const ReplayOptions& options);

}  // namespace pcvr::session
