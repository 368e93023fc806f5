// pcvr build INPUT... -o STORE [--node-points K] [--max-memory 1G] [--threads N] [--temp-dir DIR]
// [--quiet]: a LOD store (balanced multi-resolution kd-tree) from point cloud files, out of core.

#include "app/Commands.h"
#include "cloud/store/StoreBuilder.h"
#include "core/Log.h"
#include "core/Units.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace pcvr::app {
namespace {

struct BuildArgs {
    std::vector<std::string> inputs;
    std::string out;
    std::uint32_t nodePoints = 16384;
    std::string maxMemory;
    unsigned threads = 0;
    std::string tempDir;
    bool quiet = false;
};

std::string millions(std::uint64_t n) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.1f M", static_cast<double>(n) / 1e6);
    return text;
}

/** A one-line bar on stderr, redrawn at most ten times a second (wall-clock time is fine here:
 *  it only paces the display). */
class ProgressBar {
  public:
    void update(const cloud::BuildProgress& p) {
        const auto now = std::chrono::steady_clock::now();
        const bool phaseChanged = p.phase != mPhase;
        if (!phaseChanged && now - mLast < std::chrono::milliseconds(100) &&
            !(p.total && p.done == p.total))
            return;
        mLast = now;
        mPhase = std::string(p.phase);
        constexpr int kWidth = 30;
        std::string line = "\r" + mPhase + " ";
        if (p.total) {
            const double f =
                std::min(1.0, static_cast<double>(p.done) / static_cast<double>(p.total));
            const int filled = static_cast<int>(f * kWidth);
            line += "[" + std::string(filled, '#') + std::string(kWidth - filled, '-') + "] ";
            char pct[16];
            std::snprintf(pct, sizeof(pct), "%3d%% ", static_cast<int>(f * 100.0));
            line += pct + millions(p.done) + " / " + millions(p.total) + " points";
        } else {
            line += millions(p.done) + " points";
        }
        line += "\033[K";
        std::fputs(line.c_str(), stderr);
        std::fflush(stderr);
        mDrawn = true;
    }
    void finish() {
        if (mDrawn) std::fputs("\r\033[K", stderr);
        mDrawn = false;
    }

  private:
    std::string mPhase;
    std::chrono::steady_clock::time_point mLast{};
    bool mDrawn = false;
};

int runBuild(const BuildArgs& args) {
    cloud::BuildOptions options;
    options.nodePoints = args.nodePoints;
    options.threads = args.threads;
    options.tempDir = args.tempDir;
    if (!args.maxMemory.empty()) {
        auto bytes = parseMemorySize(args.maxMemory);
        if (!bytes) return reportError(bytes.error());
        options.maxMemoryBytes = *bytes;
    }
    const std::vector<std::filesystem::path> inputs(args.inputs.begin(), args.inputs.end());

    ProgressBar bar;
    const bool showBar = !args.quiet && ::isatty(STDERR_FILENO) && logLevel() <= LogLevel::Info;
    cloud::BuildProgressFn progress;
    if (showBar) progress = [&bar](const cloud::BuildProgress& p) { bar.update(p); };

    const auto start = std::chrono::steady_clock::now();
    auto stats = cloud::buildStore(inputs, args.out, options, progress);
    bar.finish();
    if (!stats) return reportError(stats.error());
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::ostringstream s;
    s.precision(3);
    s << "build: wrote " << args.out << ": " << stats->points << " points in " << stats->nodes
      << " nodes of " << args.nodePoints << ", depth " << stats->depth << ", "
      << static_cast<double>(stats->fileBytes) / (1024.0 * 1024.0) << " MiB, " << seconds << " s ("
      << static_cast<double>(stats->points) / seconds / 1e6 << " M points/s"
      << (stats->outOfCore
              ? ", out of core, " + std::to_string(stats->diskLevels) + " levels on disk"
              : std::string(", in memory"))
      << ")";
    logInfo(s.str());
    return 0;
}

}  // namespace

void addBuildCommand(CLI::App& app, int& exitCode) {
    auto args = std::make_shared<BuildArgs>();
    auto* cmd =
        app.add_subcommand("build", "LOD store (balanced multi-resolution kd-tree), out of core");
    cmd->add_option("INPUT", args->inputs, "point cloud files sharing one coordinate frame")
        ->required();
    cmd->add_option("-o,--output", args->out, "the store file to write")->required();
    cmd->add_option("--node-points", args->nodePoints, "points per node (K), 64 to 16777216")
        ->capture_default_str();
    cmd->add_option("--max-memory", args->maxMemory,
                    "memory bound for the builder, e.g. 512M, 1G (default: a quarter of RAM)");
    cmd->add_option("--threads", args->threads, "worker threads (default: all cores)");
    cmd->add_option("--temp-dir", args->tempDir,
                    "folder for temporary partitions (default: the output's folder)");
    cmd->add_flag("--quiet", args->quiet, "no progress bar, log lines only");
    cmd->callback([&exitCode, args] { exitCode = runBuild(*args); });
}

}  // namespace pcvr::app
