#pragma once
// The dynamic point budget: from measured frame times (which arrive a few frames late) to the
// number of store points the next frame may draw, so that frames hold a target time.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>

namespace pcvr::render {

struct BudgetSettings {
    double targetMs = 1000.0 / 90.0;  ///< frame time to hold (> 0)
    std::uint64_t minPoints = 100'000;
    std::uint64_t maxPoints = 10'000'000;  ///< >= minPoints
    /** Frames aim at this share of the target, leaving room for noise (0 < headroom <= 1). */
    double headroom = 0.97;
    /** Weight of each new measurement in the smoothed cost per point (0 < smoothing <= 1). */
    double smoothing = 0.3;
    /** Largest factor the budget grows by per measurement (> 1); it may shrink at once. */
    double maxGrowth = 1.5;
    /** Frames aim this many standard deviations of the measured frame time's noise (the error
     *  of each frame's prediction) below headroom * target, down to half the target (>= 0). */
    double noiseMargin = 3.0;
};

/** Empty when usable, else which field is wrong and why. */
std::string validate(const BudgetSettings& settings);

/** Models a frame's time as t = a + b * points: a fixed cost a (clears, copies, effects, the
 *  compute method's buffers) and a cost b per point, both estimated online by least squares over
 *  the measurements, each older one weighted (1 - smoothing) less, held near the previous
 *  estimate where the measured points barely vary (which alone cannot tell a from b). The
 *  budget is then the points where t = headroom * target, less a margin for the noise the
 *  measurements show; it never leaves [minPoints, maxPoints] nor grows more than maxGrowth per
 *  measurement. A frame that drew no point measures a alone, so a budget too small to draw
 *  anything (below one node) grows again until frames draw; a fixed cost above the aim leaves
 *  the budget at minPoints. Measurements name the frame they measure, so a late GPU result is
 *  paired with the points that frame drew. Zero, negative, NaN or missing times change nothing.
 *  Deterministic: same calls, same budgets. */
class BudgetController {
  public:
    BudgetController(const BudgetSettings& settings, std::uint64_t initialPoints);

    /** The points the next frame may draw. */
    std::uint64_t budget() const { return mBudget; }
    /** Frame `frame` drew `points` budgeted points, and its CPU side took cpuMs (call before its
     *  GPU time arrives; 0 when unknown). */
    void drew(std::uint64_t frame, std::uint64_t points, double cpuMs = 0.0);
    /** From the next drawn frame on, knownMs (>= 0) of each frame's time is the caller's to
     *  account for: the sum of all it owns (the effects a QualityController switches, at its
     *  estimate; meshes), taken out of those frames' measured times before the model sees them
     *  and out of the aim, so a switch moves the budget at once by what it frees or takes
     *  rather than looking like noise. */
    void setKnownMs(double knownMs);
    /** Frame `frame`'s GPU side took gpuMs; its frame time is the slower of that and its CPU
     *  time. Returns the new budget. Unknown frames (never drawn, or too old) and unusable GPU
     *  times are ignored. */
    std::uint64_t measured(std::uint64_t frame, double gpuMs);

    /** The model's ms per point (b); 0 before a measurement of a frame that drew points. */
    double costPerPointMs() const { return mCostMs; }
    /** The model's fixed ms per frame (a, >= 0). */
    double fixedMs() const { return mFixedMs; }
    /** What the model predicts a frame of these points takes, ms. */
    double predictMs(std::uint64_t points) const {
        return mFixedMs + mCostMs * static_cast<double>(points);
    }
    /** Standard deviation of the measured frame times around their prediction, ms. */
    double noiseMs() const;
    bool missed(double ms) const { return ms > mSettings.targetMs; }
    const BudgetSettings& settings() const { return mSettings; }

    /** Frames whose points are remembered while their times are awaited. */
    static constexpr std::size_t kHistory = 16;

  private:
    struct Drawn {
        std::uint64_t frame = 0;
        std::uint64_t points = 0;
        double cpuMs = 0.0;
        double knownMs = 0.0;
    };
    void fit();
    /** The budget from the model for the aim less the known time, grown at most maxGrowth. */
    void rebudget();

    BudgetSettings mSettings;
    std::uint64_t mBudget = 0;
    double mCostMs = 0.0;
    double mFixedMs = 0.0;
    bool mFitted = false;  ///< a measurement has been taken
    /** Weighted sums of the measurements (points in millions x, frame ms t): 1, x, t, x^2, x t. */
    double mS0 = 0.0, mSx = 0.0, mSt = 0.0, mSxx = 0.0, mSxt = 0.0;
    double mNoiseVar = 0.0;  ///< smoothed squared prediction error, ms^2
    double mKnownMs = 0.0;   ///< setKnownMs
    std::deque<Drawn> mHistory;
};

}  // namespace pcvr::render
