#include "tests/support/XServer.h"

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <thread>

extern char** environ;

namespace pcvr::test {
namespace {

class Xvfb {
  public:
    Xvfb() {
        if (const char* d = std::getenv("DISPLAY"); d && *d) {
            mOk = true;
            return;
        }
        const int number = 90 + static_cast<int>(::getpid() % 100);
        const std::string name = ":" + std::to_string(number);
        const char* argv[] = {"Xvfb",        name.c_str(), "-screen", "0",
                              "1280x800x24", "-nolisten",  "tcp",     nullptr};
        if (posix_spawnp(&mPid, "Xvfb", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) {
            mPid = 0;
            mWhy = "no DISPLAY and Xvfb cannot be started (install xvfb)";
            return;
        }
        const std::filesystem::path socket = "/tmp/.X11-unix/X" + std::to_string(number);
        for (int i = 0; i < 100 && !std::filesystem::exists(socket); ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        mOk = std::filesystem::exists(socket);
        if (!mOk) {
            mWhy = "Xvfb " + name + " did not come up";
            return;
        }
        ::setenv("DISPLAY", name.c_str(), 1);
    }
    ~Xvfb() {
        if (mPid > 0) {
            ::kill(mPid, SIGTERM);
            ::waitpid(mPid, nullptr, 0);
        }
    }
    pid_t mPid = 0;
    bool mOk = false;
    std::string mWhy;
};

}  // namespace

bool ensureXDisplay(std::string& why) {
    static Xvfb server;
    why = server.mWhy;
    return server.mOk;
}

}  // namespace pcvr::test
