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

}  // namespace pcvr
