// pcvr build INPUT... -o STORE [--node-points K] [--max-memory 1G] [--threads N] [--temp-dir DIR]
// [--subset I/N] [--layers classification|FILE] [--quiet] [--cache-dir DIR]: a LOD store (balanced
// multi-resolution kd-tree) from point cloud files or http(s) URLs of LAS and LAZ files (read by
// range requests), out of core.
// `-o OUT.copc.laz` writes a COPC file instead. `pcvr merge TILE... -o STORE` joins the tiles of
// --subset builds.

#include "app/Commands.h"
#include "cloud/io/CopcWriter.h"
#include "cloud/io/Transformed.h"
#include "cloud/source/Http.h"
#include "cloud/store/StoreBuilder.h"
#include "cloud/store/StoreLayers.h"
#include "cloud/store/StoreMerge.h"
#include "core/Log.h"
#include "core/Units.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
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
    std::string subset;
    std::string layers;
    bool quiet = false;
    HttpOptions http;
};

std::string millions(std::uint64_t n) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.1f M", static_cast<double>(n) / 1e6);
    return text;
}

/** Progress on stderr: on a terminal a one-line bar redrawn at most ten times a second,
 *  elsewhere (a log file, a batch job) a line per tenth of each phase. Each phase with a known
 *  total says how long it has left at its rate so far (wall-clock time is fine here: it only
 *  paces and estimates the display). */
class ProgressBar {
  public:
    explicit ProgressBar(bool terminal) : mTerminal(terminal) {}
    void update(const cloud::BuildProgress& p) {
        const auto now = std::chrono::steady_clock::now();
        const bool phaseChanged = p.phase != mPhase;
        if (phaseChanged) {
            mPhase = std::string(p.phase);
            mPhaseStart = now;
            mTenth = -1;
        }
        const double f =
            p.total ? std::min(1.0, static_cast<double>(p.done) / static_cast<double>(p.total))
                    : 0.0;
        if (mTerminal) {
            if (!phaseChanged && now - mLast < std::chrono::milliseconds(100) &&
                !(p.total && p.done == p.total))
                return;
        } else {
            const int tenth = static_cast<int>(f * 10.0);
            if (!p.total || tenth == mTenth) return;
            mTenth = tenth;
        }
        mLast = now;
        constexpr int kWidth = 30;
        std::string line = (mTerminal ? "\r" : "") + mPhase + " ";
        if (p.total) {
            const int filled = static_cast<int>(f * kWidth);
            line += "[" + std::string(filled, '#') + std::string(kWidth - filled, '-') + "] ";
            char pct[16];
            std::snprintf(pct, sizeof(pct), "%3d%% ", static_cast<int>(f * 100.0));
            line += pct + millions(p.done) + " / " + millions(p.total) + " points";
            const double spent = std::chrono::duration<double>(now - mPhaseStart).count();
            if (p.done > 0 && p.done < p.total && spent > 1.0)
                line += ", " + duration(spent * (1.0 - f) / f) + " left";
        } else {
            line += millions(p.done) + " points";
        }
        if (mTerminal) {
            line += "\033[K";
        } else {
            line += "\n";
        }
        std::fputs(line.c_str(), stderr);
        std::fflush(stderr);
        mDrawn = mTerminal;
    }
    void finish() {
        if (mDrawn) std::fputs("\r\033[K", stderr);
        mDrawn = false;
    }

  private:
    static std::string duration(double seconds) {
        char text[32];
        if (seconds < 90.0)
            std::snprintf(text, sizeof(text), "%.0f s", seconds);
        else if (seconds < 5400.0)
            std::snprintf(text, sizeof(text), "%.0f min", seconds / 60.0);
        else
            std::snprintf(text, sizeof(text), "%.1f h", seconds / 3600.0);
        return text;
    }

    bool mTerminal;
    std::string mPhase;
    std::chrono::steady_clock::time_point mLast{}, mPhaseStart{};
    int mTenth = -1;
    bool mDrawn = false;
};

bool isCopc(const std::string& out) {
    constexpr std::string_view kSuffix = ".copc.laz";
    return out.size() >= kSuffix.size() &&
           out.compare(out.size() - kSuffix.size(), kSuffix.size(), kSuffix) == 0;
}

