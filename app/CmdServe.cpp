// pcvr serve SCENE|FILE... [--port 8080] [--bind 127.0.0.1]: panoramas for browser clients that
// only reproject them (docs/serve.md), until SIGINT or SIGTERM.

#include "app/Commands.h"
#include "app/session/Scene.h"
#include "core/Log.h"
#include "serve/Server.h"

#include <pthread.h>
#include <csignal>

namespace pcvr::app {
namespace {

struct ServeArgs {
    std::vector<std::string> inputs;
    std::string store;
    std::uint64_t storeAbove = 0;
    bool storeAboveGiven = false;
    serve::ServerOptions options;
};

int serveScene(const ServeArgs& a) {
    auto scene = session::openInputs(
        a.inputs, a.store, a.storeAboveGiven ? std::optional(a.storeAbove) : std::nullopt);
    if (!scene) return reportError(scene.error());
    // The signals are taken by sigwait below, so every thread the server starts blocks them.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    auto server = serve::Server::start(*scene, a.options);
    if (!server) return reportError(server.error());
    logInfo("serving on http://" + a.options.bind + ":" + std::to_string((*server)->port()) +
            "/ (Ctrl-C stops)");
    int signal = 0;
    sigwait(&signals, &signal);
    logInfo("stopping on signal " + std::to_string(signal));
    return 0;
}

}  // namespace

void addServeCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand(
        "serve", "an HTTP server of panoramas and their browser client (docs/serve.md)");
    auto a = std::make_shared<ServeArgs>();
    cmd->add_option("SCENE", a->inputs,
                    "a scene file (JSON), or point cloud files and LOD stores with defaults")
        ->required();
    cmd->add_option("--port", a->options.port, "TCP port (0: any free one, logged)")
        ->check(CLI::Range(0, 65535));
    cmd->add_option("--bind", a->options.bind, "address to listen on (loopback by default)");
    cmd->add_option("--renderers", a->options.renderers,
                    "render threads, each with its own GL context and copy of the scene")
        ->check(CLI::Range(1, 64));
    cmd->add_option("--queue", a->options.queue, "requests that may wait; more are 503")
        ->check(CLI::Range(0, 1024));
    cmd->add_option("--max-width", a->options.maxWidth, "widest panorama a request may ask for")
        ->check(CLI::Range(16, 8192));
    cmd->add_option("--measurements", a->options.measurementsFile,
                    "write the shared measurements there (measurements.json) after each POST");
    addStoreOptions(*cmd, a->store, a->storeAbove, a->storeAboveGiven);
    cmd->callback([&exitCode, a] { exitCode = serveScene(*a); });
}

}  // namespace pcvr::app
