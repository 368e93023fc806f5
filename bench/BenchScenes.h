#pragma once
// What the whole-program benchmarks share: the bundled reference scenes (or a path, opened as
// `pcvr view` would) replayed on a simulated Vive along a bundled look-around.

#include "app/session/Profile.h"
#include "app/session/Scene.h"
#include "app/session/Session.h"
#include "core/Log.h"
#include "hmd/HmdFactory.h"
#include "hmd/Trace.h"
#include "render/GlContext.h"
#include "scenes/Embedded.h"

#include <functional>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace pcvr::bench {

inline std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> out;
    std::stringstream in(s);
    for (std::string part; std::getline(in, part, sep);) out.push_back(part);
    return out;
}

/** A bundled scene by name ("street_close"), or a path: a scene file or point cloud files. */
inline Result<session::Scene> bundledScene(const std::string& name) {
    if (name.find('/') != std::string::npos) return session::openInputs({name});
    const char* text = scenes::find(name + ".json");
    if (!text) return badInput(name, "", "no bundled scene of that name");
    return session::parseScene(nlohmann::json::parse(text), name + ".json", ".");
}

/** Runs frames of scene on a simulated Vive along bench_look (bench_look_down for scenes seen
 *  from above); each frame's result to sink. replay: synchronous streaming, fixed budget unless
 *  the scene says otherwise. */
inline Status runScene(const session::Scene& scene, std::int64_t frames, bool replay,
                       const std::function<void(const session::FrameResult&)>& sink) {
    const std::string traceName = scene.file.string().find("above") != std::string::npos ||
                                          scene.file.string().find("city") != std::string::npos
                                      ? "traces/bench_look_down.json"
                                      : "traces/bench_look.json";
    auto trace = hmd::parseTrace(nlohmann::json::parse(scenes::find(traceName)), traceName);
    if (!trace) return trace.error();
    hmd::HmdRequest request;
    request.spec = hmd::HmdSpec{hmd::HmdKind::Simulated, traceName};
    request.trace = std::move(*trace);
    request.profile = scene.hmdProfile;
    request.frameLimit = frames;
    auto hmd = hmd::createHmd(request);
    if (!hmd) return hmd.error();
    session::SessionOptions options;
    options.replay = replay;
    auto s = session::Session::create(scene, **hmd, options);
    if (!s) return s.error();
    auto ran = (*s)->run([&](const hmd::FrameInput&, const session::FrameResult& r) {
        sink(r);
        return Status(Ok{});
    });
    if (!ran) return ran.error();
    return Ok{};
}

/** The headless GL context a benchmark draws in, with its renderer and the CPU named on
 *  stdout; null (the reason on stderr) when there is none. Quiets the sessions' info log. */
inline std::unique_ptr<render::GlContext> benchContext() {
    setLogLevel(LogLevel::Warn);
    auto context = render::GlContext::createHeadless();
    if (!context) {
        std::cerr << context.error().message() << "\n";
        return nullptr;
    }
    std::cout << "GL_RENDERER: " << (*context)->rendererName()
              << "; CPU: " << session::cpuModelName() << ", " << std::thread::hardware_concurrency()
              << " threads\n";
    return std::move(context).value();
}

}  // namespace pcvr::bench
