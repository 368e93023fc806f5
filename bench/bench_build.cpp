// Store build throughput and peak memory on generated scans:
//   bench_build [--points 10M,20M,100M] [--kind aerial] [--max-memory 1G] [--node-points 16384]
//               [--threads N] [--cpus N] [--subset N] [--dir DIR] [--keep]
// For each size a synthetic LAS scan is generated into DIR (not timed), then a child process
// builds the store; its wall time, CPU time and peak RSS (wait4 / getrusage of the child alone)
// are reported, and below the row each phase's wall time and cores busy (its CPU / wall). The
// child is a fresh process reading a just-written input: a user's first build. With --subset N, the
// N tiles of `build --subset I/N` are built one after another, each in its own child as N machines
// would, then merged in another; the row gives their total, the slowest tile plus the merge (the
// wall time on N machines), and the largest peak RSS.
// --cpus N pins the builds (not the generator) to the first N CPUs, to measure a small machine
// on a large one. Generated files are deleted afterwards unless --keep.

#include "cloud/scan/SyntheticScan.h"
#include "cloud/store/StoreBuilder.h"
#include "cloud/store/StoreMerge.h"
#include "core/Log.h"
#include "core/Units.h"

#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace {

using namespace pcvr;

struct Args {
    std::vector<std::uint64_t> sizes{10'000'000, 20'000'000, 100'000'000};
    std::string kind = "aerial";
    std::uint64_t maxMemory = 1ull << 30;
    std::uint32_t nodePoints = 16384;
    unsigned threads = 0;
    unsigned cpus = 0;
    std::uint32_t subset = 0;
    std::filesystem::path dir = std::filesystem::temp_directory_path() / "pcvr-bench-build";
    bool keep = false;
};

bool parseCount(const std::string& text, std::uint64_t& out) {
    auto bytes = parseMemorySize(text);  // same suffix grammar, but decimal for counts
    if (!bytes) return false;
    const char last = text.empty() ? '0' : static_cast<char>(std::toupper(text.back()));
    double scale = 1.0;
    std::string digits = text;
    if (last == 'K' || last == 'M' || last == 'G') {
        scale = last == 'K' ? 1e3 : last == 'M' ? 1e6 : 1e9;
        digits.pop_back();
    }
    out = static_cast<std::uint64_t>(std::stod(digits) * scale);
    return out > 0;
}

bool parseArgs(int argc, char** argv, Args& a) {
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        const auto value = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
        if (arg == "--points") {
            a.sizes.clear();
            std::string list = value();
            for (std::size_t pos = 0; pos <= list.size();) {
                const std::size_t end = std::min(list.find(',', pos), list.size());
                std::uint64_t n = 0;
                if (!parseCount(list.substr(pos, end - pos), n)) return false;
                a.sizes.push_back(n);
                pos = end + 1;
            }
        } else if (arg == "--kind") {
            a.kind = value();
        } else if (arg == "--max-memory") {
            auto m = parseMemorySize(value());
            if (!m) return false;
            a.maxMemory = *m;
        } else if (arg == "--node-points") {
            a.nodePoints = static_cast<std::uint32_t>(std::stoul(value()));
        } else if (arg == "--threads") {
            a.threads = static_cast<unsigned>(std::stoul(value()));
        } else if (arg == "--cpus") {
            a.cpus = static_cast<unsigned>(std::stoul(value()));
        } else if (arg == "--subset") {
            a.subset = static_cast<std::uint32_t>(std::stoul(value()));
        } else if (arg == "--dir") {
            a.dir = value();
        } else if (arg == "--keep") {
            a.keep = true;
        } else {
            return false;
        }
    }
    return true;
}

double seconds(std::chrono::steady_clock::time_point since) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

/** What one child process did. */
struct ChildRun {
    bool ok = false;
    std::string line;  // what the child wrote back
    double seconds = 0.0, cpuSeconds = 0.0, peakMb = 0.0;
};

/** Runs job in a child process (pinned to the first `cpus` CPUs when > 0), so that its peak
 *  RSS is its own; job returns the line to report or an error starting with "error ". */
