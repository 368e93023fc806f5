#include "hmd/HmdFactory.h"

#include <cstdlib>

namespace pcvr::hmd {

bool needsWindow(const HmdSpec& spec) {
    switch (spec.kind) {
        case HmdKind::Desktop:
            return true;
        case HmdKind::OpenXr: {
            const auto set = [](const char* name) {
                const char* v = std::getenv(name);
                return v != nullptr && *v != '\0';
            };
            return set("DISPLAY") || set("WAYLAND_DISPLAY");
        }
        case HmdKind::Simulated:
            return false;
    }
    return false;
}

Result<HmdSpec> parseHmdSpec(const std::string& text) {
    HmdSpec spec;
    if (text == "desktop") {
        spec.kind = HmdKind::Desktop;
    } else if (text == "openxr") {
        spec.kind = HmdKind::OpenXr;
    } else if (text.rfind("sim:", 0) == 0 && text.size() > 4) {
        spec.kind = HmdKind::Simulated;
        spec.trace = text.substr(4);
    } else {
        return badInput("", "--hmd",
                        "'" + text + "' is not a headset (desktop, openxr or sim:TRACE)");
    }
    return spec;
}

Result<std::unique_ptr<Hmd>> createHmd(const HmdRequest& r) {
    auto profile = profileByName(r.profile, r.ipdM);
    if (!profile)
        return Error{ErrorKind::BadInput, r.sceneFile, "hmd.profile", profile.error().what};
    switch (r.spec.kind) {
        case HmdKind::Simulated: {
            Result<Trace> trace = r.trace ? Result<Trace>(*r.trace) : loadTrace(r.spec.trace);
            if (!trace) return trace.error();
            // The trace's effects and the scene's together; none: the ideal headset.
            auto effects =
                resolveEffects(trace->effects, r.spec.trace.string(), r.sceneEffects, r.sceneFile);
            if (!effects) return effects.error();
            return std::unique_ptr<Hmd>(std::make_unique<SimulatedHmd>(*profile, std::move(*trace),
                                                                       r.frameLimit, *effects));
        }
        case HmdKind::Desktop: {
            DesktopOptions options;
            options.frameLimit = r.frameLimit;
            options.mirror = r.deskMirror;
            auto desk = DesktopHmd::create(r.window, *profile, nullptr, options);
            if (!desk) return desk.error();
            return std::unique_ptr<Hmd>(std::move(*desk));
        }
        case HmdKind::OpenXr: {
            OpenXrOptions options;
            options.frameLimit = r.frameLimit;
            return createOpenXrHmd(r.window, options);
        }
    }
    return badInput("", "--hmd", "unknown headset kind");
}

}  // namespace pcvr::hmd
