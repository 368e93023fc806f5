// pcvr demo: the default job on bundled data. Generates a synthetic aerial scan of a city at
// georeferenced coordinates (so large coordinates are exercised), builds a LOD store of it, then
// replays a bundled trace through the store.

#include "app/Commands.h"
#include "app/session/Replay.h"
#include "app/session/Scene.h"
#include "cloud/scan/SyntheticScan.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "core/Log.h"
#include "hmd/HmdFactory.h"
#include "scenes/Embedded.h"

#include <iostream>

namespace pcvr::app {
namespace {

constexpr std::uint64_t kDemoPoints = 300'000;
constexpr std::uint64_t kDemoSeed = 1;
const glm::dvec3 kDemoOrigin{500000.0, 5700000.0, 100.0};

int demo(const std::string& outDir, std::int64_t frames) {
    const std::filesystem::path out = outDir;
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec)
        return reportError(Error{ErrorKind::Other, outDir, "", "cannot create: " + ec.message()});

    const std::filesystem::path scan = out / "demo_aerial.las";
    if (!std::filesystem::exists(scan)) {
        logInfo("generating " + scan.string());
        cloud::ScanOptions gen;
        gen.kind = cloud::ScanKind::Aerial;
        gen.points = kDemoPoints;
        gen.seed = kDemoSeed;
        gen.origin = kDemoOrigin;
        if (Status s = cloud::writeSyntheticScan(gen, scan); !s) return reportError(s.error());
    }
    // The replay streams the city from a LOD store, as it would a scan of billions of points.
    const std::filesystem::path store = out / "demo_aerial.pcvr";
    if (!std::filesystem::exists(store)) {
        logInfo("building " + store.string());
        const std::filesystem::path inputs[1] = {scan};
        auto built = cloud::buildStore(inputs, store, cloud::BuildOptions{});
        if (!built) return reportError(built.error());
    }
    Box3d b;
    {
        auto opened = cloud::Store::open(store);
        if (!opened) return reportError(opened.error());
        b = (*opened)->header().bounds;
    }

    // Stand above the south edge of the city, looking north over it.
    session::Scene scene;
    scene.file = "demo";
    scene.clouds = {store};
    scene.startGiven = true;
    scene.start.positionWorld = {b.center().x, b.min.y - 0.1 * b.size().y, b.max.z + 30.0};
    scene.start.headingDeg = 0.0;

    const char* traceText = scenes::find("traces/demo_look.json");
    if (!traceText)
        return reportError(Error{ErrorKind::Other, "demo", "", "bundled trace missing"});
    auto trace = hmd::parseTrace(nlohmann::json::parse(traceText), "traces/demo_look.json");
    if (!trace) return reportError(trace.error());
    hmd::HmdRequest request;
    request.spec = hmd::HmdSpec{hmd::HmdKind::Simulated, "traces/demo_look.json"};
    request.trace = std::move(*trace);
    request.profile = scene.hmdProfile;
    request.ipdM = scene.ipdM;
    request.sceneFile = scene.file.string();
    request.frameLimit = frames;
    auto hmd = hmd::createHmd(request);
    if (!hmd) return reportError(hmd.error());

    session::ReplayOptions options;
    options.outDir = out / "replay";
    auto summary = session::runReplay(scene, **hmd, options);
    if (!summary) return reportError(summary.error());
    std::cout << "pcvr demo: replayed " << summary->frames << " stereo frames of "
              << summary->pointsLoaded << " points (mean " << summary->meanCpuMs << " ms CPU, "
              << summary->meanGpuMs << " ms GPU per frame; first frame " << summary->firstFrameMs
              << " ms after opening the store)\n"
              << "  frames: " << (options.outDir / "frames").string() << "\n"
              << "  frame times: " << (options.outDir / "frames.csv").string() << "\n"
              << "  poses: " << (options.outDir / "poses.csv").string() << "\n";
    return 0;
}

}  // namespace

void addDemoCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand("demo", "the default job on bundled data (a generated city)");
    auto out = std::make_shared<std::string>("out/demo");
    auto frames = std::make_shared<std::int64_t>(0);
    cmd->add_option("--out", *out, "output folder")->capture_default_str();
    cmd->add_option("--frames", *frames, "stop after N frames (0: the whole bundled trace)")
        ->check(CLI::NonNegativeNumber);
    cmd->callback([&exitCode, out, frames] { exitCode = demo(*out, *frames); });
}

}  // namespace pcvr::app