ChildRun inChild(unsigned cpus, const std::function<std::string()>& job) {
    ChildRun run;
    int pipeFd[2];
    if (::pipe(pipeFd) != 0) return run;
    const auto t0 = std::chrono::steady_clock::now();
    const pid_t child = ::fork();
    if (child == 0) {
        ::close(pipeFd[0]);
        if (cpus > 0) {
            cpu_set_t set;
            CPU_ZERO(&set);
            for (unsigned c = 0; c < cpus; ++c) CPU_SET(c, &set);
            if (::sched_setaffinity(0, sizeof(set), &set) != 0) _exit(1);
        }
        const std::string line = job();
        if (::write(pipeFd[1], line.data(), line.size()) < 0) _exit(1);
        _exit(line.rfind("error ", 0) == 0 ? 1 : 0);
    }
    ::close(pipeFd[1]);
    char buffer[1024] = {};
    std::size_t got = 0;
    for (ssize_t r; (r = ::read(pipeFd[0], buffer + got, sizeof(buffer) - 1 - got)) > 0;)
        got += static_cast<std::size_t>(r);
    ::close(pipeFd[0]);
    int status = 0;
    struct rusage usage {};
    ::wait4(child, &status, 0, &usage);
    run.seconds = seconds(t0);
    run.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    run.line = buffer;
    run.cpuSeconds = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                     1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
    run.peakMb = static_cast<double>(usage.ru_maxrss) / 1024.0;
    return run;
}

/** " | phase wall s (cores busy), ...": where a first run's time goes, and which phase leaves a
 *  core idle. */
std::string phaseText(const cloud::BuildStats& stats) {
    std::string text = " |";
    char part[96];
    for (const cloud::BuildStats::Phase& p : stats.phases) {
        if (p.seconds < 0.005) continue;
        std::snprintf(part, sizeof(part), " %s %.2f s (%.2f cores)", p.name.c_str(), p.seconds,
                      p.cpuSeconds / p.seconds);
        text += part;
    }
    return text;
}

/** A build in a child: "BYTES MODE | PHASES" or "error ...". */
ChildRun buildInChild(const Args& args, const std::filesystem::path& las,
                      const std::filesystem::path& store, std::optional<cloud::Subset> subset) {
    return inChild(args.cpus, [&]() -> std::string {
        cloud::BuildOptions options;
        options.nodePoints = args.nodePoints;
        options.maxMemoryBytes = args.maxMemory;
        options.threads = args.threads;
        options.tempDir = args.dir;
        options.subset = subset;
        const std::vector<std::filesystem::path> inputs = {las};
        auto stats = cloud::buildStore(inputs, store, options);
        if (!stats) return "error " + stats.error().message();
        return std::to_string(stats->fileBytes) + " " +
               (stats->outOfCore ? "out-of-core," : "in-memory,") +
               std::to_string(stats->diskLevels) + "-disk-levels," +
               std::to_string(stats->rereadSplits) + "-reread-splits," +
               std::to_string(stats->inputPasses) + "-input-passes," +
               std::to_string(stats->inMemoryCapacity) + "-in-memory" + phaseText(*stats);
    });
}