int runCopc(const BuildArgs& args) {
    cloud::CopcWriteOptions options;
    options.leafPoints = args.nodePoints;
    options.threads = args.threads;
    options.tempDir = args.tempDir;
    options.maxMemoryBytes = cloud::defaultBuildMemory();
    if (!args.maxMemory.empty()) {
        auto bytes = parseMemorySize(args.maxMemory);
        if (!bytes) return reportError(bytes.error());
        options.maxMemoryBytes = *bytes;
    }
    if (!args.subset.empty())
        return reportError(badInput(args.out, "--subset", "COPC files are written whole"));
    if (!args.layers.empty())
        return reportError(badInput(args.out, "--layers", "COPC files have no layers"));
    for (const std::string& input : args.inputs)
        if (input.rfind("http://", 0) == 0 || input.rfind("https://", 0) == 0)
            return reportError(badInput(input, "",
                                        "COPC is written from local files (a URL input "
                                        "builds a store)"));
    const std::vector<std::filesystem::path> inputs(args.inputs.begin(), args.inputs.end());
    const auto start = std::chrono::steady_clock::now();
    auto stats = cloud::writeCopc(inputs, args.out, options);
    if (!stats) return reportError(stats.error());
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::ostringstream s;
    s.precision(3);
    s << "build: wrote " << args.out << ": COPC, " << stats->points << " points in " << stats->nodes
      << " nodes, depth " << stats->depth << ", point format " << stats->pointFormat << ", "
      << static_cast<double>(stats->fileBytes) / (1024.0 * 1024.0) << " MiB, " << seconds << " s ("
      << (stats->subtrees ? std::to_string(stats->subtrees) + " subtrees through temporary files"
                          : std::string("in memory"));
    char peak[96];
    std::snprintf(peak, sizeof(peak), "), peak RSS %.1f MiB, memory bound %.1f MiB",
                  static_cast<double>(cloud::peakResidentBytes()) / 1048576.0,
                  static_cast<double>(options.maxMemoryBytes) / 1048576.0);
    s << peak;
    logInfo(s.str());
    return 0;
}

int runBuild(const BuildArgs& args) {
    if (isCopc(args.out)) return runCopc(args);
    cloud::BuildOptions options;
    options.nodePoints = args.nodePoints;
    options.threads = args.threads;
    options.tempDir = args.tempDir;
    if (!args.maxMemory.empty()) {
        auto bytes = parseMemorySize(args.maxMemory);
        if (!bytes) return reportError(bytes.error());
        options.maxMemoryBytes = *bytes;
    }
    if (!args.subset.empty()) {
        auto subset = cloud::parseSubset(args.subset, "--subset");
        if (!subset) return reportError(subset.error());
        options.subset = *subset;
    }
    // A layer file is read before any input, so a bad one costs nothing and leaves no store.
    std::vector<cloud::LayerRule> layerRules;
    if (!args.layers.empty() && args.layers != "classification") {
        if (!std::filesystem::is_regular_file(args.layers))
            return reportError(
                badInput(args.layers, "--layers", "neither \"classification\" nor a layer file"));
        auto rules = cloud::parseLayerFile(args.layers);
        if (!rules) return reportError(rules.error());
        layerRules = std::move(*rules);
    }
    if (!args.layers.empty() && options.subset)
        return reportError(badInput(args.out, "--layers", "not with --subset"));
    auto http = httpSettings(args.http);
    if (!http) return reportError(http.error());
    // A URL is opened once (its size and validator) and read by range requests on every pass
    // over the inputs, never downloaded whole: LAS blocks and LAZ chunks are ranges.
    std::vector<cloud::BuildInput> inputs;
    for (const std::string& input : args.inputs) {
        if (!cloud::isUrl(input)) {
            const std::filesystem::path file(input);
            inputs.push_back({input, [file] { return cloud::openInHorizontalUnits(file); }});
            continue;
        }
        auto bytes = cloud::openUrl(input, *http);
        if (!bytes) return reportError(bytes.error());
        std::shared_ptr<const ByteSource> source = std::move(bytes).value();
        inputs.push_back({input, [source] { return cloud::openInHorizontalUnits(source); }});
    }

    ProgressBar bar(::isatty(STDERR_FILENO) != 0);
    const bool showBar = !args.quiet && logLevel() <= LogLevel::Info;
    cloud::BuildProgressFn progress;
    if (showBar) progress = [&bar](const cloud::BuildProgress& p) { bar.update(p); };

    const auto start = std::chrono::steady_clock::now();
    const std::span<const cloud::BuildInput> span(inputs);
    Result<cloud::BuildStats> stats = Error{};
    if (args.layers.empty()) {
        stats = cloud::buildStore(span, args.out, options, progress);
    } else {
        if (layerRules.empty()) {
            auto rules = cloud::classificationLayers(span);
            if (!rules) return reportError(rules.error());
            layerRules = std::move(*rules);
        }
        stats = cloud::buildLayeredStore(span, args.out, options, layerRules);
    }
    bar.finish();
    if (!stats) {
        // A URL's range that did not come after its retries leaves the input unreadable: the
        // store cannot be built from it, as from a damaged file (exit 2).
        Error error = stats.error();
        if (error.kind == ErrorKind::Other && cloud::isUrl(error.file))
            error.kind = ErrorKind::BadInput;
        return reportError(error);
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::ostringstream s;
    s.precision(3);
    s << "build: wrote " << args.out << ": " << stats->points << " points";
    if (options.subset)
        s << " (tile " << options.subset->index << " of " << options.subset->count << ", of "
          << stats->inputPoints << " input points)";
    s << " in " << stats->nodes << " nodes of " << args.nodePoints << ", depth " << stats->depth
      << ", " << static_cast<double>(stats->fileBytes) / (1024.0 * 1024.0) << " MiB, " << seconds
      << " s (" << static_cast<double>(stats->points) / seconds / 1e6 << " M points/s"
      << (stats->outOfCore
              ? ", out of core, " + std::to_string(stats->diskLevels) + " levels on disk"
              : std::string(", in memory"))
      << ")";
    char peak[96];
    std::snprintf(peak, sizeof(peak), ", peak RSS %.1f MiB of the %.1f MiB bound",
                  static_cast<double>(stats->peakResidentBytes) / 1048576.0,
                  static_cast<double>(stats->memoryBudget) / 1048576.0);
    s << peak;
    logInfo(s.str());
    return 0;
}

}  // namespace

