#include "hmd/SimulatedHmd.h"

#include "hmd/HiddenArea.h"
#include "hmd/detail/Random.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace pcvr::hmd {
namespace {

constexpr int kDevices = 3;  // head, left, right

TrackedPose& device(TraceSample& s, int d) {
    return d == 0 ? s.head : s.controllers[d - 1];
}
const TrackedPose& device(const TraceSample& s, int d) {
    return d == 0 ? s.head : s.controllers[d - 1];
}

/** The rotation whose axis and angle (radians) are the vector r. */
glm::dquat rotationVector(const glm::dvec3& r) {
    const double angle = glm::length(r);
    if (angle < 1e-300) return glm::dquat(1.0, 0.0, 0.0, 0.0);
    return glm::angleAxis(angle, r / angle);
}

/** Constant-velocity extrapolation of `now` by k times the motion from `before` to `now`. */
void extrapolate(TrackedPose& now, const TrackedPose& before, double k) {
    if (!now.valid || !before.valid) return;
    now.pose.position += (now.pose.position - before.pose.position) * k;
    glm::dquat step = now.pose.orientation * glm::inverse(before.pose.orientation);
    if (step.w < 0.0) step = -step;  // the short way round
    const double angle = 2.0 * std::acos(std::clamp(step.w, -1.0, 1.0));
    const double sinHalf = std::sqrt(std::max(0.0, 1.0 - step.w * step.w));
    if (sinHalf < 1e-12) return;
    const glm::dvec3 axis = glm::dvec3(step.x, step.y, step.z) / sinHalf;
    now.pose.orientation = glm::normalize(glm::angleAxis(angle * k, axis) * now.pose.orientation);
}

bool listed(const std::vector<std::int64_t>& frames, std::int64_t f) {
    return std::find(frames.begin(), frames.end(), f) != frames.end();
}

}  // namespace

/** What the effects remember from frame to frame. */
struct SimulatedHmd::EffectState {
    EffectsConfig config;
    std::int64_t nextSlot = 0;
    std::int64_t reprojected = 0;
    TimeNs lastTimeNs = 0;
    bool tremorStarted = false;
    std::array<glm::dvec3, kDevices> tremorPosition{};
    std::array<glm::dvec3, kDevices> tremorRotation{};
    std::array<TimeNs, kDevices> lostUntilNs{};
    std::array<Pose, kDevices> lastValid{};
    std::array<bool, kDevices> hadValid{};
};

SimulatedHmd::SimulatedHmd(HmdProfile profile, Trace trace, std::int64_t frameLimit,
                           const EffectsConfig& effects)
    : mProfile(std::move(profile)), mTrace(std::move(trace)), mFrameLimit(frameLimit) {
    assert(!mTrace.samples.empty());
    if (effects.hiddenArea)
        for (EyeInfo& e : mProfile.eyes)
            e.hiddenArea =
                lensHiddenArea(e.fov, effects.hiddenArea->radius.value_or(mProfile.lensRadius),
                               effects.hiddenArea->segments);
    if (!effects.posesIdeal()) {
        mFx = std::make_unique<EffectState>();
        mFx->config = effects;
        mFx->lostUntilNs.fill(mTrace.startNs());
    }
}

SimulatedHmd::~SimulatedHmd() = default;

TimeNs SimulatedHmd::frameTimeNs(std::int64_t frame) const {
    if (mTrace.timing == TraceTiming::Samples) {
        const auto i = static_cast<std::size_t>(std::clamp<std::int64_t>(
            frame, 0, static_cast<std::int64_t>(mTrace.samples.size()) - 1));
        return mTrace.samples[i].tNs;
    }
    // From the frame index each time, so that rounding never accumulates.
    return mTrace.startNs() +
           static_cast<TimeNs>(std::llround(static_cast<double>(frame) * 1e9 / mProfile.refreshHz));
}

std::int64_t SimulatedHmd::slotCount() const {
    if (mTrace.timing == TraceTiming::Samples)
        return static_cast<std::int64_t>(mTrace.samples.size());
    const double span = static_cast<double>(mTrace.endNs() - mTrace.startNs());
    return static_cast<std::int64_t>(std::floor(span * mProfile.refreshHz / 1e9 + 1e-9)) + 1;
}

std::int64_t SimulatedHmd::frameCount() const {
    std::int64_t n = slotCount();
    if (mFrameLimit > 0) n = std::min(n, mFrameLimit);
    return n;
}

bool SimulatedHmd::waitFrame(FrameInput& out) {
    if (mFx) return waitFrameWithEffects(out);
    if (mNextFrame >= frameCount()) return false;
    const TimeNs t = frameTimeNs(mNextFrame);
    const TraceSample s = sampleAt(mTrace, t);
    out.frameIndex = mNextFrame;
    out.displayTimeNs = t;
    out.latePeriods = 0;
    out.dropped = false;
    out.reprojectedRefreshes = 0;
    out.head = s.head;
    out.controllers = s.controllers;
    out.buttons = s.buttons;
    out.desktop = s.desktop;
    ++mNextFrame;
    return true;
}

