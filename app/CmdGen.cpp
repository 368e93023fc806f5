// pcvr gen aerial|mobile|indoor --points N --seed S [--origin E,N,H] -o out.las: a synthetic scan.

#include "app/Commands.h"
#include "cloud/scan/SyntheticScan.h"
#include "core/Log.h"

#include <charconv>
#include <chrono>
#include <memory>
#include <sstream>
#include <string>

namespace pcvr::app {
namespace {

struct GenArgs {
    std::string kind;
    std::string points;
    std::string seed = "1";
    std::string origin;
    std::string out;
    unsigned threads = 0;
    int intensityBits = 16;
    bool noRgb = false;
};

/** "E,N,H" as three finite numbers. */
Result<glm::dvec3> parseOrigin(const std::string& text) {
    glm::dvec3 v(0.0);
    std::size_t pos = 0;
    for (int i = 0; i < 3; ++i) {
        const std::size_t end = i < 2 ? text.find(',', pos) : text.size();
        if (end == std::string::npos) break;
        const std::string part = text.substr(pos, end - pos);
        const char* first = part.data();
        const char* last = part.data() + part.size();
        auto [ptr, ec] = std::from_chars(first, last, v[i]);
        if (part.empty() || ec != std::errc() || ptr != last || !std::isfinite(v[i])) break;
        if (i == 2) return v;
        pos = end + 1;
    }
    return badInput("", "--origin", "expected three numbers E,N,H (metres), got '" + text + "'");
}

/** A decimal count: digits only (CLI11 would wrap "-3" around to 2^64 - 3). */
Result<std::uint64_t> parseCount(const std::string& text, const char* option) {
    std::uint64_t v = 0;
    auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (text.empty() || ec != std::errc() || ptr != text.data() + text.size())
        return badInput("", option, "expected a non-negative integer, got '" + text + "'");
    return v;
}

int runGen(const GenArgs& args) {
    auto kind = cloud::parseScanKind(args.kind);
    if (!kind) return reportError(kind.error());
    auto points = parseCount(args.points, "--points");
    if (!points) return reportError(points.error());
    if (*points == 0)
        return reportError(badInput("", "--points", "the point count must be at least 1"));
    auto seed = parseCount(args.seed, "--seed");
    if (!seed) return reportError(seed.error());
    cloud::ScanOptions options;
    options.kind = *kind;
    options.points = *points;
    options.seed = *seed;
    options.threads = args.threads;
    options.intensityBits = args.intensityBits;
    options.rgb = !args.noRgb;
    if (!args.origin.empty()) {
        auto origin = parseOrigin(args.origin);
        if (!origin) return reportError(origin.error());
        options.origin = *origin;
    }

    const auto start = std::chrono::steady_clock::now();
    const std::uint64_t total = *points;
    std::uint64_t nextReport = total / 10;
    const bool report = total >= 5000000 && logLevel() <= LogLevel::Info;
    auto progress = [&](std::uint64_t written) {
        if (!report || written < nextReport || written == total) return;
        nextReport += total / 10;
        std::ostringstream s;
        s << "gen: " << written * 100 / total << " % (" << written << " points)";
        logInfo(s.str());
    };
    const Status status = cloud::writeSyntheticScan(options, args.out, progress);
    if (!status) return reportError(status.error());
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::ostringstream s;
    s << "gen: wrote " << total << " " << cloud::scanKindName(*kind) << " points to " << args.out
      << " in " << seconds << " s";
    logInfo(s.str());
    return 0;
}

}  // namespace

void addGenCommand(CLI::App& app, int& exitCode) {
    auto* cmd =
        app.add_subcommand("gen", "a synthetic scan: a simulated scanner in a procedural scene");
    auto args = std::make_shared<GenArgs>();
    cmd->add_option("KIND", args->kind,
                    "aerial (city flight), mobile (street drive) or indoor (rooms)")
        ->required();
    cmd->add_option("--points", args->points, "exact number of points")->required();
    cmd->add_option("--seed", args->seed, "random seed; same arguments give the same file");
    cmd->add_option("--origin", args->origin,
                    "E,N,H: georeferenced position of the scene (metres), the LAS offset");
    cmd->add_option("-o,--out", args->out, "output LAS file")->required();
    cmd->add_option("--threads", args->threads,
                    "worker threads (0: all cores); output is the same");
    cmd->add_option("--intensity-bits", args->intensityBits,
                    "bits of the intensity values, 1..16 (12: 0..4095, as much lidar ships)");
    cmd->add_flag("--no-rgb", args->noRgb, "laser only: no colour, as most aerial lidar ships");
    cmd->callback([&exitCode, args] { exitCode = runGen(*args); });
}

}  // namespace pcvr::app
