// pcvr replay SCENE|FILE... --trace TRACE --out DIR: a headless replay of a trace through a
// simulated headset.

#include "app/Commands.h"
#include "app/session/Replay.h"
#include "app/session/Scene.h"
#include "core/Log.h"
#include "hmd/HmdFactory.h"
#include "serve/Join.h"

#include <iostream>

namespace pcvr::app {
namespace {

struct ReplayArgs {
    std::vector<std::string> inputs;
    std::string store;
    HttpOptions http;
    std::uint64_t storeAbove = 0;
    bool storeAboveGiven = false;
    std::string trace;
    std::string out;
    std::string server;
    std::int64_t frames = 0;
    bool noImages = false;
    int imageEvery = 1;
    bool profile = false;
};

int replay(const ReplayArgs& a) {
    auto scene = session::openInputs(
        a.inputs, a.store, a.storeAboveGiven ? std::optional(a.storeAbove) : std::nullopt);
    if (!scene) return reportError(scene.error());
    auto http = httpSettings(a.http);
    if (!http) return reportError(http.error());
    scene->http = *http;
    if (a.profile) scene->accuracy = true;
    hmd::HmdRequest request;
    request.spec = hmd::HmdSpec{hmd::HmdKind::Simulated, a.trace};
    request.profile = scene->hmdProfile;
    request.ipdM = scene->ipdM;
    request.sceneEffects = scene->hmdEffects;
    request.sceneFile = scene->file.string();
    request.frameLimit = a.frames;
    auto hmd = hmd::createHmd(request);
    if (!hmd) return reportError(hmd.error());
    session::ReplayOptions options;
    options.outDir = a.out;
    options.writeImages = !a.noImages;
    options.imageEvery = a.imageEvery;
    if (!a.server.empty()) {
        auto link = serve::linkToServer(a.server);
        if (!link) return reportError(link.error());
        options.server = std::move(link).value();
    }
    auto summary = session::runReplay(*scene, **hmd, options);
    if (!summary) return reportError(summary.error());
    logInfo("replayed " + std::to_string(summary->frames) + " frames of " +
            std::to_string(summary->pointsLoaded) + " points; mean CPU " +
            std::to_string(summary->meanCpuMs) + " ms, GPU " + std::to_string(summary->meanGpuMs) +
            " ms, " + std::to_string(summary->missedFrames) + " frames over the target; wrote " +
            a.out);
    if (summary->machineDependent)
        logWarn(
            "the budget or the quality was dynamic: this replay's frames depend on this "
            "machine's speed");
    if (a.profile)
        logInfo("profile: frame ms median " + std::to_string(summary->medianCpuMs) + ", 95th " +
                std::to_string(summary->p95CpuMs) + "; against the reference: holes " +
                std::to_string(100.0 * summary->medianHoles) + " %, PSNR " +
                std::to_string(summary->medianPsnrDb) + " dB, SSIM " +
                std::to_string(summary->medianSsim) + " (medians; per frame in frames.csv)");
    return 0;
}

}  // namespace

void addReplayCommand(CLI::App& app, int& exitCode) {
    auto* cmd =
        app.add_subcommand("replay", "headless replay of a trace: frames, frame times, poses");
    auto a = std::make_shared<ReplayArgs>();
    cmd->add_option("SCENE", a->inputs,
                    "a scene file (JSON), or point cloud files and LOD stores to replay with "
                    "defaults")
        ->required();
    cmd->add_option("--trace", a->trace, "controller trace (JSON)")->required();
    cmd->add_option("--out", a->out, "output folder")->required();
    addStoreOptions(*cmd, a->store, a->storeAbove, a->storeAboveGiven);
    addHttpOptions(*cmd, a->http);
    cmd->add_option("--frames", a->frames, "stop after N frames")->check(CLI::NonNegativeNumber);
    cmd->add_option("--server", a->server,
                    "share measurements with a pcvr serve server (http://HOST:PORT) of the same "
                    "scene; the poses stay the replay's own");
    cmd->add_flag("--no-images", a->noImages, "write CSV files only");
    cmd->add_flag("--profile", a->profile,
                  "the profile's per-frame figures: render.accuracy on (frames.csv gains holes, "
                  "psnr_db, ssim) and a median / 95th percentile summary");
    cmd->add_option("--image-every", a->imageEvery, "write the images of every Nth frame")
        ->check(CLI::PositiveNumber);
    cmd->callback([&exitCode, a] { exitCode = replay(*a); });
}

}  // namespace pcvr::app
