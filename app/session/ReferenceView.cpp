#include "app/session/ReferenceView.h"

#include "core/Log.h"

#include <algorithm>
#include <sstream>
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

const ReferenceCache::Entry* ReferenceCache::find(const std::string& key) const {
    auto it = mEntries.find(key);
    return it == mEntries.end() ? nullptr : &it->second;
}

void ReferenceCache::put(const std::string& key, Entry entry) {
    mEntries[key] = std::move(entry);
}

Result<std::unique_ptr<ReferenceView>> ReferenceView::create(
    const Scene& scene, std::vector<glm::vec2> leftHiddenArea,
    std::shared_ptr<ReferenceCache> cache) {
    std::unique_ptr<ReferenceView> r(new ReferenceView());
    auto renderer = render::StereoRenderer::create(referenceSettings(scene.render));
    if (!renderer) return renderer.error();
    r->mRenderer = std::move(renderer).value();
    if (scene.render.hiddenArea) r->mRenderer->setHiddenArea(0, std::move(leftHiddenArea));
    r->mCache = std::move(cache);
    r->mScene = scene;
    return r;
}

namespace {

Status loadClouds(const Scene& scene, render::StereoRenderer& renderer, SessionClouds& out) {
    render::StoreCloudsSettings streaming;
    streaming.synchronous = true;
    streaming.color = scene.render.color;
    streaming.adaptiveSpacing = true;
    streaming.pointsPerPixel = ReferenceView::kPointsPerPixel;  // to the leaves, while it lasts
    streaming.budgetPoints = ReferenceView::kMaxPoints;
    streaming.maxBudgetPoints = ReferenceView::kMaxPoints;
    // The reference never moves: walking in place keeps its locomotion from needing a pick.
    locomotion::Config still;
    still.technique = locomotion::Technique::RealWalking;
    auto clouds = SessionClouds::load(scene, still, renderer, streaming);
    if (!clouds) return clouds.error();
    out = std::move(clouds).value();
    if (out.stores && out.pointsLoaded > ReferenceView::kMaxPoints)
        logWarn("render.accuracy: the clouds hold " + std::to_string(out.pointsLoaded) +
                " points; the reference draws at most " +
                std::to_string(ReferenceView::kMaxPoints) +
                " store points per frame, at the detail that fits");
    return Ok{};
}

void hexTo(std::ostream& o, double v) {
    o << std::hexfloat << v << ' ';
}

}  // namespace

std::string ReferenceView::keyOf(const View& view) const {
    std::ostringstream k;
    const Pose& p = view.eyeInWorld;
    for (double v : {p.position.x, p.position.y, p.position.z, p.orientation.w, p.orientation.x,
                     p.orientation.y, p.orientation.z, view.fov.left, view.fov.right, view.fov.up,
                     view.fov.down, view.nearM})
        hexTo(k, v);
    k << view.width << 'x' << view.height << ' ';
    const render::RenderSettings& s = mRenderer->settings();
    k << static_cast<int>(s.color.mode) << ' ' << s.hiddenArea << ' ';
    for (int i = 0; i < 3; ++i) hexTo(k, s.background[i]), hexTo(k, s.color.constant[i]);
    for (const render::EffectSettings& e : s.effects) {
        k << render::nameOf(e.kind) << ' ';
        for (double v :
             {e.edl.strength, e.edl.radiusPx, double(e.edl.neighbors), double(e.ssao.samples),
              e.ssao.radiusM, e.ssao.strength, double(e.ssao.blurPx), e.edges.threshold,
              e.edges.strength, double(e.edges.widthPx), double(e.edges.color.r),
              double(e.edges.color.g), double(e.edges.color.b)})
            hexTo(k, v);
    }
    return k.str();
}

Result<render::Accuracy> ReferenceView::measure(const View& view,
                                                const render::StereoRenderer& frame,
                                                int viewIndex) {
    const std::string key = mCache ? keyOf(view) : std::string();
    const ReferenceCache::Entry* hit = mCache ? mCache->find(key) : nullptr;
    ReferenceCache::Entry drawn;
    if (!hit) {
        if (!mLoaded) {
            PCVR_TRY(loadClouds(mScene, *mRenderer, mClouds));
            mLoaded = true;
        }
        auto times = mClouds.render(*mRenderer, std::span(&view, 1));
        if (!times) return times.error();
        drawn = {mRenderer->readColor(0), mRenderer->readDepth(0)};
        if (mCache) {
            mCache->put(key, drawn);
            hit = mCache->find(key);
        } else {
            hit = &drawn;
        }
    }
    return render::measureAccuracy(frame.readColor(viewIndex), frame.readDepth(viewIndex),
                                   hit->color, hit->depth);
}

}  // namespace pcvr::session
