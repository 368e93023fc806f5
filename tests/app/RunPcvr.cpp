#include "tests/app/RunPcvr.h"

#include "tests/support/TestData.h"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>

namespace pcvr::test {

RunResult runPcvr(const std::vector<std::string>& args) {
    static std::atomic<int> counter{0};
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() /
        ("pcvr-run-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::create_directories(dir);
    const std::string outFile = (dir / "out").string();
    const std::string errFile = (dir / "err").string();
    RunResult result;
    const pid_t pid = ::fork();
    if (pid == 0) {
        if (!std::freopen(outFile.c_str(), "w", stdout) ||
            !std::freopen(errFile.c_str(), "w", stderr))
            ::_exit(127);
        std::vector<char*> argv;
        std::string binary = PCVR_BINARY;
        argv.push_back(binary.data());
        std::vector<std::string> copy = args;
        for (std::string& a : copy) argv.push_back(a.data());
        argv.push_back(nullptr);
        ::execv(binary.c_str(), argv.data());
        ::_exit(127);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    result.out = readFile(outFile);
    result.err = readFile(errFile);
    std::filesystem::remove_all(dir);
    return result;
}

}  // namespace pcvr::test
