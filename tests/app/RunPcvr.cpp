#include "tests/app/RunPcvr.h"

#include "tests/support/TestData.h"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>

namespace pcvr::test {

RunResult runPcvr(const std::vector<std::string>& args, bool stdinClosed) {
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
        if (stdinClosed) ::close(0);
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

std::filesystem::path writeAutzenScene(const std::filesystem::path& dir, const std::string& name,
                                       const std::filesystem::path& cloud,
                                       const nlohmann::json& budget) {
    nlohmann::json scene = {
        {"format", "pcvr-scene"},
        {"version", 1},
        {"clouds", {{{"path", cloud.string()}}}},
        {"start", {{"position", {637200.0, 848900.0, 420.0}}, {"heading_deg", 0.0}}},
        {"render",
         {{"primitive", "square"}, {"point_size_px", 3}, {"effects", nlohmann::json::array()}}}};
    if (!budget.is_null()) scene["budget"] = budget;
    const auto file = dir / name;
    std::ofstream(file) << scene.dump(1);
    return file;
}

std::filesystem::path writeShortTrace(const std::filesystem::path& dir) {
    const nlohmann::json trace = {
        {"format", "pcvr-trace"},
        {"version", 1},
        {"samples",
         {{{"t_ns", 0}, {"head", {{"position", {0, 1.7, 0}}, {"orientation", {1, 0, 0, 0}}}}},
          {{"t_ns", 30'000'000},
           {"head", {{"position", {0.3, 1.7, -0.5}}, {"orientation", {1, 0, 0, 0}}}}}}}};
    const auto file = dir / "trace.json";
    std::ofstream(file) << trace.dump(1);
    return file;
}

}  // namespace pcvr::test
