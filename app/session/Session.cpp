#include "app/session/Session.h"

#include "app/session/SessionOverlay.h"
#include "core/Log.h"
#include "hmd/HiddenArea.h"
#include "hmd/Profiles.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include <chrono>
#include <string>

namespace pcvr::session {
namespace {

double msSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
        .count();
}

}  // namespace

render::RenderSettings renderSettingsFor(const Scene& scene, const SessionOptions& options) {
    render::RenderSettings settings = scene.render;
    // Replays report each frame's own GPU time; they need not hold a frame rate.
    settings.syncGpuTimes = options.replay;
    // render.method auto: live sessions time both methods; replays keep the fixed rule.
    settings.measureAuto = !options.replay;
    return settings;
}

std::vector<render::EffectSettings> effectsInWorldUnits(std::vector<render::EffectSettings> effects,
                                                        double unitToMetre) {
    for (render::EffectSettings& e : effects) e.ssao.radiusM /= unitToMetre;
    return effects;
}

Scene renderInWorldUnits(Scene scene, double unitToMetre) {
    scene.render.pointSize.sizeM /= unitToMetre;
    scene.render.effects = effectsInWorldUnits(std::move(scene.render.effects), unitToMetre);
    return scene;
}

BudgetMode budgetModeFor(const Scene& scene, const SessionOptions& options) {
    return scene.budgetMode.value_or(options.replay ? BudgetMode::Fixed : BudgetMode::Dynamic);
}

render::StoreCloudsSettings storeSettingsFor(const Scene& scene, const SessionOptions& options) {
    render::StoreCloudsSettings s;
    s.synchronous = options.replay;
    s.order = scene.nodeOrder;
    s.color = scene.render.color;
    s.adaptiveSpacing = scene.render.pointSize.mode == render::SizeMode::Adaptive;
    s.pointsPerPixel = scene.pointsPerPixel;
    if (budgetModeFor(scene, options) == BudgetMode::Dynamic) {
        s.budgetPoints =
            std::clamp(scene.budgetPoints, scene.budget.minPoints, scene.budget.maxPoints);
        s.maxBudgetPoints = scene.budget.maxPoints;
    } else {
        s.budgetPoints = scene.budgetPoints;
        s.maxBudgetPoints = scene.budgetPoints;
    }
    return s;
}

std::array<View, 2> scaledViews(std::array<View, 2> views, double resolutionScale) {
    if (resolutionScale == 1.0) return views;
    for (View& v : views) {
        if (v.width <= 0 || v.height <= 0) continue;  // an eye of no size (a mono mirror)
        v.width = std::max(1, static_cast<int>(std::lround(v.width * resolutionScale)));
        v.height = std::max(1, static_cast<int>(std::lround(v.height * resolutionScale)));
    }
    return views;
}

namespace {

/** Each eye's hidden-area mesh: the headset's, or on a simulated headset without one the
 *  profile's lens. */
Result<std::array<std::vector<glm::vec2>, 2>> hiddenAreas(const Scene& scene, hmd::Hmd& hmd) {
    std::optional<hmd::HmdProfile> profile;
    if (hmd.name().rfind("sim:", 0) == 0) {
        auto p = hmd::profileByName(scene.hmdProfile);
        if (!p) return p.error();
        profile = *p;
    }
    std::array<std::vector<glm::vec2>, 2> meshes;
    for (int e = 0; e < 2; ++e) {
        const hmd::EyeInfo& eye = hmd.eye(static_cast<hmd::Eye>(e));
        meshes[e] = eye.hiddenArea.vertices;
        if (meshes[e].empty() && profile)
            meshes[e] = hmd::lensHiddenArea(eye.fov, profile->lensRadius, 64).vertices;
    }
    return meshes;
}

}  // namespace

std::vector<render::EffectSettings> toggled(const std::vector<render::EffectSettings>& effects,
                                            render::EffectKind kind) {
    std::vector<render::EffectSettings> out;
    for (const render::EffectSettings& e : effects)
        if (e.kind != kind) out.push_back(e);
    if (out.size() != effects.size()) return out;
    // Switched on with its defaults, before the first listed effect that comes later in
    // kEffectOrder (repair, then shading, then outlines), so the chain stays in a sensible order.
    const auto rank = [](render::EffectKind k) {
        return std::find(kEffectOrder.begin(), kEffectOrder.end(), k) - kEffectOrder.begin();
    };
    const render::EffectSettings added = render::effectOf(kind);
    auto at = std::find_if(out.begin(), out.end(), [&](const render::EffectSettings& e) {
        return rank(e.kind) > rank(kind);
    });
    out.insert(at, added);
    return out;
}