void addBuildCommand(CLI::App& app, int& exitCode) {
    auto args = std::make_shared<BuildArgs>();
    auto* cmd =
        app.add_subcommand("build", "LOD store (balanced multi-resolution kd-tree), out of core");
    cmd->add_option("INPUT", args->inputs,
                    "point cloud files sharing one coordinate frame, or http(s) URLs of LAS and "
                    "LAZ files")
        ->required();
    cmd->add_option("-o,--output", args->out,
                    "the store file to write; a name ending in .copc.laz writes COPC")
        ->required();
    cmd->add_option("--node-points", args->nodePoints,
                    "points per node (K), 64 to 16777216; COPC: most points of a leaf node")
        ->capture_default_str();
    cmd->add_option("--max-memory", args->maxMemory,
                    "memory bound for the builder, e.g. 512M, 1G (default: a quarter of RAM)");
    cmd->add_option("--threads", args->threads, "worker threads (default: all cores)");
    cmd->add_option("--temp-dir", args->tempDir,
                    "folder for temporary partitions (default: the output's folder)");
    cmd->add_option("--subset", args->subset,
                    "build only tile I of N (0-based) of the inputs, for pcvr merge");
    cmd->add_option("--layers", args->layers,
                    "one balanced subtree per layer: 'classification' (a layer per class) or a "
                    "JSON layer file (docs/layers.md)");
    cmd->add_flag("--quiet", args->quiet, "no progress bar, log lines only");
    addHttpOptions(*cmd, args->http);
    cmd->callback([&exitCode, args] { exitCode = runBuild(*args); });
}

void addMergeCommand(CLI::App& app, int& exitCode) {
    struct MergeArgs {
        std::vector<std::string> tiles;
        std::string out;
    };
    auto args = std::make_shared<MergeArgs>();
    auto* cmd = app.add_subcommand("merge", "join the tile stores of pcvr build --subset I/N");
    cmd->add_option("TILE", args->tiles, "every tile store of one subset build")->required();
    cmd->add_option("-o,--output", args->out, "the merged store to write")->required();
    cmd->callback([&exitCode, args] {
        const std::vector<std::filesystem::path> tiles(args->tiles.begin(), args->tiles.end());
        const auto start = std::chrono::steady_clock::now();
        auto stats = cloud::mergeStores(tiles, args->out);
        if (!stats) {
            exitCode = reportError(stats.error());
            return;
        }
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::ostringstream s;
        s.precision(3);
        s << "merge: wrote " << args->out << ": " << stats->points << " points from "
          << stats->tiles << " tiles (" << stats->emptyTiles << " empty) in " << stats->nodes
          << " nodes (" << stats->upperNodes << " above the tiles), depth " << stats->depth << ", "
          << static_cast<double>(stats->fileBytes) / (1024.0 * 1024.0) << " MiB, " << seconds
          << " s";
        logInfo(s.str());
        exitCode = 0;
    });
}

}  // namespace pcvr::app
