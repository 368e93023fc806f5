#include "app/session/Profile.h"

#include "render/Layers.h"

#include "app/session/ReferenceView.h"
#include "app/session/Session.h"
#include "core/Log.h"
#include "hmd/HmdFactory.h"
#include "hmd/Trace.h"
#include "render/GlContext.h"
#include "render/ImageMetrics.h"
#include "scenes/Embedded.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <thread>

#ifndef PCVR_VERSION
#define PCVR_VERSION "unknown"
#endif

namespace pcvr::session {
namespace {

/** The resolved options: the mode's defaults where a field is 0. */
ProfileOptions resolved(ProfileOptions o) {
    if (o.frames <= 0) o.frames = o.quick ? 4 : 30;
    if (o.warmup <= 0) {
        // The mode's, but never more than a quarter of a short run's frames (at least one).
        o.warmup = std::min<std::int64_t>(o.quick ? 1 : 5, std::max<std::int64_t>(1, o.frames / 4));
    }
    if (o.warmup >= o.frames) o.warmup = o.frames - 1;
    if (o.resolutionScale <= 0.0) o.resolutionScale = o.quick ? 0.1 : 0.5;
    if (o.maxBudgetPoints == 0 && o.quick) o.maxBudgetPoints = 300'000;
    return o;
}

/** The simulated headset a run replays: the options' trace, else a bundled look-around. */
Result<std::unique_ptr<hmd::Hmd>> headsetFor(const ProfileScene& s, const ProfileOptions& o) {
    hmd::HmdRequest request;
    request.profile = s.scene.hmdProfile;
    request.ipdM = s.scene.ipdM;
    request.sceneEffects = s.scene.hmdEffects;
    request.sceneFile = s.scene.file.string();
    request.frameLimit = o.frames;
    if (!o.trace.empty()) {
        request.spec = hmd::HmdSpec{hmd::HmdKind::Simulated, o.trace.string()};
    } else {
        const std::string name = s.scene.file.string();
        const std::string traceName =
            name.find("above") != std::string::npos || name.find("city") != std::string::npos
                ? "traces/bench_look_down.json"
                : "traces/bench_look.json";
        const char* text = scenes::find(traceName);
        if (!text) return Error{ErrorKind::Other, traceName, "", "not bundled in this build"};
        auto trace = hmd::parseTrace(nlohmann::json::parse(text), traceName);
        if (!trace) return trace.error();
        request.spec = hmd::HmdSpec{hmd::HmdKind::Simulated, traceName};
        request.trace = std::move(*trace);
    }
    return hmd::createHmd(request);
}

/** Replays scene; every frame after warm-up into frames, and sink (may be empty) for each. */
Status replayFrames(const ProfileScene& s, const Scene& scene, const ProfileOptions& o,
                    const std::shared_ptr<ReferenceCache>& cache, std::vector<ProfileFrame>& frames,
                    const std::function<void(const FrameResult&, Session&)>& sink = {}) {
    auto hmd = headsetFor(s, o);
    if (!hmd) return hmd.error();
    SessionOptions options;
    options.referenceCache = cache;
    auto session = Session::create(scene, **hmd, options);
    if (!session) return session.error();
    Session& ses = **session;
    auto ran = ses.run([&](const hmd::FrameInput& in, const FrameResult& r) {
        if (sink) sink(r, ses);
        if (in.frameIndex < o.warmup) return Status(Ok{});
        ProfileFrame f;
        f.frame = in.frameIndex;
        f.ms = r.cpuMs;
        f.gpuMs = r.times.gpuMs;
        for (const render::PassTime& p : r.times.passes) f.passMs[p.name] += p.gpuMs;
        f.points = r.times.pointsDrawn;
        f.nodes = r.nodes;
        f.budget = r.budget;
        f.targetMs = r.targetMs;
        if (r.accuracy) {
            f.holes = r.accuracy->holes;
            f.psnrDb = r.accuracy->psnrDb;
            f.ssim = r.accuracy->ssim;
        }
        frames.push_back(std::move(f));
        return Status(Ok{});
    });
    if (!ran) return ran.error();
    return Ok{};
}

double medianOf(std::vector<double> v) {
    return spreadOf(std::move(v)).median;
}

template <typename F>
std::vector<double> collect(const std::vector<ProfileFrame>& frames, F field) {
    std::vector<double> v;
    v.reserve(frames.size());
    for (const ProfileFrame& f : frames) v.push_back(field(f));
    return v;
}

/** The scene as every run of the profile sees it: a fixed budget and effects, the mode's eye
 *  size, accuracy on. */
Scene profiled(const Scene& scene, const ProfileOptions& o) {
    Scene s = scene;
    s.budgetMode = BudgetMode::Fixed;
    s.quality = QualityMode::Fixed;
    s.resolutionScale = o.resolutionScale;
    s.accuracy = true;
    if (o.maxBudgetPoints > 0) s.budgetPoints = std::min(s.budgetPoints, o.maxBudgetPoints);
    return s;
}

Status precisionRows(const ProfileScene& s, const Scene& base, const ProfileOptions& o,
                     const Box3d& bounds, std::vector<PrecisionRow>& out) {
    ProfileOptions one = o;
    one.frames = 1;
    one.warmup = 0;
    const glm::dvec3 centre = bounds.empty() ? glm::dvec3(0.0) : bounds.center();
    const glm::dvec3 far(1e7 - centre.x, 1e7 - centre.y, 0.0);
    struct Case {
        render::Coordinates coordinates;
        glm::dvec3 shift;
    };
    const std::vector<Case> cases = {{render::Coordinates::CameraRelative, glm::dvec3(0.0)},
                                     {render::Coordinates::WorldFloat, glm::dvec3(0.0)},
                                     {render::Coordinates::CameraRelative, far},
                                     {render::Coordinates::WorldFloat, far}};
    render::Image home;
    for (const Case& c : cases) {
        Scene scene = base;
        scene.accuracy = false;
        scene.render.method = render::RenderMethod::Points;  // the float pipeline is GL_POINTS'
        scene.render.coordinates = c.coordinates;
        scene.render.worldShift = c.shift;
        scene.render.effects.clear();
        render::Image image;
        std::vector<ProfileFrame> frames;
        PCVR_TRY(
            replayFrames(s, scene, one, nullptr, frames, [&](const FrameResult&, Session& session) {
                image = session.renderer().readColor(0);
            }));
        if (!home.valid()) home = image;
        PrecisionRow row;
        row.scene = s.name;
        row.coordinates = c.coordinates == render::Coordinates::CameraRelative ? "camera-relative"
                                                                               : "world float";
        row.shiftM = glm::length(c.shift);
        row.differing = render::compareImages(image, home, 8).differingFraction;
        row.psnrDb = render::psnrDb(image, home);
        out.push_back(row);
    }
    return Ok{};
}

}  // namespace

std::string cpuModelName() {
    std::ifstream in("/proc/cpuinfo");
    for (std::string line; std::getline(in, line);)
        if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
    return "unknown CPU";
}

Spread spreadOf(std::vector<double> values) {
    if (values.empty()) return {};
    std::sort(values.begin(), values.end());
    const auto at = [&](double q) {
        // Nearest rank: the smallest value with at least q of the values at or below it.
        const auto rank = static_cast<std::size_t>(std::ceil(q * values.size()));
        return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
    };
    Spread s;
    const std::size_t n = values.size();
    s.median = n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
    if (n % 2 == 0 && std::isinf(values[n / 2 - 1]) && values[n / 2 - 1] == values[n / 2])
        s.median = values[n / 2];  // inf + inf is fine, but keep it exact
    s.p95 = at(0.95);
    return s;
}

std::vector<Technique> profileTechniques() {
    using namespace render;
    const auto fx = [](std::vector<EffectSettings> list) {
        return [list](Scene& s) { s.render.effects = list; };
    };
    // Ground, vegetation and buildings as layers (the generated scans' classes): drawn with the
    // layer shader; vegetation shown or hidden, or the context of a focus technique.
    const auto layered = [](FocusTechnique technique, bool vegetationShown) {
        return [technique, vegetationShown](Scene& s) {
            const auto layer = [](const char* name, std::vector<std::uint8_t> classes,
                                  LayerPriority priority) {
                LayerSettings l;
                l.name = name;
                l.select.classes = std::move(classes);
                l.priority = priority;
                return l;
            };
            const bool focus = technique != FocusTechnique::None;
            const LayerPriority other = focus ? LayerPriority::Focus : LayerPriority::Neutral;
            s.render.layers = {
                layer("ground", {2}, other),
                layer("vegetation", {3, 4, 5}, focus ? LayerPriority::Context : other),
                layer("buildings", {6}, other)};
            s.render.layers[1].visible = vegetationShown;
            s.render.focus.technique = technique;
            if (s.render.method == RenderMethod::Compute) s.render.method = RenderMethod::Points;
        };
    };
    // A layer technique with four samples per pixel: focus targets multisampled like the frame,
    // each sample tested (docs/layers.md).
    const auto msaa4 = [](std::function<void(Scene&)> apply) {
        return [apply](Scene& s) {
            apply(s);
            s.render.msaa = 4;
        };
    };
    const auto lens = [layered](Scene& s) {
        // The context of "mask", seen through a cone from each eye through the tool hand (the
        // trace's hand, below and left of the head).
        layered(FocusTechnique::Mask, true)(s);
        s.render.focus.technique = FocusTechnique::None;
        s.interaction.tool = interaction::Tool::Lens;
        s.interaction.lens.shape = interaction::LensShape::Cone;
        s.interaction.lens.radiusM = 0.15;
    };
    return {
        {"default", "baseline", [](Scene&) {}},
        {"shipped default", "baseline", [](Scene& s) { applyShippedLook(s.render); }},
        {"hidden-area mesh", "speed-up", [](Scene& s) { s.render.hiddenArea = true; }},
        {"unordered nodes", "speed-up", [](Scene& s) { s.nodeOrder = NodeOrder::Unordered; }},
        {"front-to-back nodes", "speed-up", [](Scene& s) { s.nodeOrder = NodeOrder::FrontToBack; }},
        {"single-pass stereo", "speed-up",
         [](Scene& s) { s.render.stereo = StereoMode::SinglePass; }},
        {"compute rasterizer", "method", [](Scene& s) { s.render.method = RenderMethod::Compute; }},
        {"compute rasterizer (high quality)", "method",
         [](Scene& s) {
             s.render.method = RenderMethod::Compute;
             s.render.computeQuality = ComputeQuality::High;
         }},
        {"round splats", "primitive", [](Scene& s) { s.render.primitive = Primitive::Round; }},
        {"paraboloids", "primitive", [](Scene& s) { s.render.primitive = Primitive::Paraboloid; }},
        {"attenuated sizes", "size",
         [](Scene& s) { s.render.pointSize.mode = SizeMode::Attenuated; }},
        {"adaptive sizes", "size", [](Scene& s) { s.render.pointSize.mode = SizeMode::Adaptive; }},
        {"MSAA x4", "anti-aliasing", [](Scene& s) { s.render.msaa = 4; }},
        {"no effects", "effect", fx({})},
        {"fill", "effect", fx({render::effectOf(EffectKind::Fill)})},
        {"edl", "effect", fx({render::effectOf(EffectKind::Edl)})},
        {"ssao", "effect", fx({render::effectOf(EffectKind::Ssao)})},
        {"blur", "effect", fx({render::effectOf(EffectKind::Blur)})},
        {"edges", "effect", fx({render::effectOf(EffectKind::Edges)})},
        {"all effects", "effect",
         fx({render::effectOf(EffectKind::Fill), render::effectOf(EffectKind::Ssao),
             render::effectOf(EffectKind::Edl), render::effectOf(EffectKind::Blur),
             render::effectOf(EffectKind::Edges)})},
        {"layers", "layers", layered(FocusTechnique::None, true)},
        {"layer hidden", "layers", layered(FocusTechnique::None, false)},
        {"mask", "layers", layered(FocusTechnique::Mask, true)},
        {"blend", "layers", layered(FocusTechnique::Blend, true)},
        {"halo", "layers", layered(FocusTechnique::Halo, true)},
        {"blueprint", "layers", layered(FocusTechnique::Blueprint, true)},
        {"lens", "layers", lens},
        {"layers (MSAA x4)", "layers", msaa4(layered(FocusTechnique::None, true))},
        {"mask (MSAA x4)", "layers", msaa4(layered(FocusTechnique::Mask, true))},
        {"blend (MSAA x4)", "layers", msaa4(layered(FocusTechnique::Blend, true))},
        {"halo (MSAA x4)", "layers", msaa4(layered(FocusTechnique::Halo, true))},
        {"blueprint (MSAA x4)", "layers", msaa4(layered(FocusTechnique::Blueprint, true))},
        {"lens (MSAA x4)", "layers", msaa4(lens)},
        {"reference rendering", "reference",
         [](Scene& s) {
             s.render = referenceSettings(s.render);
             s.budgetPoints = ReferenceView::kMaxPoints;
             s.pointsPerPixel = ReferenceView::kPointsPerPixel;
         }},
    };
}

Result<ProfileResult> runProfile(const std::vector<ProfileScene>& scenes,
                                 const ProfileOptions& options,
                                 const std::function<void(const std::string&)>& progress) {
    const ProfileOptions o = resolved(options);
    auto context = render::GlContext::createHeadless();
    if (!context) return context.error();
    ProfileResult result;
    result.options = o;
    result.machine.glRenderer = (*context)->rendererName();
    result.machine.cpu = cpuModelName();
    result.machine.cores = std::thread::hardware_concurrency();
    result.machine.version = PCVR_VERSION;
    const auto say = [&](const std::string& what) {
        if (progress) progress(what);
    };
    const std::vector<Technique> techniques = profileTechniques();
    for (const ProfileScene& s : scenes) {
        result.scenes.push_back(s.name);
        const Scene base = profiled(s.scene, o);
        // Every technique replays the same views: each view's reference is drawn once.
        const auto cache = std::make_shared<ReferenceCache>();
        bool hasStores = false;
        Box3d bounds;
        {
            // A run before the measured ones: the scene's data into the page cache, the
            // driver's shaders compiled, its references drawn, so the first technique measured
            // pays no more than the others.
            say(s.name + ": warm-up");
            std::vector<ProfileFrame> ignored;
            PCVR_TRY(replayFrames(s, base, o, cache, ignored));
        }
        for (const Technique& t : techniques) {
            say(s.name + ": " + t.name);
            Scene scene = base;
            t.apply(scene);
            ProfileRow row;
            row.scene = s.name;
            row.technique = t.name;
            row.group = t.group;
            PCVR_TRY(replayFrames(
                s, scene, o, cache, row.frames, [&](const FrameResult& r, Session& ses) {
                    hasStores = hasStores || r.storeTimes.has_value();
                    bounds = ses.clouds().bounds;
                    if (result.machine.eyeSize.empty())
                        result.machine.eyeSize = std::to_string(r.views[0].width) + "x" +
                                                 std::to_string(r.views[0].height);
                }));
            row.ms = spreadOf(collect(row.frames, [](const ProfileFrame& f) { return f.ms; }));
            std::map<std::string, std::vector<double>> passes;
            for (const ProfileFrame& f : row.frames)
                for (const auto& [name, ms] : f.passMs) passes[name].push_back(ms);
            for (auto& [name, values] : passes) row.passMs[name] = spreadOf(values);
            row.points = medianOf(collect(
                row.frames, [](const ProfileFrame& f) { return static_cast<double>(f.points); }));
            row.nodes = medianOf(collect(
                row.frames, [](const ProfileFrame& f) { return static_cast<double>(f.nodes); }));
            row.holes =
                medianOf(collect(row.frames, [](const ProfileFrame& f) { return f.holes; }));
            row.psnrDb =
                medianOf(collect(row.frames, [](const ProfileFrame& f) { return f.psnrDb; }));
            row.ssim = medianOf(collect(row.frames, [](const ProfileFrame& f) { return f.ssim; }));
            result.rows.push_back(std::move(row));
        }
        if (hasStores) {
            const std::vector<double> factors =
                o.quick ? std::vector<double>{0.25, 1.0}
                        : std::vector<double>{0.1, 0.25, 0.5, 1.0, 2.0, 4.0};
            for (double k : factors) {
                const auto budget = std::max<std::uint64_t>(
                    1000, static_cast<std::uint64_t>(k * static_cast<double>(base.budgetPoints)));
                say(s.name + ": budget " + std::to_string(budget));
                Scene scene = base;
                scene.budgetPoints = std::min(budget, Scene::kMaxBudgetPoints);
                std::vector<ProfileFrame> frames;
                PCVR_TRY(replayFrames(s, scene, o, cache, frames));
                BudgetRow b;
                b.scene = s.name;
                b.budget = scene.budgetPoints;
                b.ms = spreadOf(collect(frames, [](const ProfileFrame& f) { return f.ms; }));
                b.points = medianOf(collect(
                    frames, [](const ProfileFrame& f) { return static_cast<double>(f.points); }));
                b.holes = medianOf(collect(frames, [](const ProfileFrame& f) { return f.holes; }));
                b.psnrDb =
                    medianOf(collect(frames, [](const ProfileFrame& f) { return f.psnrDb; }));
                b.ssim = medianOf(collect(frames, [](const ProfileFrame& f) { return f.ssim; }));
                result.budgets.push_back(b);
            }
        }
        say(s.name + ": numerical precision");
        PCVR_TRY(precisionRows(s, base, o, bounds, result.precision));
    }
    return result;
}

}  // namespace pcvr::session