void printRow(std::uint64_t n, const Args& args, double genSeconds, double wall, double cpu,
              double peakMb, double storeMb, const std::string& mode) {
    std::printf("%-12llu %-8s %8.1f %9.2f %9.2f %11.2f %12.0f %9.0f %s\n",
                static_cast<unsigned long long>(n), args.kind.c_str(), genSeconds, wall, cpu,
                static_cast<double>(n) / wall / 1e6, peakMb, storeMb, mode.c_str());
    std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
    Args args;
    if (!parseArgs(argc, argv, args)) {
        std::fprintf(stderr,
                     "usage: bench_build [--points 10M,20M,100M] [--kind aerial|mobile|indoor] "
                     "[--max-memory 1G] [--node-points K] [--threads N] [--cpus N] [--subset N] "
                     "[--dir DIR] [--keep]\n");
        return 2;
    }
    auto kind = cloud::parseScanKind(args.kind);
    if (!kind) {
        std::fprintf(stderr, "%s\n", kind.error().message().c_str());
        return 2;
    }
    std::filesystem::create_directories(args.dir);
    setLogLevel(LogLevel::Warn);
    std::printf("%-12s %-8s %8s %9s %9s %11s %12s %9s %s\n", "points", "kind", "gen s", "build s",
                "cpu s", "M points/s", "peak RSS MB", "store MB", "mode");
    for (std::uint64_t n : args.sizes) {
        const auto las = args.dir / ("scan-" + std::to_string(n) + ".las");
        const auto store = args.dir / ("scan-" + std::to_string(n) + ".pcvr");
        double genSeconds = 0.0;
        if (!std::filesystem::exists(las)) {
            cloud::ScanOptions scan;
            scan.kind = *kind;
            scan.points = n;
            scan.seed = 1;
            scan.origin = glm::dvec3(4.5e5, 5.4e6, 0.0);
            const auto t0 = std::chrono::steady_clock::now();
            const Status s = cloud::writeSyntheticScan(scan, las);
            if (!s.ok()) {
                std::fprintf(stderr, "%s\n", s.error().message().c_str());
                return 1;
            }
            genSeconds = seconds(t0);
        }
        std::fflush(stdout);
        const ChildRun single = buildInChild(args, las, store, std::nullopt);
        if (!single.ok) {
            std::fprintf(stderr, "build of %llu points failed: %s\n",
                         static_cast<unsigned long long>(n), single.line.c_str());
            return 1;
        }
        unsigned long long bytes = 0;
        char mode[256] = {};
        std::sscanf(single.line.c_str(), "%llu %255s", &bytes, mode);
        printRow(n, args, genSeconds, single.seconds, single.cpuSeconds, single.peakMb,
                 static_cast<double>(bytes) / 1048576.0, mode);
        const std::size_t bar = single.line.find(" | ");
        if (bar != std::string::npos)
            std::printf("  phases:%s\n", single.line.substr(bar + 2).c_str());
        std::filesystem::remove(store);

        if (args.subset > 0) {
            std::vector<std::filesystem::path> tiles;
            double total = 0.0, cpu = 0.0, slowest = 0.0, peak = 0.0;
            for (std::uint32_t i = 0; i < args.subset; ++i) {
                tiles.push_back(args.dir / ("tile-" + std::to_string(i) + ".pcvr"));
                const ChildRun t =
                    buildInChild(args, las, tiles.back(), cloud::Subset{i, args.subset});
                if (!t.ok) {
                    std::fprintf(stderr, "tile %u failed: %s\n", i, t.line.c_str());
                    return 1;
                }
                total += t.seconds;
                cpu += t.cpuSeconds;
                slowest = std::max(slowest, t.seconds);
                peak = std::max(peak, t.peakMb);
            }
            const ChildRun merge = inChild(args.cpus, [&]() -> std::string {
                auto stats = cloud::mergeStores(tiles, store);
                if (!stats) return "error " + stats.error().message();
                return std::to_string(stats->fileBytes);
            });
            if (!merge.ok) {
                std::fprintf(stderr, "merge failed: %s\n", merge.line.c_str());
                return 1;
            }
            char text[160];
            std::snprintf(text, sizeof(text),
                          "%u-subsets+merge: tiles %.2f s in all, slowest %.2f s, merge %.2f s "
                          "(%.0f MB peak); on %u machines %.2f s",
                          args.subset, total, slowest, merge.seconds, merge.peakMb, args.subset,
                          slowest + merge.seconds);
            printRow(n, args, 0.0, total + merge.seconds, cpu + merge.cpuSeconds,
                     std::max(peak, merge.peakMb),
                     static_cast<double>(std::stoull(merge.line)) / 1048576.0, text);
            for (const auto& t : tiles) std::filesystem::remove(t);
            std::filesystem::remove(store);
        }
        if (!args.keep) std::filesystem::remove(las);
    }
    return 0;
}
