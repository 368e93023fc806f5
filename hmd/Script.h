#pragma once
// Trace scripts: a few lines of waypoints ("walk to 0 1.7 -3 in 2 s", "press right trigger 0.6
// for 2 s") that expand to a trace sampled at a fixed rate. The language is documented in
// docs/trace.md; a script is a .pcvrscript text file or the "script" array of a JSON trace.

#include "hmd/Trace.h"

#include <span>
#include <string>
#include <vector>

namespace pcvr::hmd {

/** Scripts longer than this (in seconds of trace) are rejected before any sample is made. */
inline constexpr double kMaxScriptSeconds = 24.0 * 3600.0;
/** Scripts that would expand to more samples than this are rejected before expanding. */
inline constexpr std::int64_t kMaxScriptSamples = 4'000'000;

/** Expands script lines to a trace sampled at rateHz (> 0) unless a `rate` line says otherwise;
 *  samples run from t = 0 to the end of the last command. Blank lines and `#` comments are
 *  skipped. Errors name the 1-based line: `walk.pcvrscript: line 3: unknown command 'wlak'`. */
Result<Trace> expandScript(std::span<const std::string> lines, const std::string& file,
                           double rateHz);

/** expandScript over a whole text, split at newlines. */
Result<Trace> parseScriptText(const std::string& text, const std::string& file, double rateHz);

/** Reads a .pcvrscript file; the rate is the `rate` line's, else that of the `profile` line's
 *  headset, else 90 Hz. */
Result<Trace> loadScript(const std::filesystem::path& file);

}  // namespace pcvr::hmd
