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
    mHistory.push_back({frame, points, std::isfinite(cpuMs) && cpuMs > 0.0 ? cpuMs : 0.0});
    while (mHistory.size() > kHistory) mHistory.pop_front();
}

double BudgetController::noiseMs() const {
    return std::sqrt(mNoiseVar);
}

std::uint64_t BudgetController::measured(std::uint64_t frame, double gpuMs) {
    if (!(std::isfinite(gpuMs) && gpuMs > 0.0)) return mBudget;
    const auto it = std::find_if(mHistory.begin(), mHistory.end(),
                                 [&](const Drawn& d) { return d.frame == frame; });
    if (it == mHistory.end() || it->points == 0) return mBudget;
    const double ms = std::max(gpuMs, it->cpuMs);
    const double cost = ms / static_cast<double>(it->points);
    // How far the frame was from what the model predicted for its points: the machine's noise
    // (other processes, clocks), which the aim keeps clear of.
    if (mCostMs > 0.0) {
        const double error = ms - mCostMs * static_cast<double>(it->points);
        mNoiseVar = (1.0 - 0.2) * mNoiseVar + 0.2 * error * error;
    }
    // Older frames are of no further use once a newer one has been measured.
    mHistory.erase(mHistory.begin(), it + 1);
    mCostMs =
        mCostMs > 0.0 ? (1.0 - mSettings.smoothing) * mCostMs + mSettings.smoothing * cost : cost;
    const double aim = std::max(0.5 * mSettings.targetMs, mSettings.headroom * mSettings.targetMs -
                                                              mSettings.noiseMargin * noiseMs());
    const double fits = aim / mCostMs;
    const double grown = static_cast<double>(mBudget) * mSettings.maxGrowth;
    const double next = std::min(fits, grown);
    const double lo = static_cast<double>(mSettings.minPoints);
    const double hi = static_cast<double>(mSettings.maxPoints);
    mBudget = static_cast<std::uint64_t>(std::clamp(next, lo, hi));
    return mBudget;
}

}  // namespace pcvr::render
