#pragma once
// `pcvr profile`: what each technique costs in time and what it buys in accuracy, per scene, as
// a report people read at a glance (docs/profile.md). Each technique is a replay of the scene's
// trace with a fixed budget and render.accuracy on; warm-up frames are discarded.

#include "app/session/Scene.h"
#include "core/Result.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace pcvr::session {

/** How a profile runs. Zeros take the mode's defaults (warm-up frames at most a quarter of the
 *  frames, at least one; quick: 4 frames of which 1 warms up,
 *  eyes at 0.1 of the headset's, budgets capped at 300,000 points; full: 30 and 5, at 0.5, the
 *  scenes' own budgets). */
struct ProfileOptions {
    bool quick = false;
    /** A trace or script for every scene; empty: the bundled look-around
     *  (scenes/traces/bench_look.json, bench_look_down.json for scenes seen from above). */
    std::filesystem::path trace;
    std::int64_t frames = 0;
    std::int64_t warmup = 0;
    double resolutionScale = 0.0;
    /** A cap on every scene's point budget (0: none; quick: 300,000). */
    std::uint64_t maxBudgetPoints = 0;
};

/** A scene of the profile under the name its column shows. */
struct ProfileScene {
    std::string name;
    Scene scene;
};

/** A technique: what it changes in a scene, and the group its table row sits in. */
struct Technique {
    std::string name;
    std::string group;  ///< "baseline", "speed-up", "primitive", "size", "effect", "method"...
    std::function<void(Scene&)> apply;
};

/** Every technique the profile measures, the default first: each speed-up, primitive, size mode,
 *  MSAA, each post effect alone and all of them, and the reference rendering itself (which must
 *  score perfectly). */
std::vector<Technique> profileTechniques();

/** One frame of one run, after warm-up. */
struct ProfileFrame {
    std::int64_t frame = 0;
    double ms = 0.0;     ///< wall time of the frame (waits for the GPU in a replay)
    double gpuMs = 0.0;  ///< sum of the GPU timers
    std::map<std::string, double> passMs;
    std::uint64_t points = 0;
    std::uint32_t nodes = 0;
    std::uint64_t budget = 0;
    double targetMs = 0.0;
    double holes = 0.0;
    double psnrDb = 0.0;
    double ssim = 0.0;
};

/** Median and 95th percentile. */
struct Spread {
    double median = 0.0;
    double p95 = 0.0;
};
/** Of values (NaN-free); zeros for none. */
Spread spreadOf(std::vector<double> values);

/** What one technique measured on one scene. */
struct ProfileRow {
    std::string scene;
    std::string technique;
    std::string group;
    Spread ms;
    std::map<std::string, Spread> passMs;
    double points = 0.0;  ///< median
    double nodes = 0.0;   ///< median
    // Medians of the accuracy figures against the reference rendering (ReferenceView).
    double holes = 0.0;
    double psnrDb = 0.0;
    double ssim = 0.0;
    std::vector<ProfileFrame> frames;
};

/** The level of detail's accuracy at one budget (stores only). */
struct BudgetRow {
    std::string scene;
    std::uint64_t budget = 0;
    Spread ms;
    double points = 0.0;
    double holes = 0.0;
    double psnrDb = 0.0;
    double ssim = 0.0;
};

/** One frame drawn with world coordinates in float or camera-relative doubles, at the scene's
 *  own coordinates or shifted so that its centre is at (1e7, 1e7) m, against the camera-relative
 *  frame at its own coordinates. */
struct PrecisionRow {
    std::string scene;
    std::string coordinates;  ///< "camera-relative" or "world float"
    double shiftM = 0.0;      ///< length of the shift
    double differing = 0.0;   ///< share of pixels off by more than 8 in a channel
    double psnrDb = 0.0;
};

/** The CPU's model name (/proc/cpuinfo), "unknown CPU" where there is none. */
std::string cpuModelName();

/** Where it ran. */
struct MachineInfo {
    std::string glRenderer;
    std::string cpu;
    unsigned cores = 0;
    std::string version;  ///< pcvr's
    std::string eyeSize;  ///< "WIDTHxHEIGHT" of the first scene's eyes
};

struct ProfileResult {
    MachineInfo machine;
    ProfileOptions options;
    std::vector<std::string> scenes;  ///< names, in order
    std::vector<ProfileRow> rows;     ///< scene-major, techniques in profileTechniques() order
    std::vector<BudgetRow> budgets;
    std::vector<PrecisionRow> precision;
};

/** Runs every technique, the budget sweep and the precision check on every scene, on a headless
 *  GL context of its own. progress (may be empty) is told each run's name. */
Result<ProfileResult> runProfile(const std::vector<ProfileScene>& scenes,
                                 const ProfileOptions& options,
                                 const std::function<void(const std::string&)>& progress = {});

/** DIR/report.md (the machine, then tables laid out like the thesis's Tables 4.1 and 4.2:
 *  scenes as columns, techniques as rows, deltas against the default), DIR/results.csv,
 *  DIR/passes.csv, DIR/frames.csv, DIR/budgets.csv, DIR/precision.csv, DIR/results.json and
 *  the plots (DIR/plots/NAME_SCENE.png, made by gnuplot: frame time over the trace with target and
 *  budget, accuracy against cost with the Pareto front, error against budget). Files are written
 *  atomically; MissingRuntime when gnuplot is missing (the text files are written first). */
Status writeProfileReport(const ProfileResult& result, const std::filesystem::path& dir);

}  // namespace pcvr::session