std::string effectList(const std::vector<render::EffectSettings>& effects) {
    std::string list;
    for (const render::EffectSettings& e : effects)
        list += (list.empty() ? "" : ", ") + std::string(render::nameOf(e.kind));
    return list.empty() ? "none" : list;
}

Result<std::unique_ptr<Session>> Session::create(const Scene& scene, hmd::Hmd& hmd,
                                                 const SessionOptions& options) {
    std::unique_ptr<Session> s(new Session(scene, hmd));
    // Lengths the scene gives in metres are metres of the data: the renderers take world units.
    auto unitToMetre = sceneUnitToMetre(scene);
    if (!unitToMetre) return unitToMetre.error();
    const Scene world = renderInWorldUnits(scene, *unitToMetre);
    auto renderer = render::StereoRenderer::create(renderSettingsFor(world, options));
    if (!renderer) return renderer.error();
    s->mRenderer = std::move(renderer).value();
    std::array<std::vector<glm::vec2>, 2> masks;
    if (scene.render.hiddenArea) {
        auto m = hiddenAreas(scene, hmd);
        if (!m) return m.error();
        masks = std::move(m).value();
        for (int e = 0; e < 2; ++e) s->mRenderer->setHiddenArea(e, masks[e]);
    }
    s->mBudgetMode = budgetModeFor(scene, options);
    s->mTargetMs = scene.budgetTargetMs.value_or(hmd.refreshHz() > 0.0 ? 1000.0 / hmd.refreshHz()
                                                                       : 1000.0 / 90.0);
    s->mLoadStart = std::chrono::steady_clock::now();
    const render::StoreCloudsSettings streaming = storeSettingsFor(scene, options);
    auto clouds = SessionClouds::load(scene, options.locomotion.value_or(scene.locomotion),
                                      *s->mRenderer, streaming);
    if (!clouds) return clouds.error();
    s->mClouds = std::move(clouds).value();
    assert(s->mClouds.unitToMetre == *unitToMetre);
    s->mPicker = std::make_unique<SessionPicker>(*s->mRenderer, s->mClouds);
    s->mTools = std::make_unique<interaction::Tools>(interaction::toolSettings(
        scene.interaction, options.locomotion.value_or(scene.locomotion).settings.rayHand));
    interaction::MenuSettings menu;
    menu.hand = 1 - s->mTools->settings().hand;
    s->mMenu = std::make_unique<interaction::Menu>(menu);
    s->mMeasurementsFile = options.measurementsFile;
    if (s->mBudgetMode == BudgetMode::Dynamic && s->mClouds.stores) {
        render::BudgetSettings budget = scene.budget;
        budget.targetMs = s->mTargetMs;
        s->mBudget.emplace(budget, streaming.budgetPoints);
        if (options.replay)
            logWarn(
                "budget.mode is dynamic in a replay: the points each frame draws depend on "
                "this machine's speed, so frames and frames.csv are machine-dependent");
    }
    s->mRig = startRig(scene, s->mClouds.bounds, s->mClouds.unitToMetre);
    if (scene.accuracy && options.replay) {
        auto reference = ReferenceView::create(world, masks[0], options.referenceCache);
        if (!reference) return reference.error();
        s->mReference = std::move(reference).value();
    } else if (scene.accuracy) {
        logWarn("render.accuracy is measured in replays only; this live session ignores it");
    }
    return s;
}

Session::~Session() = default;

