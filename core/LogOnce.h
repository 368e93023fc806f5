#pragma once
// Messages said once per process: what is said about a file (its CRS, its units) is said once,
// however often a command opens it.

#include "core/Log.h"

#include <string_view>

namespace pcvr {

/** Logs message at level the first time this process is given it, and drops it after: a file
 *  opened several times by one command (its header, a pass, the store cache) says each of its
 *  warnings once. Messages name their file, so equal text means the same file (thread-safe). */
void logOnce(LogLevel level, std::string_view message);
inline void logWarnOnce(std::string_view m) {
    logOnce(LogLevel::Warn, m);
}

}  // namespace pcvr
