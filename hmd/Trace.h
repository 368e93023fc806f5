#pragma once
// Controller traces: what a headset reported over time, recorded live or written by hand.
// The file format is documented in docs/trace.md.

#include "hmd/Hmd.h"

#include <filesystem>
#include <nlohmann/json.hpp>

namespace pcvr::hmd {

/** One sample: the tracking-space state at time tNs. */
struct TraceSample {
    TimeNs tNs = 0;
    TrackedPose head;
    std::array<TrackedPose, 2> controllers;
    std::array<ControllerState, 2> buttons;
    DesktopInput desktop;
};

/** When a simulated headset displays its frames. */
enum class TraceTiming {
    Refresh,  ///< at the headset's refresh rate from the first sample, sampling in between
    Samples,  ///< one frame per sample, at the sample's time (recordings of live sessions)
};

/** A whole trace; samples are strictly increasing in time. */
struct Trace {
    static constexpr int kVersion = 1;
    std::string profile;  ///< headset profile the trace asks for ("vive"...); may be empty
    TraceTiming timing = TraceTiming::Refresh;
    nlohmann::json effects;  ///< simulated-hardware effects the trace calls for; null if none
    std::vector<TraceSample> samples;

    TimeNs startNs() const { return samples.empty() ? 0 : samples.front().tNs; }
    TimeNs endNs() const { return samples.empty() ? 0 : samples.back().tNs; }
};

/** Quaternions whose norm differs from 1 by more than this are rejected; within it they are
 *  renormalised. */
inline constexpr double kQuaternionNormTolerance = 1e-3;

/** Parses a trace: its samples, or its "script" lines expanded (hmd/Script.h) at rate_hz, else
 *  the profile's refresh rate, else 90 Hz. Errors name the file and the sample ("sample 12: t_ns
 *  not increasing") or the script line ("line 3: unknown command"). */
Result<Trace> parseTrace(const nlohmann::json& doc, const std::string& fileName);
/** Reads and parses a trace file: JSON (with samples or a script), or a .pcvrscript text. */
Result<Trace> loadTrace(const std::filesystem::path& file);
/** One sample as JSON, full double precision (what a trace's samples array holds). */
nlohmann::json sampleToJson(const TraceSample& sample);
/** The trace's header (format, version, profile, effects, timing) without samples. */
nlohmann::json traceHeaderJson(const Trace& trace);
/** The trace as JSON, full double precision; parseTrace(traceToJson(t)) == t. */
nlohmann::json traceToJson(const Trace& trace);
/** Writes a trace crash-safe (temporary file, then rename). */
Status saveTrace(const std::filesystem::path& file, const Trace& trace);

/** The state at time t: positions interpolated linearly and orientations by slerp between the two
 *  samples around t, buttons and validity from the latest sample at or before t; clamped to the
 *  first and last sample outside the trace. The trace must not be empty. */
TraceSample sampleAt(const Trace& trace, TimeNs t);

}  // namespace pcvr::hmd
