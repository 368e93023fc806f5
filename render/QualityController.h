#pragma once
// The adaptive look of a live session: which of a scene's post effects a frame runs, from
// measured frame times, so that frames hold their target with the best look they can afford.
// It sits beside the point budget (BudgetController): effects go before points, and come back
// only when the frame has headroom.

#include "core/Math.h"

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace pcvr::render {

/** One thing the controller switches on and off (a post effect): what it costs, what it buys. */
struct QualityStep {
    std::string name;  ///< for logs ("fill")
    /** Frame time it adds, ms (> 0): the profile's figure for the session's eye size, until the
     *  controller has measured it on this machine (each switch of it measures it again). */
    double costMs = 1.0;
    /** Accuracy it buys (the profile's SSIM gain); zero or negative ranks it last. */
    double gain = 0.0;
};

struct QualitySettings {
    double targetMs = 1000.0 / 90.0;  ///< frame time to hold (> 0)
    /** A step is switched on only when the smoothed frame time plus its cost plus noiseMargin
     *  standard deviations stays within this share of the target (0 < raiseShare < dropShare). */
    double raiseShare = 0.85;
    /** The last step switched on is dropped when the smoothed frame time exceeds this share of
     *  the target (<= 1): below the point budget's aim (BudgetSettings::headroom, 0.97), so a
     *  growing load drops effects before the budget cuts points. */
    double dropShare = 0.93;
    /** Before any step's cost has been measured, the first one is tried whenever the frame time
     *  is within this share of the target, whatever its given cost says (0 <= probeShare <
     *  raiseShare): the given costs may be another machine's. */
    double probeShare = 0.5;
    /** At most one change per this much display time, ns (> 0). */
    TimeNs minIntervalNs = 1'000'000'000;
    /** Weight of each new measurement in the smoothed frame time (0 < smoothing <= 1). */
    double smoothing = 0.2;
    double noiseMargin = 2.0;  ///< standard deviations of the frame time kept free (>= 0)
    /** Measurements of frames drawn at the current level needed before a decision (>= 1). */
    int settleFrames = 5;
    /** A step dropped within bounceNs of being switched on doubles the wait before the next
     *  switch-on (from minIntervalNs up to maxWaitNs); a later drop resets it. */
    TimeNs bounceNs = 10'000'000'000;
    TimeNs maxWaitNs = 16'000'000'000;  ///< >= minIntervalNs
};

/** Empty when usable, else which field is wrong and why. */
std::string validate(const QualitySettings& settings);

/** What the point budget says about a measured frame (nothing without a dynamic budget). */
struct PointPressure {
    /** The budget, not the view, limited the frame's points (cloud::Selection::budgetReached
     *  with the budget below its ceiling): time is going to points. */
    bool budgetBound = false;
    /** The budget's model of a point's cost, ms (BudgetController::costPerPointMs; 0: unknown):
     *  when the controller measures what a step costs, the points the budget added or removed
     *  since the switch are priced at the figure from before it and not charged to the step. */
    double msPerPoint = 0.0;
};

/** Steps are ranked once by gain per ms of their given cost (best first; zero or negative gains
 *  last, ties by index) and switched on in that order, dropped in reverse; the level (how many
 *  are on) starts at 0. From the measured frame times of frames drawn at the current level
 *  (smoothed, with their noise), once settleFrames of them have arrived and at least
 *  minIntervalNs of display time after the last change:
 *  - drop: the smoothed time is over dropShare of the target, or the point budget bound most
 *    recent frames (effects give their time to points);
 *  - raise: the budget bound almost none, and the smoothed time plus the next step's cost plus
 *    noiseMargin standard deviations fits raiseShare of the target, and the wait since the last
 *    change is over (minIntervalNs, doubled for each step that bounced: see bounceNs).
 *  The band between raiseShare and dropShare, the wait and the measured costs keep the level
 *  from flickering at a boundary. Each switch measures the step's cost as the change in frame
 *  time less the points' part (PointPressure::msPerPoint), which then replaces its estimate and
 *  scales the given costs of the steps not yet measured (costMs); until one is measured, a
 *  frame within probeShare of the target tries the first step whatever its given cost.
 *  A frame's time is the slower of its GPU time and its CPU time. Measurements name the frame
 *  they measure; zero, negative, NaN or unknown ones change nothing. Time is the display time
 *  passed in, never a clock: same calls, same levels. */
class QualityController {
  public:
    QualityController(const QualitySettings& settings, std::vector<QualityStep> steps);

    /** How many steps are on: the first level() of order(). */
    std::size_t level() const { return mLevel; }
    /** Step indices in the order they are switched on. */
    const std::vector<std::size_t>& order() const { return mOrder; }
    /** Whether steps()[step] is on. */
    bool isOn(std::size_t step) const;
    const std::vector<QualityStep>& steps() const { return mSteps; }
    /** The estimate of steps()[step]'s cost, ms: as last measured, else its given cost times
     *  the ratio of measured to given cost of the step measured last (1 before any). */
    double costMs(std::size_t step) const;
    /** The estimated cost of the steps on now, ms: what a BudgetController beside it should be
     *  told is not the points' (BudgetController::setKnownMs). */
    double onCostMs() const;
    /** Frame `frame` drew `points` points at the current level, its CPU side taking cpuMs (0:
     *  unknown); call before its GPU time arrives. */
    void drew(std::uint64_t frame, std::uint64_t points, double cpuMs = 0.0);
    /** Frame `frame`'s GPU side took gpuMs; nowNs is the display time of the frame being made.
     *  Returns true when the level changed (frames from the next one on draw the new level). */
    bool measured(std::uint64_t frame, double gpuMs, TimeNs nowNs,
                  const PointPressure& pressure = {});

    /** Smoothed frame time of the current level's frames, ms (0 before one arrived). */
    double smoothedMs() const { return mMeanMs; }
    /** Standard deviation of those frame times around the smoothed one, ms. */
    double noiseMs() const;
    /** The wait before the next switch-on, ns. */
    TimeNs raiseWaitNs() const { return mRaiseWaitNs; }
    const QualitySettings& settings() const { return mSettings; }

    /** Frames remembered while their times are awaited. */
    static constexpr std::size_t kHistory = 16;

  private:
    struct Drawn {
        std::uint64_t frame = 0;
        std::uint64_t points = 0;
        double cpuMs = 0.0;
        std::size_t level = 0;
    };
    /** A step just switched, whose cost the next settled frames measure. */
    struct Pending {
        std::size_t step = 0;
        bool raised = false;
        // Before the switch: the smoothed frame time and points, the budget's ms per point.
        double ms = 0.0;
        double points = 0.0;
        double msPerPoint = 0.0;
    };
    void change(std::size_t level, TimeNs nowNs);

    QualitySettings mSettings;
    std::vector<QualityStep> mSteps;
    std::vector<std::size_t> mOrder;
    std::vector<std::optional<double>> mMeasuredMs;
    double mMachineFactor = 1.0;
    std::size_t mLevel = 0;
    std::deque<Drawn> mHistory;
    // The current level's frames: how many, their smoothed time and points, the share the budget
    // bound; the variance of frame times (all levels'); the budget's newest ms per point.
    int mCount = 0;
    double mMeanMs = 0.0;
    double mMeanPoints = 0.0;
    double mBoundShare = 0.0;
    double mVarMs = 0.0;
    double mMsPerPoint = 0.0;
    std::optional<Pending> mPending;
    std::optional<TimeNs> mLastChangeNs;
    std::optional<TimeNs> mRaisedNs;  ///< when the top step was switched on
    TimeNs mRaiseWaitNs = 0;
};

}  // namespace pcvr::render
