#include "app/session/Look.h"

#include <iomanip>
#include <sstream>

namespace pcvr::session {

render::RenderSettings shippedRender() {
    // TODO(measure): chosen from the profile's Pareto front once adaptive sizes are per point.
    render::RenderSettings s;
    s.primitive = render::Primitive::Round;
    s.pointSize.mode = render::SizeMode::Adaptive;
    s.effects = {render::effectOf(render::EffectKind::Fill),
                 render::effectOf(render::EffectKind::Edl)};
    return s;
}

void applyShippedLook(render::RenderSettings& settings) {
    const render::RenderSettings look = shippedRender();
    settings.primitive = look.primitive;
    settings.pointSize = look.pointSize;
    settings.effects = look.effects;
}

EffectFigures effectFigures(render::EffectKind kind) {
    // TODO(measure)
    switch (kind) {
        case render::EffectKind::Fill:
            return {10.0, 0.01};
        case render::EffectKind::Edl:
            return {10.0, 0.05};
        case render::EffectKind::Ssao:
            return {20.0, 0.005};
        case render::EffectKind::Blur:
            return {10.0, 0.01};
        case render::EffectKind::Edges:
            return {5.0, -0.05};
    }
    return {};
}

std::vector<render::QualityStep> qualitySteps(const std::vector<render::EffectSettings>& effects,
                                              double pixels) {
    std::vector<render::QualityStep> steps;
    for (const render::EffectSettings& e : effects) {
        const EffectFigures f = effectFigures(e.kind);
        steps.push_back(
            {std::string(render::nameOf(e.kind)), f.msPerMegapixel * pixels / 1e6, f.ssimGain});
    }
    return steps;
}

namespace {

render::QualitySettings qualitySettings(double targetMs) {
    render::QualitySettings s;
    s.targetMs = targetMs;
    return s;
}

}  // namespace

AdaptiveEffects::AdaptiveEffects(std::vector<render::EffectSettings> effects, double targetMs,
                                 double pixels)
    : mEffects(std::move(effects)),
      mController(qualitySettings(targetMs), qualitySteps(mEffects, pixels)) {}

std::vector<render::EffectSettings> AdaptiveEffects::current() const {
    std::vector<render::EffectSettings> on;
    for (std::size_t i = 0; i < mEffects.size(); ++i)
        if (mController.isOn(i)) on.push_back(mEffects[i]);
    return on;
}

void AdaptiveEffects::drew(std::uint64_t frame, std::uint64_t points, double cpuMs) {
    mController.drew(frame, points, cpuMs);
}

bool AdaptiveEffects::measured(std::uint64_t frame, double gpuMs, TimeNs nowNs,
                               const render::PointPressure& pressure) {
    const std::size_t before = mController.level();
    const double frameMs = mController.smoothedMs();
    if (!mController.measured(frame, gpuMs, nowNs, pressure)) return false;
    const std::size_t level = mController.level();
    // The step switched: the last one on after a raise, the one after the new last on a drop.
    const std::size_t step = mController.order()[level > before ? before : level];
    std::ostringstream what;
    what << std::fixed << std::setprecision(1);
    what << mController.steps()[step].name << (level > before ? " on" : " off") << " (frame "
         << frameMs << " ms of " << mController.settings().targetMs << ", "
         << (pressure.budgetBound ? "points short, " : "") << "cost " << mController.costMs(step)
         << " ms)";
    mLastChange = what.str();
    return true;
}

}  // namespace pcvr::session