namespace {

// The menu's rows, top to bottom; the post effects follow, one row each (kEffectKeys' order).
enum MenuRowId : int {
    kToolRow,
    kModeRow,
    kTriangulationRow,
    kLocomotionRow,
    kPointsRow,
    kEffectRow,
    kSaveRow = kEffectRow + static_cast<int>(kEffectKeys.size()),
};

const std::array<interaction::Tool, 4> kMenuTools{
    interaction::Tool::Measure, interaction::Tool::Tape, interaction::Tool::Transform,
    interaction::Tool::None};
const std::array<interaction::Triangulation, 2> kMenuTriangulations{
    interaction::Triangulation::AdvancingFront, interaction::Triangulation::BowyerWatson};
const std::array<render::Primitive, 3> kMenuPrimitives{
    render::Primitive::Square, render::Primitive::Round, render::Primitive::Paraboloid};

template <typename T, std::size_t N, typename Name>
interaction::MenuRow rowOf(std::string label, const std::array<T, N>& all, T current, Name name) {
    interaction::MenuRow row{std::move(label), {}, 0};
    for (std::size_t i = 0; i < N; ++i) {
        row.values.emplace_back(name(all[i]));
        if (all[i] == current) row.current = static_cast<int>(i);
    }
    return row;
}

bool listed(const std::vector<render::EffectSettings>& effects, render::EffectKind kind) {
    return std::any_of(effects.begin(), effects.end(),
                       [&](const render::EffectSettings& e) { return e.kind == kind; });
}

}  // namespace

std::vector<interaction::MenuRow> Session::menuRows() const {
    const interaction::ToolSettings& t = mTools->settings();
    std::vector<interaction::MenuRow> rows;
    rows.push_back(rowOf("tool", kMenuTools, t.tool, interaction::toolName));
    rows.push_back(rowOf(
        "measure", std::array{interaction::MeasureMode::Distance, interaction::MeasureMode::Area},
        t.measureMode, interaction::measureModeName));
    rows.push_back(rowOf("triangulation", kMenuTriangulations, t.triangulation,
                         interaction::triangulationName));
    interaction::MenuRow loco{"locomotion", {}, 0};
    const std::vector<locomotion::Technique> all = locomotion::allTechniques();
    for (std::size_t i = 0; i < all.size(); ++i) {
        loco.values.emplace_back(locomotion::techniqueName(all[i]));
        if (all[i] == mClouds.locomotion->technique()) loco.current = static_cast<int>(i);
    }
    rows.push_back(std::move(loco));
    rows.push_back(rowOf("points", kMenuPrimitives, mRenderer->settings().primitive,
                         [](render::Primitive p) { return render::nameOf(p); }));
    for (const auto& [key, kind] : kEffectKeys)
        rows.push_back({std::string(render::nameOf(kind)),
                        {"off", "on"},
                        listed(mScene.render.effects, kind) ? 1 : 0});
    const std::size_t n = mTools->measurements().size();
    rows.push_back({"save measurements",
                    {mMeasurementsFile.empty()
                         ? std::string("needs --out DIR")
                         : std::to_string(n) + " to " + mMeasurementsFile.filename().string()},
                    0});
    return rows;
}

Status Session::saveOnRequest() {
    if (mMeasurementsFile.empty()) {
        logWarn("measurements are saved where --out DIR names (pcvr view --out DIR)");
        return Ok{};
    }
    PCVR_TRY(saveMeasurements(mMeasurementsFile));
    logInfo("saved " + std::to_string(mTools->measurements().size()) + " measurements to " +
            mMeasurementsFile.string());
    return Ok{};
}

Status Session::applyMenu(const interaction::MenuChoice& choice) {
    const auto v = static_cast<std::size_t>(choice.value);
    switch (choice.row) {
        case kToolRow:
            mTools->setTool(kMenuTools.at(v));
            break;
        case kModeRow:
            mTools->setMeasureMode(v == 0 ? interaction::MeasureMode::Distance
                                          : interaction::MeasureMode::Area);
            break;
        case kTriangulationRow:
            mTools->setTriangulation(kMenuTriangulations.at(v));
            break;
        case kLocomotionRow:
            mClouds.locomotion->setTechnique(locomotion::allTechniques().at(v));
            break;
        case kPointsRow:
            PCVR_TRY(setPrimitive(kMenuPrimitives.at(v)));
            break;
        case kSaveRow:
            return saveOnRequest();
        default: {
            const render::EffectKind kind = kEffectKeys.at(choice.row - kEffectRow).second;
            if (listed(mScene.render.effects, kind) != (v == 1))
                PCVR_TRY(setEffects(toggled(mScene.render.effects, kind)));
            break;
        }
    }
    const interaction::MenuRow row = menuRows().at(static_cast<std::size_t>(choice.row));
    logInfo("menu: " + row.label + " " + row.values.at(static_cast<std::size_t>(row.current)));
    return Ok{};
}

