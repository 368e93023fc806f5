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

/** Models a frame's time as cost-per-point times its points, smoothed over measurements, and
 *  sets the budget to what fits headroom * target. With t = a + b * points the budget converges
 *  to the points where t = headroom * target (monotonically, while a fixed cost a is below
 *  it), less a margin for the noise the measurements show; it never leaves
 *  [minPoints, maxPoints]. Measurements name the frame they measure, so a
 *  late GPU result is paired with the points that frame drew. Zero, negative, NaN or missing
 *  times change nothing. Deterministic: same calls, same budgets. */
class BudgetController {
  public:
    BudgetController(const BudgetSettings& settings, std::uint64_t initialPoints);

    /** The points the next frame may draw. */
    std::uint64_t budget() const { return mBudget; }
    /** Frame `frame` drew `points` budgeted points, and its CPU side took cpuMs (call before its
     *  GPU time arrives; 0 when unknown). */
    void drew(std::uint64_t frame, std::uint64_t points, double cpuMs = 0.0);
    /** Frame `frame`'s GPU side took gpuMs; its frame time is the slower of that and its CPU
     *  time. Returns the new budget. Unknown frames (never drawn, or too old) and unusable GPU
     *  times are ignored. */
    std::uint64_t measured(std::uint64_t frame, double gpuMs);

    /** Smoothed ms per point; 0 before the first usable measurement. */
    double costPerPointMs() const { return mCostMs; }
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
    };
    BudgetSettings mSettings;
    std::uint64_t mBudget = 0;
    double mCostMs = 0.0;
    double mNoiseVar = 0.0;  ///< smoothed squared prediction error, ms^2
    std::deque<Drawn> mHistory;
};

}  // namespace pcvr::render