bool SimulatedHmd::waitFrameWithEffects(FrameInput& out) {
    EffectState& fx = *mFx;
    const EffectsConfig& cfg = fx.config;
    const std::int64_t frame = mNextFrame;
    if (mFrameLimit > 0 && frame >= mFrameLimit) return false;
    const auto frameKey = static_cast<std::uint64_t>(frame);
    const double periodS = 1.0 / mProfile.refreshHz;

    // When the frame is displayed.
    int late = 0;
    bool dropped = false;
    if (cfg.frameTiming) {
        const FrameTimingEffect& e = *cfg.frameTiming;
        if (listed(e.lateAt, frame)) late = 1;
        if (listed(e.dropAt, frame)) dropped = true;
        const double u = detail::uniform01(e.seed, 0, frameKey, 0);
        if (u < e.lateProbability) {
            const double v = detail::uniform01(e.seed, 0, frameKey, 1);
            late = std::max(
                late, 1 + std::min(e.maxLatePeriods - 1, static_cast<int>(v * e.maxLatePeriods)));
        } else if (u < e.lateProbability + e.dropProbability) {
            dropped = true;
        }
    }
    const std::int64_t slot = fx.nextSlot + late;
    if (slot >= slotCount()) return false;
    const TimeNs t = frameTimeNs(slot);
    fx.nextSlot = slot + 1;
    fx.reprojected += late + (dropped ? 1 : 0);

    // What the tracker knows at that time: the pose `latency` old, predicted forward.
    TraceSample s;
    if (cfg.latency) {
        const LatencyEffect& e = *cfg.latency;
        const TimeNs seen = t - e.latencyNs;
        s = sampleAt(mTrace, seen);
        if (e.prediction == Prediction::ConstantVelocity && e.latencyNs > 0) {
            const TimeNs window = e.velocityWindowNs > 0
                                      ? e.velocityWindowNs
                                      : static_cast<TimeNs>(std::llround(periodS * 1e9));
            const TraceSample before = sampleAt(mTrace, seen - window);
            const double k = static_cast<double>(e.latencyNs) / static_cast<double>(window);
            for (int d = 0; d < kDevices; ++d) extrapolate(device(s, d), device(before, d), k);
        }
    } else {
        s = sampleAt(mTrace, t);
    }

    // Jitter and tremor.
    if (cfg.jitter) {
        const JitterEffect& e = *cfg.jitter;
        const double dtS = fx.tremorStarted ? static_cast<double>(t - fx.lastTimeNs) * 1e-9 : 0.0;
        for (int d = 0; d < kDevices; ++d) {
            const std::optional<NoiseParams>& p = d == 0 ? e.head : e.controllers;
            if (!p) continue;
            const auto g = [&](std::uint64_t stream, std::uint64_t c) {
                return detail::gaussian(e.seed, stream + static_cast<std::uint64_t>(d), frameKey,
                                        c);
            };
            // Ornstein-Uhlenbeck: exact discretisation for any frame interval; it starts in its
            // stationary distribution so the first frames are no stiller than the rest.
            const double a = fx.tremorStarted ? std::exp(-dtS / p->tremorTimeS) : 0.0;
            const double b = std::sqrt(1.0 - a * a);
            const double rotStd = glm::radians(p->tremorStdDeg);
            for (int c = 0; c < 3; ++c) {
                fx.tremorPosition[d][c] = a * fx.tremorPosition[d][c] + b * p->tremorStdM * g(8, c);
                fx.tremorRotation[d][c] = a * fx.tremorRotation[d][c] + b * rotStd * g(8, 3 + c);
            }
            TrackedPose& pose = device(s, d);
            if (!pose.valid) continue;
            const double jitRot = glm::radians(p->orientationStdDeg);
            const glm::dvec3 dp{g(0, 0), g(0, 1), g(0, 2)};
            const glm::dvec3 dr{g(0, 3), g(0, 4), g(0, 5)};
            pose.pose.position += dp * p->positionStdM + fx.tremorPosition[d];
            pose.pose.orientation = glm::normalize(
                rotationVector(dr * jitRot + fx.tremorRotation[d]) * pose.pose.orientation);
        }
        fx.tremorStarted = true;
    }

    // Tracking loss: the runtime keeps reporting the last pose it had, flagged invalid.
    if (cfg.trackingLoss) {
        const TrackingLossEffect& e = *cfg.trackingLoss;
        const TimeNs sinceStart = t - mTrace.startNs();
        for (int d = 0; d < kDevices; ++d) {
            const unsigned bit = 1u << d;
            bool lost = false;
            for (const LossInterval& iv : e.intervals)
                lost =
                    lost || ((iv.devices & bit) && sinceStart >= iv.fromNs && sinceStart < iv.toNs);
            if (e.random && (e.random->devices & bit)) {
                if (t >= fx.lostUntilNs[d] &&
                    detail::uniform01(e.seed, static_cast<std::uint64_t>(d), frameKey, 0) <
                        e.random->ratePerS * periodS)
                    fx.lostUntilNs[d] =
                        t + static_cast<TimeNs>(std::llround(e.random->durationS * 1e9));
                lost = lost || t < fx.lostUntilNs[d];
            }
            TrackedPose& pose = device(s, d);
            if (lost && pose.valid) {
                pose.valid = false;
                if (fx.hadValid[d]) pose.pose = fx.lastValid[d];
            } else if (pose.valid) {
                fx.lastValid[d] = pose.pose;
                fx.hadValid[d] = true;
            }
        }
    }

    fx.lastTimeNs = t;
    out.frameIndex = frame;
    out.displayTimeNs = t;
    out.latePeriods = late;
    out.dropped = dropped;
    out.reprojectedRefreshes = fx.reprojected;
    out.head = s.head;
    out.controllers = s.controllers;
    out.buttons = s.buttons;
    out.desktop = s.desktop;
    ++mNextFrame;
    return true;
}

}  // namespace pcvr::hmd