Result<FrameResult> Session::step(const hmd::FrameInput& frameInput) {
    const auto stepStart = std::chrono::steady_clock::now();
    // The menu first: while it is open its hand's buttons are its own, not locomotion's or
    // the tools'.
    mMenu->setRows(menuRows());
    if (const auto choice = mMenu->update(frameInput)) PCVR_TRY(applyMenu(*choice));
    const hmd::FrameInput input = mMenu->withoutMenuInput(frameInput);
    // Desk keys F5 and F6: the next locomotion technique and point primitive (the tools read F2
    // to F4 themselves).
    const auto held = [](const std::vector<std::string>& keys, std::string_view k) {
        return std::find(keys.begin(), keys.end(), k) != keys.end();
    };
    if (held(input.desktop.keysDown, "F5") && !held(mPrevKeys, "F5")) {
        const std::vector<locomotion::Technique> all = locomotion::allTechniques();
        auto next = std::find(all.begin(), all.end(), mClouds.locomotion->technique());
        next = next == all.end() || next + 1 == all.end() ? all.begin() : next + 1;
        mClouds.locomotion->setTechnique(*next);
        logInfo("locomotion: " + std::string(locomotion::techniqueName(*next)));
    }
    if (held(input.desktop.keysDown, "F12") && !held(mPrevKeys, "F12")) PCVR_TRY(saveOnRequest());
    if (held(input.desktop.keysDown, "F6") && !held(mPrevKeys, "F6")) {
        const auto at = std::find(kMenuPrimitives.begin(), kMenuPrimitives.end(),
                                  mRenderer->settings().primitive);
        const std::size_t i = static_cast<std::size_t>(at - kMenuPrimitives.begin());
        PCVR_TRY(setPrimitive(kMenuPrimitives[(i + 1) % kMenuPrimitives.size()]));
        logInfo("points: " + std::string(render::nameOf(mRenderer->settings().primitive)));
    }
    // Desk keys F7 to F11 (a scripted trace presses them too) switch fill, edl, ssao, blur and
    // edges on and off; the chain is rebuilt.
    for (const auto& [key, kind] : kEffectKeys)
        if (held(input.desktop.keysDown, key) && !held(mPrevKeys, key)) {
            PCVR_TRY(setEffects(toggled(mScene.render.effects, kind)));
            logInfo(std::string("effects: ") + effectList(mScene.render.effects));
        }
    mPrevKeys = input.desktop.keysDown;
    mClouds.locomotion->update(input, mRig);
    mTools->update(input, mRig, mPicker.get());
    FrameResult r;
    r.frameIndex = input.frameIndex;
    r.displayTimeNs = input.displayTimeNs;
    r.views = scaledViews(hmd::eyeViews(mHmd, mRig, input.head.pose), mScene.resolutionScale);
    if (mClouds.stores) r.budget = mClouds.stores->budget();
    auto times = mClouds.render(*mRenderer, r.views);
    if (!times) return times.error();
    r.times = std::move(times).value();
    r.targetMs = mTargetMs;
    // Missed: the slower of the GPU side and this step's CPU side was over the target.
    r.missed = std::max(r.times.gpuValid ? r.times.gpuMs : 0.0, msSince(stepStart)) > mTargetMs;
    if (mClouds.stores) {
        std::uint64_t drawn = 0;
        for (const render::DrawNode& n : mClouds.stores->drawList()) drawn += n.points;
        r.nodes = static_cast<std::uint32_t>(mClouds.stores->drawList().size());
        if (mBudget) {
            // GPU results arrive a few frames late; the controller pairs them with the frame
            // they measure.
            // The frame's CPU side: the step so far (in a replay it has waited for the GPU too).
            mBudget->drew(r.times.frame, drawn, msSince(stepStart));
            if (r.times.gpuValid) mBudget->measured(r.times.gpuFrame, r.times.gpuMs);
            mClouds.stores->setBudget(mBudget->budget());
        }
    }
    if (mReference) {
        // After the frame's own timing: the reference is what accuracy costs, not the frame.
        const auto measureStart = std::chrono::steady_clock::now();
        auto accuracy = mReference->measure(r.views[0], *mRenderer, 0);
        if (!accuracy) return accuracy.error();
        r.accuracy = *accuracy;
        r.accuracyMs = msSince(measureStart);
    }
    r.rig = mRig;
    r.headWorld = mRig.worldPose(input.head.pose);
    // Overlays on the finished eyes (after the accuracy reference, which compares the points
    // alone); their passes are timed apart from the renderer's.
    render::OverlayScene overlay =
        overlayFor(*mTools, *mClouds.locomotion, mRig, input, mClouds.unitToMetre,
                   mScene.interaction.controllerModels);
    overlay.panel = menuPanel(*mMenu, input, mRig);
    if (!overlay.empty()) {
        if (!mOverlay) {
            auto o = render::OverlayRenderer::create();
            if (!o) return o.error();
            mOverlay = std::move(o).value();
        }
        mOverlay->draw(r.views, *mRenderer, overlay);
        r.overlayTimes = mOverlay->lastTimes();
    }
    if (mClouds.stores) r.storeTimes = mClouds.stores->lastTimes();
    if (mSteps++ == 0) {
        mFirstFrameMs = msSince(mLoadStart);
        std::string split;
        if (r.storeTimes) {
            const render::StoreFrameTimes& t = *r.storeTimes;
            split = " (stores: select " + std::to_string(t.selectMs) + " ms, read " +
                    std::to_string(t.streamMs) + " ms, upload " + std::to_string(t.uploadMs) +
                    " ms for " + std::to_string(t.uploads) + " nodes of " +
                    std::to_string(mClouds.stores->selection().points) + " points; draw " +
                    std::to_string(r.times.cpuMs) + " ms CPU)";
        }
        logInfo("first frame " + std::to_string(mFirstFrameMs) + " ms after opening the clouds" +
                split);
    }
    return r;
}

