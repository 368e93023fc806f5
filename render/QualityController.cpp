#include "render/QualityController.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace pcvr::render {

std::string validate(const QualitySettings& s) {
    if (!(std::isfinite(s.targetMs) && s.targetMs > 0.0)) return "target_ms: must be positive";
    if (!(s.dropShare > 0.0 && s.dropShare <= 1.0)) return "drop_share: must be within (0, 1]";
    if (!(s.raiseShare > 0.0 && s.raiseShare < s.dropShare))
        return "raise_share: must be positive and below drop_share";
    if (s.minIntervalNs <= 0) return "min_interval_ns: must be positive";
    if (!(s.smoothing > 0.0 && s.smoothing <= 1.0)) return "smoothing: must be within (0, 1]";
    if (!(std::isfinite(s.noiseMargin) && s.noiseMargin >= 0.0))
        return "noise_margin: must be 0 or more";
    if (!(s.probeShare >= 0.0 && s.probeShare < s.raiseShare))
        return "probe_share: must be 0 or more and below raise_share";
    if (s.settleFrames < 1) return "settle_frames: must be at least 1";
    if (s.bounceNs < 0) return "bounce_ns: must be 0 or more";
    if (s.maxWaitNs < s.minIntervalNs) return "max_wait_ns: must be at least min_interval_ns";
    return {};
}

namespace {

/** The budget bound more than this share of the level's frames: drop. */
constexpr double kBoundToDrop = 0.5;
/** ... at most this share: a raise may be considered. */
constexpr double kBoundToRaise = 0.2;

}  // namespace

QualityController::QualityController(const QualitySettings& settings,
                                     std::vector<QualityStep> steps)
    : mSettings(settings), mSteps(std::move(steps)), mRaiseWaitNs(settings.minIntervalNs) {
    mOrder.resize(mSteps.size());
    std::iota(mOrder.begin(), mOrder.end(), std::size_t{0});
    const auto perMs = [&](std::size_t i) {
        return mSteps[i].gain / std::max(mSteps[i].costMs, 1e-6);
    };
    std::stable_sort(mOrder.begin(), mOrder.end(),
                     [&](std::size_t a, std::size_t b) { return perMs(a) > perMs(b); });
    mMeasuredMs.resize(mSteps.size());
}

double QualityController::costMs(std::size_t step) const {
    // Not measured yet: the given figure, scaled by how this machine compares with the one
    // that gave it (the steps measured so far).
    return mMeasuredMs.at(step).value_or(std::max(0.0, mSteps[step].costMs) * mMachineFactor);
}

double QualityController::onCostMs() const {
    double sum = 0.0;
    for (std::size_t i = 0; i < mLevel; ++i) sum += costMs(mOrder[i]);
    return sum;
}

bool QualityController::isOn(std::size_t step) const {
    const auto at = std::find(mOrder.begin(), mOrder.end(), step);
    return at != mOrder.end() && static_cast<std::size_t>(at - mOrder.begin()) < mLevel;
}

double QualityController::noiseMs() const {
    return std::sqrt(mVarMs);
}

void QualityController::drew(std::uint64_t frame, std::uint64_t points, double cpuMs) {
    mHistory.push_back({frame, points, std::isfinite(cpuMs) && cpuMs > 0.0 ? cpuMs : 0.0, mLevel});
    while (mHistory.size() > kHistory) mHistory.pop_front();
}

void QualityController::change(std::size_t level, TimeNs nowNs) {
    const bool raise = level > mLevel;
    const std::size_t step = mOrder[raise ? mLevel : level];
    if (raise) {
        mRaisedNs = nowNs;
    } else {
        // A step that did not last after being switched on: wait longer before the next try,
        // so a level at the edge of what fits does not flicker.
        const bool bounced = mRaisedNs && nowNs - *mRaisedNs < mSettings.bounceNs;
        mRaiseWaitNs =
            bounced ? std::min(2 * mRaiseWaitNs, mSettings.maxWaitNs) : mSettings.minIntervalNs;
        mRaisedNs.reset();
    }
    mPending = Pending{step, raise, mMeanMs, mMeanPoints, mMsPerPoint};
    mLevel = level;
    mLastChangeNs = nowNs;
    mCount = 0;
}

