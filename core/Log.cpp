#include "core/Log.h"
#include "core/LogOnce.h"

#include <cstdio>
#include <mutex>
#include <set>
#include <string>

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

void logOnce(LogLevel level, std::string_view message) {
    static std::mutex mutex;
    static std::set<std::string, std::less<>> said;
    {
        std::lock_guard lock(mutex);
        if (said.find(message) != said.end()) return;
        said.emplace(message);
    }
    logMessage(level, message);
}

}  // namespace pcvr