Status Session::setEffects(std::vector<render::EffectSettings> effects) {
    const std::vector<render::EffectSettings> world =
        effectsInWorldUnits(effects, mClouds.unitToMetre);
    PCVR_TRY(mRenderer->setEffects(world));
    if (mReference) PCVR_TRY(mReference->setEffects(world));
    mScene.render.effects = std::move(effects);  // as the scene gives them: metres of the data
    return Ok{};
}

Status Session::setPrimitive(render::Primitive primitive) {
    PCVR_TRY(mRenderer->setPrimitive(primitive));
    mScene.render.primitive = primitive;
    return Ok{};
}

Status Session::saveMeasurements(const std::filesystem::path& file) const {
    // A geographic or geocentric cloud's points were moved into a local metric frame: written
    // back in its CRS (degrees, or ECEF), through the first cloud's frame, the one the scene is
    // viewed in.
    // Heights moved into the horizontal unit go back into the CRS's vertical one.
    interaction::PointMap toCloud;
    if (!mClouds.units.empty() && mClouds.units.front().localFrame) {
        auto frame = std::make_shared<const geo::LocalFrame>(*mClouds.units.front().localFrame);
        toCloud = [frame](const glm::dvec3& p) { return frame->toCrs(p); };
    } else if (!mClouds.units.empty() && mClouds.units.front().zScale != 1.0) {
        const double zScale = mClouds.units.front().zScale;
        toCloud = [zScale](const glm::dvec3& p) { return glm::dvec3(p.x, p.y, p.z / zScale); };
    }
    return interaction::writeMeasurements(file, mTools->measurements(), mClouds.unitToMetre,
                                          toCloud);
}

Result<std::int64_t> Session::run(const FrameSink& sink) {
    hmd::FrameInput input;
    std::int64_t frames = 0;
    while (mHmd.waitFrame(input)) {
        const auto start = std::chrono::steady_clock::now();
        auto frame = step(input);
        if (!frame) return frame.error();
        PCVR_TRY(mHmd.submit(mRenderer->colorTexture(0), mRenderer->colorTexture(1)));
        frame->cpuMs = msSince(start) - frame->accuracyMs;
        if (sink) PCVR_TRY(sink(input, *frame));
        ++frames;
    }
    return frames;
}

}  // namespace pcvr::session