bool QualityController::measured(std::uint64_t frame, double gpuMs, TimeNs nowNs,
                                 const PointPressure& pressure) {
    if (!(std::isfinite(gpuMs) && gpuMs > 0.0)) return false;
    const auto it = std::find_if(mHistory.begin(), mHistory.end(),
                                 [&](const Drawn& d) { return d.frame == frame; });
    if (it == mHistory.end()) return false;
    const Drawn drawn = *it;
    mHistory.erase(mHistory.begin(), it + 1);
    // Frames drawn before the last change say nothing about the current level.
    if (drawn.level != mLevel) return false;
    const double ms = std::max(gpuMs, drawn.cpuMs);
    mMsPerPoint =
        std::isfinite(pressure.msPerPoint) && pressure.msPerPoint > 0.0 ? pressure.msPerPoint : 0.0;
    const auto points = static_cast<double>(drawn.points);
    const double bound = pressure.budgetBound ? 1.0 : 0.0;
    const double w = mSettings.smoothing;
    if (mCount == 0) {
        // The noise is the machine's and carries over from level to level; the rest is the
        // level's own.
        mMeanMs = ms;
        mMeanPoints = points;
        mBoundShare = bound;
    } else {
        const double error = ms - mMeanMs;
        mVarMs = (1.0 - w) * mVarMs + w * error * error;
        mMeanMs = (1.0 - w) * mMeanMs + w * ms;
        mMeanPoints = (1.0 - w) * mMeanPoints + w * points;
        mBoundShare = (1.0 - w) * mBoundShare + w * bound;
    }
    ++mCount;
    if (mCount < mSettings.settleFrames) return false;
    if (mPending) {
        // The settled frames after a switch against those before it: what the step costs, less
        // the points the budget added or removed meanwhile, priced as the budget priced them
        // before the switch (the budget's model takes part of the step into its own since).
        const double delta =
            mMeanMs - mPending->ms - mPending->msPerPoint * (mMeanPoints - mPending->points);
        const double cost = std::max(0.0, mPending->raised ? delta : -delta);
        mMeasuredMs[mPending->step] = cost;
        // A cost lost in the noise says little of the machine: the factor stays within 1e-3..1e3.
        if (mSteps[mPending->step].costMs > 0.0)
            mMachineFactor = std::clamp(cost / mSteps[mPending->step].costMs, 1e-3, 1e3);
        mPending.reset();
    }
    if (mLastChangeNs && nowNs - *mLastChangeNs < mSettings.minIntervalNs) return false;
    const double target = mSettings.targetMs;
    if (mLevel > 0 && (mMeanMs > mSettings.dropShare * target || mBoundShare > kBoundToDrop)) {
        change(mLevel - 1, nowNs);
        return true;
    }
    if (mLevel < mSteps.size() && mBoundShare <= kBoundToRaise &&
        (!mLastChangeNs || nowNs - *mLastChangeNs >= mRaiseWaitNs)) {
        const double predicted =
            mMeanMs + costMs(mOrder[mLevel]) + mSettings.noiseMargin * noiseMs();
        // Nothing measured yet and much room: the first step is tried whatever its given cost,
        // which may be another machine's (the profile's llvmpipe figures on a GPU).
        const bool probe =
            std::none_of(mMeasuredMs.begin(), mMeasuredMs.end(),
                         [](const std::optional<double>& m) { return m.has_value(); }) &&
            mMeanMs <= mSettings.probeShare * target;
        if (predicted <= mSettings.raiseShare * target || probe) {
            change(mLevel + 1, nowNs);
            return true;
        }
    }
    return false;
}

}  // namespace pcvr::render
