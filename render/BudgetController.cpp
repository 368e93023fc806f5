#include "render/BudgetController.h"

#include <algorithm>
#include <cmath>

namespace pcvr::render {

std::string validate(const BudgetSettings& s) {
    if (!(std::isfinite(s.targetMs) && s.targetMs > 0.0)) return "target_ms: must be positive";
    if (s.minPoints < 1) return "min_points: must be at least 1";
    if (s.maxPoints < s.minPoints) return "max_points: must be at least min_points";
    if (!(s.headroom > 0.0 && s.headroom <= 1.0)) return "headroom: must be within (0, 1]";
    if (!(s.smoothing > 0.0 && s.smoothing <= 1.0)) return "smoothing: must be within (0, 1]";
    if (!(std::isfinite(s.maxGrowth) && s.maxGrowth > 1.0)) return "max_growth: must exceed 1";
    if (!(std::isfinite(s.noiseMargin) && s.noiseMargin >= 0.0))
        return "noise_margin: must be 0 or more";
    return {};
}

BudgetController::BudgetController(const BudgetSettings& settings, std::uint64_t initialPoints)
    : mSettings(settings),
      mBudget(std::clamp(initialPoints, settings.minPoints, settings.maxPoints)) {}

void BudgetController::drew(std::uint64_t frame, std::uint64_t points, double cpuMs) {
    mHistory.push_back(
        {frame, points, std::isfinite(cpuMs) && cpuMs > 0.0 ? cpuMs : 0.0, mKnownMs});
    while (mHistory.size() > kHistory) mHistory.pop_front();
}

void BudgetController::setKnownMs(double knownMs) {
    const double known = std::isfinite(knownMs) && knownMs > 0.0 ? knownMs : 0.0;
    if (known == mKnownMs) return;
    mKnownMs = known;
    if (mFitted) rebudget();
}

double BudgetController::noiseMs() const {
    return std::sqrt(mNoiseVar);
}

namespace {

/** How firmly the estimate is held where the measurements do not tell a from b: a share of the
 *  measurements' weight (their points' spread beyond about a tenth of their mean decides). */
constexpr double kHold = 0.01;

}  // namespace

void BudgetController::fit() {
    // Weighted least squares of t = a + b x, held near the previous (a, b) by a small penalty
    // whose b term is scaled by the mean x, so both terms are in ms^2:
    //   [S0 + h      Sx         ] [a]   [St  + h a0       ]
    //   [Sx          Sxx + h m^2] [b] = [Sxt + h m^2 b0   ]
    const double a0 = mFixedMs, b0 = mCostMs * 1e6;
    const double mean = mSx / mS0;
    const double h = kHold * mS0, hm = h * mean * mean;
    const double m00 = mS0 + h, m01 = mSx, m11 = mSxx + hm;
    const double r0 = mSt + h * a0, r1 = mSxt + hm * b0;
    const double det = m00 * m11 - m01 * m01;
    double a = a0, b = b0;
    if (det > 0.0 && std::isfinite(det)) {
        a = (r0 * m11 - m01 * r1) / det;
        b = (m00 * r1 - m01 * r0) / det;
    }
    // Costs are never negative: a negative fixed cost is no fixed cost (b through the origin),
    // a slope at or below zero keeps the last one (a from the means).
    if (a < 0.0) {
        a = 0.0;
        b = mSxx > 0.0 ? mSxt / mSxx : b0;
    }
    if (!(b > 0.0)) {
        b = b0 > 0.0 ? b0 : 0.0;
        a = std::max(0.0, (mSt - b * mSx) / mS0);
    }
    mFixedMs = a;
    mCostMs = b / 1e6;
}

std::uint64_t BudgetController::measured(std::uint64_t frame, double gpuMs) {
    if (!(std::isfinite(gpuMs) && gpuMs > 0.0)) return mBudget;
    const auto it = std::find_if(mHistory.begin(), mHistory.end(),
                                 [&](const Drawn& d) { return d.frame == frame; });
    if (it == mHistory.end()) return mBudget;
    // The points' and the fixed cost's part of the frame: what the caller accounts for is not
    // the model's.
    const double ms = std::max(0.0, std::max(gpuMs, it->cpuMs) - it->knownMs);
    const double x = static_cast<double>(it->points) / 1e6;
    // How far the frame was from what the model predicted for its points: the machine's noise
    // (other processes, clocks), which the aim keeps clear of.
    if (mFitted && mCostMs > 0.0) {
        const double error = ms - predictMs(it->points);
        mNoiseVar = (1.0 - 0.2) * mNoiseVar + 0.2 * error * error;
    }
    // Older frames are of no further use once a newer one has been measured.
    mHistory.erase(mHistory.begin(), it + 1);
    const double keep = 1.0 - mSettings.smoothing;
    mS0 = keep * mS0 + 1.0;
    mSx = keep * mSx + x;
    mSt = keep * mSt + ms;
    mSxx = keep * mSxx + x * x;
    mSxt = keep * mSxt + x * ms;
    if (!mFitted) {
        // The first measurement cannot tell a from b: all of it is the points' (a frame of no
        // points: all of it fixed).
        mFixedMs = x > 0.0 ? 0.0 : ms;
        mCostMs = x > 0.0 ? ms / static_cast<double>(it->points) : 0.0;
        mFitted = true;
    } else {
        fit();
    }
    rebudget();
    return mBudget;
}

void BudgetController::rebudget() {
    const double aim = std::max(0.5 * mSettings.targetMs, mSettings.headroom * mSettings.targetMs -
                                                              mSettings.noiseMargin * noiseMs()) -
                       mKnownMs;
    const double grown = static_cast<double>(mBudget) * mSettings.maxGrowth;
    // No cost per point known yet (nothing drawn so far): grow until frames draw.
    const double fits = aim <= mFixedMs ? 0.0 : mCostMs > 0.0 ? (aim - mFixedMs) / mCostMs : grown;
    const double next = std::min(fits, grown);
    const double lo = static_cast<double>(mSettings.minPoints);
    const double hi = static_cast<double>(mSettings.maxPoints);
    mBudget = static_cast<std::uint64_t>(std::clamp(next, lo, hi));
}

}  // namespace pcvr::render
