#include "app/session/ReferenceView.h"

#include "core/Log.h"

#include <algorithm>
#include <string>

namespace pcvr::session {

render::RenderSettings referenceSettings(const render::RenderSettings& scene) {
    render::RenderSettings s;
    s.primitive = render::Primitive::Round;
    s.pointSize.mode = render::SizeMode::Adaptive;
    s.pointSize.scale = ReferenceView::kSplatScale;
    s.pointSize.minPx = 1.0f;
    s.pointSize.maxPx = 64.0f;
    s.color = scene.color;
    s.background = scene.background;
    s.hiddenArea = scene.hiddenArea;
    s.syncGpuTimes = true;
    s.effects = referenceEffects(scene.effects);
    return s;
}

std::vector<render::EffectSettings> referenceEffects(
    const std::vector<render::EffectSettings>& effects) {
    std::vector<render::EffectSettings> shading;
    for (const render::EffectSettings& e : effects)
        if (e.kind == render::EffectKind::Edl || e.kind == render::EffectKind::Ssao ||
            e.kind == render::EffectKind::Edges)
            shading.push_back(e);
    return shading;
}

Status ReferenceView::setEffects(const std::vector<render::EffectSettings>& effects) {
    return mRenderer->setEffects(referenceEffects(effects));
}

ReferenceView::~ReferenceView() = default;

Result<std::unique_ptr<ReferenceView>> ReferenceView::create(
    const Scene& scene, std::vector<glm::vec2> leftHiddenArea) {
    std::unique_ptr<ReferenceView> r(new ReferenceView());
    auto renderer = render::StereoRenderer::create(referenceSettings(scene.render));
    if (!renderer) return renderer.error();
    r->mRenderer = std::move(renderer).value();
    if (scene.render.hiddenArea) r->mRenderer->setHiddenArea(0, std::move(leftHiddenArea));
    render::StoreCloudsSettings streaming;
    streaming.synchronous = true;
    streaming.color = scene.render.color;
    streaming.adaptiveSpacing = true;
    streaming.pointsPerPixel = 1e12;  // refine while the budget lasts: to the leaves
    streaming.budgetPoints = kMaxPoints;
    streaming.maxBudgetPoints = kMaxPoints;
    // The reference never moves: walking in place keeps its locomotion from needing a pick.
    locomotion::Config still;
    still.technique = locomotion::Technique::RealWalking;
    auto clouds = SessionClouds::load(scene, still, *r->mRenderer, streaming);
    if (!clouds) return clouds.error();
    r->mClouds = std::move(clouds).value();
    if (r->mClouds.stores && r->mClouds.pointsLoaded > kMaxPoints)
        logWarn("render.accuracy: the clouds hold " + std::to_string(r->mClouds.pointsLoaded) +
                " points; the reference draws at most " + std::to_string(kMaxPoints) +
                " store points per frame, at the detail that fits");
    return r;
}

Result<render::Accuracy> ReferenceView::measure(const View& view,
                                                const render::StereoRenderer& frame,
                                                int viewIndex) {
    auto times = mClouds.render(*mRenderer, std::span(&view, 1));
    if (!times) return times.error();
    return render::measureAccuracy(frame.readColor(viewIndex), frame.readDepth(viewIndex),
                                   mRenderer->readColor(0), mRenderer->readDepth(0));
}

}  // namespace pcvr::session
