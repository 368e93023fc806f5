#include "core/Log.h"

#include <cstdio>
#include <mutex>

namespace pcvr {
namespace {
LogLevel gLevel = LogLevel::Info;
std::mutex gMutex;
}  // namespace

void setLogLevel(LogLevel level) {
    gLevel = level;
}
LogLevel logLevel() {
    return gLevel;
}

void logMessage(LogLevel level, std::string_view message) {
    if (level < gLevel) return;
    static const char* kNames[] = {"debug", "info", "warning", "error", ""};
    std::lock_guard lock(gMutex);
    std::fprintf(stderr, "pcvr: %s: %.*s\n", kNames[static_cast<int>(level)],
                 static_cast<int>(message.size()), message.data());
}

}  // namespace pcvr
