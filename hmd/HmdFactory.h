#pragma once
// One place that turns the command line's --hmd into a headset: sim:TRACE, desktop, openxr.

#include "hmd/DesktopHmd.h"
#include "hmd/OpenXrHmd.h"
#include "hmd/SimulatedHmd.h"

#include <filesystem>
#include <memory>
#include <optional>

struct GLFWwindow;

namespace pcvr::hmd {

enum class HmdKind { Simulated, Desktop, OpenXr };

/** A parsed --hmd argument. */
struct HmdSpec {
    HmdKind kind = HmdKind::Desktop;
    std::filesystem::path trace;  ///< Simulated: the trace (JSON or .pcvrscript)
};

/** "sim:TRACE", "desktop" or "openxr"; anything else (or "sim:" without a trace) is BadInput
 *  naming the three. */
Result<HmdSpec> parseHmdSpec(const std::string& text);

/** Whether the headset gets a window (whose GL context is then the renderer's): the desktop
 *  always; OpenXR where there is a display to open one on (it mirrors the left eye; without a
 *  display the session binds a headless EGL context); a simulated headset never. */
bool needsWindow(const HmdSpec& spec);

/** Everything the factory needs besides the spec: the scene's headset settings. */
struct HmdRequest {
    HmdSpec spec;
    /** Simulated: a trace already loaded (a bundled one), used instead of reading spec.trace,
     *  which then only names it in errors. */
    std::optional<Trace> trace;
    std::string profile = "vive";  ///< headset profile (simulated and desktop eyes)
    double ipdM = 0.0;             ///< > 0 overrides the profile's IPD
    nlohmann::json sceneEffects;   ///< the scene's hmd.effects (simulated only); null: none
    std::string sceneFile;         ///< for errors in sceneEffects
    std::int64_t frameLimit = 0;   ///< > 0: the session ends after that many frames
    GLFWwindow* window = nullptr;  ///< needed when needsWindow(spec); not owned
    DeskMirror deskMirror = DeskMirror::Mono;  ///< desktop: what the window shows
};

/** The headset asked for. A simulated headset loads its trace and applies the effects of the
 *  trace header and the scene together (resolveEffects). Errors: BadInput for a bad profile,
 *  trace or effects; MissingRuntime when the window or runtime a headset needs is missing. */
Result<std::unique_ptr<Hmd>> createHmd(const HmdRequest& request);

}  // namespace pcvr::hmd
