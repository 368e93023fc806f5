#include "tests/support/XServer.h"

#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>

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
        // Xvfb picks a free display itself and writes its number to the pipe once it accepts
        // connections: no clash with another test binary's server, no polling for a socket.
        int fds[2];
        if (::pipe(fds) != 0) {
            mWhy = "cannot make a pipe for Xvfb";
            return;
        }
        const std::string writeFd = std::to_string(fds[1]);
        const char* argv[] = {"Xvfb",        "-displayfd", writeFd.c_str(), "-screen", "0",
                              "1280x800x24", "-nolisten",  "tcp",           nullptr};
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addclose(&actions, fds[0]);
        const int spawned =
            posix_spawnp(&mPid, "Xvfb", &actions, nullptr, const_cast<char**>(argv), environ);
        posix_spawn_file_actions_destroy(&actions);
        ::close(fds[1]);
        if (spawned != 0) {
            mPid = 0;
            ::close(fds[0]);
            mWhy = "no DISPLAY and Xvfb cannot be started (install xvfb)";
            return;
        }
        std::string number;
        pollfd p{fds[0], POLLIN, 0};
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
        while (std::chrono::steady_clock::now() < deadline &&
               number.find('\n') == std::string::npos) {
            if (::poll(&p, 1, 100) <= 0) continue;
            char buf[16];
            const ssize_t n = ::read(fds[0], buf, sizeof buf);
            if (n <= 0) break;
            number.append(buf, static_cast<std::size_t>(n));
        }
        ::close(fds[0]);
        while (!number.empty() && (number.back() == '\n' || number.back() == ' '))
            number.pop_back();
        if (number.empty()) {
            mWhy = "Xvfb did not come up";
            return;
        }
        ::setenv("DISPLAY", (":" + number).c_str(), 1);
        mOk = true;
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
