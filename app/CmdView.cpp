// pcvr view SCENE|FILE... [--hmd desktop|openxr|sim:TRACE] [--mirror mono|stereo] [--frames N]
// [--record FILE] [--out DIR] [--server URL]: a live session on a window, a headset, or a
// simulated headset (headless); measurements saved to DIR/measurements.json on request and at the
// end, shared with a pcvr serve server's viewers with --server.

#include "app/Commands.h"
#include "app/session/Scene.h"
#include "app/session/Session.h"
#include "core/Log.h"
#include "hmd/HmdFactory.h"
#include "hmd/TraceRecorder.h"
#include "locomotion/Locomotion.h"
#include "render/GlContext.h"
#include "serve/Join.h"

#include <chrono>
#include <filesystem>

namespace pcvr::app {
namespace {

struct ViewArgs {
    std::vector<std::string> inputs;
    std::string store;
    HttpOptions http;
    std::uint64_t storeAbove = 0;
    bool storeAboveGiven = false;
    std::string hmd = "desktop";
    std::string mirror = "mono";
    std::int64_t frames = 0;
    std::string record;
    std::string out;
    std::string server;
    std::string locomotion;
    int windowWidth = 1280;
    int windowHeight = 720;
};

Result<int> view(const ViewArgs& a) {
    auto scene = session::openInputs(
        a.inputs, a.store, a.storeAboveGiven ? std::optional(a.storeAbove) : std::nullopt);
    if (!scene) return scene.error();
    auto http = httpSettings(a.http);
    if (!http) return http.error();
    scene->http = *http;
    const std::string sceneName = scene->file.string();
    auto spec = hmd::parseHmdSpec(a.hmd);
    if (!spec) return spec.error();
    if (a.mirror != "mono" && a.mirror != "stereo")
        return badInput("", "--mirror", "'" + a.mirror + "' is not mono or stereo");
    locomotion::Config loco = scene->locomotion;
    if (!a.locomotion.empty()) {
        const auto t = locomotion::techniqueFromName(a.locomotion);
        if (!t)
            return badInput("", "--locomotion",
                            "unknown technique '" + a.locomotion +
                                "' (gamepad, walking, flying, teleport, dash)");
        loco.technique = *t;
        if (scene->locomotionBySize != session::Scene::BySize::Off)
            scene->locomotionBySize = session::Scene::BySize::Speeds;
    }

    // Without a runtime there is no point in opening a window, and the message should say so.
    if (spec->kind == hmd::HmdKind::OpenXr) PCVR_TRY(hmd::probeOpenXrRuntime());
    // A window when the headset shows one (its context is the renderer's), else headless.
    auto context = hmd::needsWindow(*spec) ? render::GlContext::createWindow(
                                                 a.windowWidth, a.windowHeight, "pcvr " + sceneName)
                                           : render::GlContext::createHeadless();
    if (!context) return context.error();
    logInfo("GL renderer: " + (*context)->rendererName());

    hmd::HmdRequest request;
    request.spec = *spec;
    request.profile = scene->hmdProfile;
    request.ipdM = scene->ipdM;
    request.sceneEffects = scene->hmdEffects;
    request.sceneFile = sceneName;
    request.frameLimit = a.frames;
    request.window = (*context)->window();
    request.deskMirror = a.mirror == "stereo" ? hmd::DeskMirror::Stereo : hmd::DeskMirror::Mono;
    auto headset = hmd::createHmd(request);
    if (!headset) return headset.error();
    hmd::Hmd& hmd = **headset;
    logInfo("headset: " + hmd.name());

    // Stores stream in the background: a live frame draws the nodes already resident rather
    // than wait for the disk.
    session::SessionOptions options;
    options.replay = false;
    options.locomotion = loco;
    if (!a.out.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(a.out, ec);
        if (ec) return Error{ErrorKind::Other, a.out, "", "cannot create: " + ec.message()};
        options.measurementsFile = std::filesystem::path(a.out) / "measurements.json";
    }
    if (!a.server.empty()) {
        auto link = serve::linkToServer(a.server);
        if (!link) return link.error();
        options.server = std::move(link).value();
    }
    auto live = session::Session::create(*scene, hmd, options);
    if (!live) return live.error();

    std::unique_ptr<hmd::TraceRecorder> recorder;
    if (!a.record.empty()) {
        auto r = hmd::TraceRecorder::create(a.record, scene->hmdProfile);
        if (!r) return r.error();
        recorder = std::move(*r);
    }

    const auto start = std::chrono::steady_clock::now();
    auto frames = (*live)->run([&](const hmd::FrameInput& input, const session::FrameResult&) {
        if (!recorder) return Status(Ok{});
        auto kept = recorder->add(input);
        return kept ? Status(Ok{}) : Status(kept.error());
    });
    if (!frames) return frames.error();
    // The session's measurements are kept where --out names; without it, say what was lost.
    const std::size_t measured =
        (*live)->tools().measurements().size() +
        ((*live)->shared() ? (*live)->shared()->others()->size() : std::size_t{0});
    if (measured > 0 && !options.measurementsFile.empty()) {
        PCVR_TRY((*live)->saveMeasurements(options.measurementsFile));
        logInfo("saved " + std::to_string(measured) + " measurements to " +
                options.measurementsFile.string());
    } else if (measured > 0) {
        logWarn(std::to_string(measured) +
                " measurements were not saved: pcvr view --out DIR saves them");
    }
    if (recorder) {
        PCVR_TRY(recorder->finish());
        logInfo("recorded " + std::to_string(recorder->sampleCount()) + " frames to " + a.record);
    }
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    logInfo("showed " + std::to_string(*frames) + " frames in " + std::to_string(s) + " s on " +
            hmd.name());
    return 0;
}

}  // namespace

void addViewCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand(
        "view", "live session: a desk window, an OpenXR headset, or a simulated headset");
    auto a = std::make_shared<ViewArgs>();
    cmd->add_option("SCENE", a->inputs,
                    "a scene file (JSON), or point cloud files and LOD stores to view with "
                    "defaults")
        ->required();
    addStoreOptions(*cmd, a->store, a->storeAbove, a->storeAboveGiven);
    addHttpOptions(*cmd, a->http);
    cmd->add_option("--hmd", a->hmd,
                    "desktop (window, keyboard, mouse, gamepad), openxr, or sim:TRACE")
        ->capture_default_str();
    cmd->add_option("--mirror", a->mirror,
                    "desktop: mono (one view over the whole window) or stereo (both eyes side "
                    "by side, F1 the left alone)")
        ->capture_default_str();
    cmd->add_option("--frames", a->frames, "end cleanly after N frames")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--record", a->record, "record the session to a trace (JSON)");
    cmd->add_option("--out", a->out,
                    "save measurements to DIR/measurements.json (key F12 or the menu, and at "
                    "the end)");
    cmd->add_option("--server", a->server,
                    "share measurements with a pcvr serve server (http://HOST:PORT) of the same "
                    "scene: the user's are posted, the other viewers' drawn and saved");
    cmd->add_option("--locomotion", a->locomotion,
                    "override the scene's technique: gamepad, walking, flying, teleport, dash");
    cmd->add_option("--width", a->windowWidth, "window width, pixels")->check(CLI::Range(64, 8192));
    cmd->add_option("--height", a->windowHeight, "window height, pixels")
        ->check(CLI::Range(64, 8192));
    cmd->callback([&exitCode, a] {
        auto r = view(*a);
        exitCode = r.ok() ? *r : reportError(r.error());
    });
}

}  // namespace pcvr::app
