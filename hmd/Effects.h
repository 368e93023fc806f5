#pragma once
// Effects of real tracking hardware for the simulated headset: jitter and tremor, tracking loss,
// motion-to-photon latency with prediction error, late and dropped frames, the lens's visible
// area. Each is off unless a scene (hmd.effects) or a trace header (effects) asks for it, each is
// seeded, and the same seed gives the same frames. The JSON is documented in docs/trace.md.

#include "core/Math.h"
#include "core/Result.h"

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace pcvr::hmd {

/** Tracking noise on one kind of device. White jitter is drawn anew every frame; the tremor is a
 *  slow, mean-reverting random walk (Ornstein-Uhlenbeck) that hands show when they try to hold
 *  still. Standard deviations are per axis. */
struct NoiseParams {
    double positionStdM = 0.0;       ///< white jitter of each position component, metres
    double orientationStdDeg = 0.0;  ///< white jitter of each rotation-vector component, degrees
    double tremorStdM = 0.0;         ///< stationary std-dev of the positional wander, metres
    double tremorStdDeg = 0.0;       ///< stationary std-dev of the angular wander, degrees
    double tremorTimeS = 0.5;        ///< correlation time of the wander, seconds (> 0)
};

/** Which tracked devices an effect applies to (bit mask). */
enum DeviceMask : unsigned { kHeadDevice = 1u, kLeftDevice = 2u, kRightDevice = 4u };

struct JitterEffect {
    std::uint64_t seed = 0;
    std::optional<NoiseParams> head;
    std::optional<NoiseParams> controllers;  ///< both hands, drawn independently
};

/** Poses of the masked devices are invalid for display times in [fromNs, toNs), measured from
 *  the trace's first sample. */
struct LossInterval {
    unsigned devices = 0;
    TimeNs fromNs = 0;
    TimeNs toNs = 0;
};

/** Random losses: each frame a tracked device starts losing tracking with probability
 *  ratePerS * frame period, and stays lost for durationS. */
struct RandomLoss {
    unsigned devices = 0;
    double ratePerS = 0.0;
    double durationS = 0.0;
};

struct TrackingLossEffect {
    std::uint64_t seed = 0;
    std::vector<LossInterval> intervals;
    std::optional<RandomLoss> random;
};

enum class Prediction {
    None,              ///< deliver the pose as it was latency ago (pure lag)
    ConstantVelocity,  ///< extrapolate from the last two tracker samples (what runtimes do)
};

/** The tracker's newest sample is latencyNs old when a frame is displayed; the runtime predicts
 *  the display-time pose from it, so prediction error appears whenever the motion is not
 *  constant-velocity. Buttons lag by the same latency. */
struct LatencyEffect {
    TimeNs latencyNs = 0;
    Prediction prediction = Prediction::ConstantVelocity;
    TimeNs velocityWindowNs = 0;  ///< baseline of the velocity estimate; 0: one refresh period
};

/** Frames the application delivers too late: a late frame is displayed whole refresh periods
 *  after its slot (the compositor reprojects the previous frame meanwhile) and the cadence
 *  continues from there; a dropped frame is never displayed (its slot shows the previous frame
 *  reprojected). Listed frames are late by one period / dropped for sure; the probabilities add
 *  seeded random ones. */
struct FrameTimingEffect {
    std::uint64_t seed = 0;
    double lateProbability = 0.0;
    double dropProbability = 0.0;
    int maxLatePeriods = 1;  ///< a random late frame slips 1..maxLatePeriods periods
    std::vector<std::int64_t> lateAt;
    std::vector<std::int64_t> dropAt;
};

/** The lens's visible area: an ellipse around the optical axis of each eye, radii as fractions
 *  of the viewport's width and height; everything outside it becomes the hidden-area mesh. */
struct HiddenAreaEffect {
    std::optional<glm::dvec2> radius;  ///< unset: the profile's lens radius
    int segments = 64;                 ///< polygon segments of the ellipse (>= 8)
};

/** Every effect a simulated headset applies; all absent: the ideal headset. */
struct EffectsConfig {
    std::optional<JitterEffect> jitter;
    std::optional<TrackingLossEffect> trackingLoss;
    std::optional<LatencyEffect> latency;
    std::optional<FrameTimingEffect> frameTiming;
    std::optional<HiddenAreaEffect> hiddenArea;

    /** True when no pose or timing effect is asked for (the hidden area changes no pose). */
    bool posesIdeal() const { return !jitter && !trackingLoss && !latency && !frameTiming; }
    bool empty() const { return posesIdeal() && !hiddenArea; }
};

/** Parses an effects object; null gives the empty config. Unknown keys are errors (a typo must
 *  not silently switch an effect off). Errors read `file: effects.jitter.head: what`. */
Result<EffectsConfig> parseEffects(const nlohmann::json& effects, const std::string& file);

/** The effects of a trace header and a scene together: each is validated against its own file,
 *  then the scene's keys replace the trace's (JSON merge patch). */
Result<EffectsConfig> resolveEffects(const nlohmann::json& traceEffects,
                                     const std::string& traceFile,
                                     const nlohmann::json& sceneEffects,
                                     const std::string& sceneFile);

}  // namespace pcvr::hmd
