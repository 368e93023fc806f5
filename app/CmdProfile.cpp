// pcvr profile [SCENE...] --out DIR [--quick]: what each technique costs and buys, as a report
// (app/session/Profile.h, docs/profile.md).

#include "app/Commands.h"
#include "app/session/Profile.h"
#include "app/session/Scene.h"
#include "core/Log.h"
#include "scenes/Embedded.h"

#include <filesystem>
#include <iostream>

namespace pcvr::app {
namespace {

struct ProfileArgs {
    std::vector<std::string> inputs;
    std::string out;
    bool quick = false;
    std::string trace;
    std::int64_t frames = 0;
    std::int64_t warmup = 0;
    double scale = 0.0;
};

/** The bundled reference scenes, profiled when no scene is named. */
const std::vector<std::string> kReferenceScenes = {"street_close", "street_above", "indoor_close",
                                                   "demo_city"};

/** A bundled scene's name ("street_close"), a scene file, or a point cloud file or store. */
Result<session::ProfileScene> sceneOf(const std::string& input) {
    const std::filesystem::path path(input);
    if (const char* text = path.has_extension() || input.find('/') != std::string::npos
                               ? nullptr
                               : scenes::find(input + ".json")) {
        auto doc = nlohmann::json::parse(text, nullptr, false);
        auto scene = session::parseScene(doc, input + ".json", ".");
        if (!scene) return scene.error();
        return session::ProfileScene{input, *scene};
    }
    auto scene = session::openInputs({input});
    if (!scene) return scene.error();
    return session::ProfileScene{path.stem().string(), *scene};
}

int profile(const ProfileArgs& a) {
    std::vector<session::ProfileScene> scenes;
    for (const std::string& input : a.inputs.empty() ? kReferenceScenes : a.inputs) {
        auto s = sceneOf(input);
        if (!s) return reportError(s.error());
        scenes.push_back(std::move(*s));
    }
    session::ProfileOptions options;
    options.quick = a.quick;
    options.trace = a.trace;
    options.frames = a.frames;
    options.warmup = a.warmup;
    options.resolutionScale = a.scale;
    // Each run's sessions log their first frame; the profile's own progress is what matters.
    const LogLevel level = logLevel();
    setLogLevel(LogLevel::Warn);
    auto result = session::runProfile(scenes, options, [](const std::string& what) {
        std::cerr << "pcvr profile: " << what << "\n";
    });
    setLogLevel(level);
    if (!result) return reportError(result.error());
    if (Status s = session::writeProfileReport(*result, a.out); !s) return reportError(s.error());
    logInfo("profile of " + std::to_string(scenes.size()) + " scenes written to " + a.out +
            "/report.md");
    return 0;
}

}  // namespace

void addProfileCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand(
        "profile", "what each technique costs in time and buys in accuracy: DIR/report.md");
    auto a = std::make_shared<ProfileArgs>();
    cmd->add_option("SCENE", a->inputs,
                    "bundled scene names (street_close...), scene files, or point cloud files "
                    "and stores; none: the four bundled reference scenes");
    cmd->add_option("--out", a->out, "output folder")->required();
    cmd->add_flag("--quick", a->quick,
                  "6 frames per run at 0.15 of the headset's eye size (about two minutes)");
    cmd->add_option("--trace", a->trace,
                    "a trace or script for every scene (default: a bundled look-around)");
    cmd->add_option("--frames", a->frames, "frames per run, warm-up included")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--warmup", a->warmup,
                    "frames of each run not counted (default: the mode's, at most a quarter)")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--scale", a->scale, "eye size as a fraction of the headset's")
        ->check(CLI::Range(0.05, 2.0));
    cmd->callback([&exitCode, a] { exitCode = profile(*a); });
}

}  // namespace pcvr::app
