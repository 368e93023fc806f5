#pragma once
#include <string_view>

namespace pcvr {

enum class LogLevel { Debug, Info, Warn, Error, Quiet };

/** Messages below this level are dropped. Default Info. Not thread-safe to change while logging. */
void setLogLevel(LogLevel level);
LogLevel logLevel();

/** Writes "pcvr: <level>: message" to stderr (thread-safe, one line per call). */
void logMessage(LogLevel level, std::string_view message);
inline void logDebug(std::string_view m) {
    logMessage(LogLevel::Debug, m);
}
inline void logInfo(std::string_view m) {
    logMessage(LogLevel::Info, m);
}
inline void logWarn(std::string_view m) {
    logMessage(LogLevel::Warn, m);
}
inline void logError(std::string_view m) {
    logMessage(LogLevel::Error, m);
}

/** Logs message at level the first time this process is given it, and drops it after: a file
 *  opened several times by one command (its header, a pass, the store cache) says each of its
 *  warnings once. Messages name their file, so equal text means the same file (thread-safe). */
void logOnce(LogLevel level, std::string_view message);
inline void logWarnOnce(std::string_view m) {
    logOnce(LogLevel::Warn, m);
}

}  // namespace pcvr
