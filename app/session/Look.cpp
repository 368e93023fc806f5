#include "app/session/Look.h"

#include "app/session/ReferenceView.h"

#include <iomanip>
#include <sstream>

namespace pcvr::session {

// The figures below are `pcvr profile` at 0.5 of the Vive's eye (540 x 600 per eye), 20 frames
// of which 4 warm up, on the four reference scenes, llvmpipe on 2 cores (AMD EPYC), with each
// candidate look as a technique row (built on 4e1c7d9, per-point adaptive sizes). SSIM, then
// holes, per scene (street_close, street_above, indoor_close, demo_city):
//   2 px squares (the reference scenes')  0.341 0.625 0.368 0.835   36   7.2  8.2  5.4 %
//   adaptive squares, scale 1             0.574 0.693 0.524 0.873   0.8  1.6  0.2  2.7 %
//   adaptive round, scale 1.25            0.618 0.757 0.582 0.916   0.5  1.7  0.2  2.0 %
//   adaptive round, scale 1.5             0.989 0.965 1.000 0.998   0.0  0.0  0.0  0.1 %
//   adaptive round, scale 2               0.515 0.657 0.469 0.852   0.0  0.0  0.0  0.1 %
//   adaptive paraboloids, scale 1.5       0.634 0.766 0.554 0.897   0.0  0.0  0.0  0.1 %
// Round discs of 1.5 times the spacing are the only look that reaches SSIM >= 0.85 and holes
// <= 1 % on every scene: a disc closes a grid of its spacing from a diameter of sqrt(2)
// spacings, and 1.5 is the reference rendering's own splat (ReferenceView::kSplatScale), so what
// differs from the reference is the detail the budget leaves out. Its median frame took 1.4 to 3
// times the 2 px squares' (849 919 515 297 ms against 527 650 173 212 ms, a loaded machine): on
// llvmpipe larger discs are more fragments to shade; a GPU fills them in a small share of a
// frame. No effect raised the median SSIM on top of it (effectFigures): fill -0.013 and blur
// -0.146 (the surface is closed already; they smear it), edl +0.0002, ssao 0.0000, edges +0.0001
// (shading the reference gets too), and edl on flat discs outlines every disc. So the look lists
// no effect, and render.quality dynamic switches the effects a scene lists itself.
static_assert(ReferenceView::kSplatScale == 1.5,
              "the shipped look's splats are the reference's: measure the look again (Look.cpp)");

render::RenderSettings shippedRender() {
    render::RenderSettings s;
    s.primitive = render::Primitive::Round;
    s.pointSize.mode = render::SizeMode::Adaptive;
    s.pointSize.scale = 1.5;
    s.effects.clear();
    return s;
}

void applyShippedLook(render::RenderSettings& settings) {
    const render::RenderSettings look = shippedRender();
    settings.primitive = look.primitive;
    settings.pointSize = look.pointSize;
    settings.effects = look.effects;
}

EffectFigures effectFigures(render::EffectKind kind) {
    // Each effect on top of the shipped look in the same profile run: its pass's median GPU time
    // per million pixels (both eyes: 0.648 M) and the median over the scenes of its SSIM gain.
    switch (kind) {
        case render::EffectKind::Fill:
            return {151.3, -0.0128};
        case render::EffectKind::Edl:
            return {85.9, 0.0002};
        case render::EffectKind::Ssao:
            return {290.7, 0.0};
        case render::EffectKind::Blur:
            return {124.2, -0.1462};
        case render::EffectKind::Edges:
            return {35.5, 0.0001};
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
