#include "app/session/Session.h"

#include "app/session/SessionOverlay.h"
#include "core/Log.h"
#include "hmd/HiddenArea.h"
#include "hmd/Profiles.h"
#include "render/Layers.h"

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
    // A session that starts with the lens tool has its pass from the first frame.
    settings.lens = scene.interaction.tool == interaction::Tool::Lens;
    return settings;
}

std::vector<render::EffectSettings> effectsInWorldUnits(std::vector<render::EffectSettings> effects,
                                                        double unitToMetre) {
    for (render::EffectSettings& e : effects) e.ssao.radiusM /= unitToMetre;
    return effects;
}

Scene renderInWorldUnits(Scene scene, double unitToMetre) {
    scene.render.pointSize.sizeM /= unitToMetre;
    for (render::LayerSettings& l : scene.render.layers)
        if (l.pointSize) l.pointSize->sizeM /= unitToMetre;
    scene.render.effects = effectsInWorldUnits(std::move(scene.render.effects), unitToMetre);
    return scene;
}

BudgetMode budgetModeFor(const Scene& scene, const SessionOptions& options) {
    return scene.budgetMode.value_or(options.replay ? BudgetMode::Fixed : BudgetMode::Dynamic);
}

QualityMode qualityModeFor(const Scene& scene, const SessionOptions& options) {
    return scene.quality.value_or(options.replay ? QualityMode::Fixed : QualityMode::Dynamic);
}

render::StoreCloudsSettings storeSettingsFor(const Scene& scene, const SessionOptions& options) {
    render::StoreCloudsSettings s;
    s.synchronous = options.replay;
    s.order = scene.nodeOrder;
    s.color = scene.render.color;
    s.adaptiveSpacing = scene.render.pointSize.mode == render::SizeMode::Adaptive;
    // A layer with adaptive sizes needs its nodes' spacing too.
    for (const render::LayerSettings& l : scene.render.layers)
        if (l.pointSize && l.pointSize->mode == render::SizeMode::Adaptive)
            s.adaptiveSpacing = true;
    s.layers = scene.render.layers;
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
    OpenedCloud opened;  // the first cloud's source, opened once for its units and drawing
    auto unitToMetre = sceneUnitToMetre(scene, &opened);
    if (!unitToMetre) return unitToMetre.error();
    Scene world = renderInWorldUnits(scene, *unitToMetre);
    s->mTargetMs = scene.budgetTargetMs.value_or(hmd.refreshHz() > 0.0 ? 1000.0 / hmd.refreshHz()
                                                                       : 1000.0 / 90.0);
    if (qualityModeFor(scene, options) == QualityMode::Dynamic && !scene.render.effects.empty()) {
        // Adaptive effects start with none on and switch the scene's on as frames allow; their
        // costs scale with the eyes' pixels.
        std::array<View, 2> eyes;
        for (int e = 0; e < 2; ++e) {
            eyes[e].width = hmd.eye(static_cast<hmd::Eye>(e)).width;
            eyes[e].height = hmd.eye(static_cast<hmd::Eye>(e)).height;
        }
        double pixels = 0.0;
        for (const View& v : scaledViews(eyes, scene.resolutionScale))
            pixels += static_cast<double>(v.width) * v.height;
        s->mLook.emplace(scene.render.effects, s->mTargetMs, pixels);
        s->mQualityMode = QualityMode::Dynamic;
        if (options.replay)
            logWarn(
                "render.quality is dynamic in a replay: the effects each frame runs depend on "
                "this machine's speed, so frames and frames.csv are machine-dependent");
        world.render.effects.clear();
        s->mScene.render.effects.clear();
    }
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
    s->mLoadStart = std::chrono::steady_clock::now();
    const render::StoreCloudsSettings streaming = storeSettingsFor(scene, options);
    auto clouds = SessionClouds::load(scene, options.locomotion.value_or(scene.locomotion),
                                      *s->mRenderer, streaming, std::move(opened));
    if (!clouds) return clouds.error();
    s->mClouds = std::move(clouds).value();
    assert(s->mClouds.unitToMetre == *unitToMetre);
    auto meshes = SessionMeshes::load(scene, *unitToMetre, *s->mRenderer);
    if (!meshes) return meshes.error();
    s->mMeshes = std::move(meshes).value();
    s->mPicker = std::make_unique<SessionPicker>(*s->mRenderer, s->mClouds, &s->mMeshes);
    s->mTools = std::make_unique<interaction::Tools>(interaction::toolSettings(
        scene.interaction, options.locomotion.value_or(scene.locomotion).settings.rayHand));
    interaction::MenuSettings menu;
    menu.hand = 1 - s->mTools->settings().hand;
    menu.pointerHand = s->mTools->settings().hand;
    s->mMenu = std::make_unique<interaction::Menu>(menu);
    s->mMeasurementsFile = options.measurementsFile;
    if (options.server) {
        auto shared =
            SharedMeasurements::join(options.server, s->mClouds.bounds, s->mClouds.unitToMetre);
        if (!shared) return shared.error();
        s->mShared = std::move(shared).value();
    }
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

const std::array<interaction::Tool, 5> kMenuTools{
    interaction::Tool::Measure, interaction::Tool::Tape, interaction::Tool::Transform,
    interaction::Tool::Lens, interaction::Tool::None};
const std::array<interaction::LensShape, 3> kMenuLensShapes{
    interaction::LensShape::Sphere, interaction::LensShape::Box, interaction::LensShape::Cone};
const std::array<interaction::MeasureMode, 2> kMenuModes{interaction::MeasureMode::Distance,
                                                         interaction::MeasureMode::Area};
const std::array<interaction::Triangulation, 2> kMenuTriangulations{
    interaction::Triangulation::AdvancingFront, interaction::Triangulation::BowyerWatson};
const std::array<render::Primitive, 3> kMenuPrimitives{
    render::Primitive::Square, render::Primitive::Round, render::Primitive::Paraboloid};
const std::array<render::SizeMode, 3> kMenuSizes{
    render::SizeMode::Fixed, render::SizeMode::Attenuated, render::SizeMode::Adaptive};
const std::array<render::LayerPriority, 3> kMenuPriorities{
    render::LayerPriority::Neutral, render::LayerPriority::Focus, render::LayerPriority::Context};

/** The post effect an effect command switches; nullopt for the others. */
std::optional<render::EffectKind> effectOf(Command c) {
    switch (c) {
        case Command::Fill:
            return render::EffectKind::Fill;
        case Command::Edl:
            return render::EffectKind::Edl;
        case Command::Ssao:
            return render::EffectKind::Ssao;
        case Command::Blur:
            return render::EffectKind::Blur;
        case Command::Edges:
            return render::EffectKind::Edges;
        default:
            return std::nullopt;
    }
}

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

interaction::MenuRow Session::commandState(Command c) const {
    const interaction::ToolSettings& t = mTools->settings();
    const std::string label = commandInfo(c).name;
    switch (c) {
        case Command::Tool:
            return rowOf(label, kMenuTools, t.tool, interaction::toolName);
        case Command::MeasureMode:
            return rowOf(label, kMenuModes, t.measureMode, interaction::measureModeName);
        case Command::Triangulation:
            return rowOf(label, kMenuTriangulations, t.triangulation,
                         interaction::triangulationName);
        case Command::Locomotion: {
            interaction::MenuRow row{label, {}, 0};
            const std::vector<locomotion::Technique> all = locomotion::allTechniques();
            for (std::size_t i = 0; i < all.size(); ++i) {
                row.values.emplace_back(locomotion::techniqueName(all[i]));
                if (all[i] == mClouds.locomotion->technique()) row.current = static_cast<int>(i);
            }
            return row;
        }
        case Command::Points:
            return rowOf(label, kMenuPrimitives, mRenderer->settings().primitive,
                         [](render::Primitive p) { return render::nameOf(p); });
        case Command::Size:
            return rowOf(label, kMenuSizes, mRenderer->settings().pointSize.mode,
                         [](render::SizeMode m) { return render::nameOf(m); });
        case Command::Layer: {
            const std::vector<render::LayerSettings>& layers = mRenderer->settings().layers;
            if (layers.empty()) return {label, {"none"}, 0};
            interaction::MenuRow row{label, {}, static_cast<int>(mLayer)};
            for (const render::LayerSettings& l : layers) row.values.push_back(l.name);
            return row;
        }
        case Command::LayerShown:
        case Command::LayerPriority: {
            const std::vector<render::LayerSettings>& layers = mRenderer->settings().layers;
            if (layers.empty()) return {label, {"none"}, 0};
            const render::LayerSettings& l = layers.at(mLayer);
            if (c == Command::LayerShown) return {label, {"off", "on"}, l.visible ? 1 : 0};
            return rowOf(label, kMenuPriorities, l.priority,
                         [](render::LayerPriority p) { return render::nameOf(p); });
        }
        case Command::Lens:
            return rowOf(label, kMenuLensShapes, mTools->lensShape(), interaction::lensShapeName);
        case Command::Save: {
            const std::size_t n = mTools->measurements().size();
            return {label,
                    {mMeasurementsFile.empty()
                         ? std::string("needs --out DIR")
                         : std::to_string(n) + " to " + mMeasurementsFile.filename().string()},
                    0};
        }
        default:
            return {label, {"off", "on"}, listed(mScene.render.effects, *effectOf(c)) ? 1 : 0};
    }
}

Status Session::setCommand(Command c, int value) {
    const interaction::MenuRow before = commandState(c);
    const int n = static_cast<int>(before.values.size());
    const auto v = static_cast<std::size_t>(((value % n) + n) % n);
    switch (c) {
        case Command::Tool:
            mTools->setTool(kMenuTools.at(v));
            break;
        case Command::MeasureMode:
            mTools->setMeasureMode(kMenuModes.at(v));
            break;
        case Command::Triangulation:
            mTools->setTriangulation(kMenuTriangulations.at(v));
            break;
        case Command::Locomotion:
            mClouds.locomotion->setTechnique(locomotion::allTechniques().at(v));
            break;
        case Command::Points:
            PCVR_TRY(setPrimitive(kMenuPrimitives.at(v)));
            break;
        case Command::Size:
            PCVR_TRY(setSizeMode(kMenuSizes.at(v)));
            break;
        case Command::Lens:
            mTools->setLensShape(kMenuLensShapes.at(v));
            break;
        case Command::Save:
            return saveOnRequest();
        case Command::Layer:
        case Command::LayerShown:
        case Command::LayerPriority: {
            const std::vector<render::LayerSettings>& layers = mRenderer->settings().layers;
            if (layers.empty()) return Ok{};  // the rows say "none"
            if (c == Command::Layer) {
                mLayer = v;
                break;
            }
            const render::LayerSettings& l = layers.at(mLayer);
            // Visibility and priority are uniforms of the points' passes: nothing is uploaded.
            if (c == Command::LayerShown) {
                mRenderer->setLayer(mLayer, v == 1, l.priority);
                // A hidden layer is no surface to snap teleports to (the tools' picks ask the
                // renderer at each pick).
                if (mClouds.pick) mClouds.pick->setHiddenTags(render::hiddenLayerMask(layers));
                // A layered store's hidden layer takes no budget and leaves the GPU pool.
                if (mClouds.stores) mClouds.stores->setLayers(layers);
            } else {
                mRenderer->setLayer(mLayer, l.visible, kMenuPriorities.at(v));
            }
            break;
        }
        default: {
            const render::EffectKind kind = *effectOf(c);
            if (listed(mScene.render.effects, kind) != (v == 1))
                PCVR_TRY(setEffects(toggled(mScene.render.effects, kind)));
            break;
        }
    }
    const interaction::MenuRow row = commandState(c);
    logInfo(row.label + ": " + row.values.at(static_cast<std::size_t>(row.current)));
    return Ok{};
}

Status Session::applyLens() {
    // The lens pass exists while the lens is the tool: created when it is chosen, freed when
    // another is.
    if (mTools->settings().tool != interaction::Tool::Lens) return mRenderer->removeLens();
    std::optional<render::Lens> lens;
    if (const std::optional<interaction::LensState>& state = mTools->lens()) {
        lens.emplace();
        lens->shape = state->shape == interaction::LensShape::Sphere ? render::LensShape::Sphere
                      : state->shape == interaction::LensShape::Box  ? render::LensShape::Box
                                                                     : render::LensShape::Cone;
        lens->centre = state->centre;
        lens->orientation = state->orientation;
        lens->radiusM = state->radiusM;
    }
    const Status set = mRenderer->setLens(lens);
    if (!set) {
        // A renderer that cannot draw a lens (the compute method) keeps the session going
        // without the tool.
        logWarn("the lens tool is not available here: " + set.error().message());
        mTools->setTool(interaction::Tool::None);
    }
    return Ok{};
}

void Session::applyPickLens(std::span<const View> views) {
    std::optional<render::PickLens> lens;
    if (mRenderer->lens() && !views.empty())
        lens = render::PickLens{*mRenderer->lens(), views[0].eyeInWorld.position,
                                render::lensLayerMask(mRenderer->settings().layers)};
    mPicker->setLens(lens);
    if (!mClouds.pick) return;
    if (!lens) {
        mClouds.pick->setSkip({});
        return;
    }
    mClouds.pick->setSkip([through = *lens](const glm::dvec3& p, std::uint8_t layer) {
        return render::lensSkips(through, layer, p);
    });
}

Status Session::saveOnRequest() {
    // Said in the view too, for kNoticeNs of display time from this frame's.
    const auto notice = [&](std::string text) {
        mNotice = Notice{std::move(text), mNowNs + kNoticeNs};
    };
    if (mMeasurementsFile.empty()) {
        logWarn("measurements are saved where --out DIR names (pcvr view --out DIR)");
        notice("not saved: pcvr view --out DIR saves measurements");
        return Ok{};
    }
    PCVR_TRY(saveMeasurements(mMeasurementsFile));
    const std::size_t n = mTools->measurements().size();
    logInfo("saved " + std::to_string(n) + " measurements to " + mMeasurementsFile.string());
    notice("saved " + std::to_string(n) + " measurements to " +
           mMeasurementsFile.filename().string());
    return Ok{};
}

Result<FrameResult> Session::step(const hmd::FrameInput& frameInput) {
    const auto stepStart = std::chrono::steady_clock::now();
    mNowNs = frameInput.displayTimeNs;
    if (mNotice && mNowNs >= mNotice->untilNs) mNotice.reset();
    // The menu first: while it is open its hand's buttons are its own, not locomotion's or
    // the tools'. Its rows are the command table as the session runs now.
    std::vector<interaction::MenuRow> rows;
    for (const CommandInfo& c : kCommands) rows.push_back(commandState(c.id));
    mMenu->setRows(std::move(rows));
    // The tool hand's ray on the open panel points at a row; its trigger clicks it.
    std::optional<PanelPoint> pointed;
    if (mMenu->isOpen()) {
        const hmd::TrackedPose& pointer = frameInput.controllers[mTools->settings().hand];
        const auto panel = menuPanel(*mMenu, frameInput, mRig);
        if (panel && pointer.valid) {
            const Pose w = mRig.worldPose(pointer.pose);
            pointed = pointAtPanel(*panel, Ray{w.position, glm::normalize(w.forward())});
        }
    }
    if (const auto choice =
            mMenu->update(frameInput, pointed ? std::optional(pointed->row) : std::nullopt))
        PCVR_TRY(setCommand(kCommands.at(static_cast<std::size_t>(choice->row)).id, choice->value));
    const hmd::FrameInput input = mMenu->withoutMenuInput(frameInput);
    // Desk keys (a scripted trace holds them too): each command's sets its next value.
    const auto held = [](const std::vector<std::string>& keys, std::string_view k) {
        return std::find(keys.begin(), keys.end(), k) != keys.end();
    };
    for (const CommandInfo& c : kCommands)
        if (held(input.desktop.keysDown, c.key) && !held(mPrevKeys, c.key))
            PCVR_TRY(setCommand(c.id, commandState(c.id).current + 1));
    mPrevKeys = input.desktop.keysDown;
    mClouds.locomotion->update(input, mRig);
    mTools->update(input, mRig, mPicker.get());
    if (mShared) {
        // Queued, never waited for; one deleted (the right grip) stays on the server.
        const auto& ended = mTools->ended();
        mSharedEnded = std::min(mSharedEnded, ended.size());
        for (; mSharedEnded < ended.size(); ++mSharedEnded) mShared->send(ended[mSharedEnded]);
    }
    PCVR_TRY(applyLens());
    FrameResult r;
    r.frameIndex = input.frameIndex;
    r.displayTimeNs = input.displayTimeNs;
    r.views = scaledViews(hmd::eyeViews(mHmd, mRig, input.head.pose), mScene.resolutionScale);
    if (mClouds.stores) r.budget = mClouds.stores->budget();
    auto times = mClouds.render(*mRenderer, r.views);
    if (!times) return times.error();
    applyPickLens(r.views);
    r.times = std::move(times).value();
    r.targetMs = mTargetMs;
    // Missed: the slower of the GPU side and this step's CPU side was over the target.
    r.missed = std::max(r.times.gpuValid ? r.times.gpuMs : 0.0, msSince(stepStart)) > mTargetMs;
    std::uint64_t drawn = 0;
    if (mClouds.stores) {
        for (const render::DrawNode& n : mClouds.stores->drawList()) drawn += n.points;
        r.nodes = static_cast<std::uint32_t>(mClouds.stores->drawList().size());
        if (mBudget) {
            // GPU results arrive a few frames late; the controller pairs them with the frame
            // they measure.
            // The meshes' time is theirs, not the points': the newest measured frame's stands
            // for this one's.
            if (r.times.gpuValid && mMeshes.triangles > 0) {
                mMeshesMs = 0.0;
                for (const render::PassTime& p : r.times.passes)
                    if (p.name == "meshes") mMeshesMs += p.gpuMs;
            }
            mBudget->setKnownMs(knownMs());
            // The frame's CPU side: the step so far (in a replay it has waited for the GPU too).
            mBudget->drew(r.times.frame, drawn, msSince(stepStart));
            if (r.times.gpuValid) mBudget->measured(r.times.gpuFrame, r.times.gpuMs);
            mClouds.stores->setBudget(mBudget->budget());
        }
    }
    if (mLook) {
        mLook->drew(r.times.frame, drawn, msSince(stepStart));
        render::PointPressure pressure;
        if (mBudget) {
            // Time goes to points when the budget, below its ceiling, cut the selection.
            pressure.budgetBound = mClouds.stores->selection().budgetReached &&
                                   mBudget->budget() < mBudget->settings().maxPoints;
            pressure.msPerPoint = mBudget->costPerPointMs();
        }
        if (r.times.gpuValid &&
            mLook->measured(r.times.gpuFrame, r.times.gpuMs, input.displayTimeNs, pressure)) {
            PCVR_TRY(applyEffects(mLook->current()));
            logInfo("quality: " + mLook->lastChange());
            if (mBudget) {
                // The next frame's points take what the switch freed, or give what it takes.
                mBudget->setKnownMs(knownMs());
                mClouds.stores->setBudget(mBudget->budget());
            }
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
    const auto others = mShared ? mShared->others() : nullptr;
    render::OverlayScene overlay =
        overlayFor(*mTools, *mClouds.locomotion, mRig, input, mClouds.unitToMetre,
                   mScene.interaction.controllerModels,
                   pointed ? std::optional(pointed->hitWorld) : std::nullopt,
                   others ? std::span<const interaction::Measurement>(*others)
                          : std::span<const interaction::Measurement>());
    overlay.panel = menuPanel(*mMenu, input, mRig);
    if (mNotice) overlay.labels.push_back(noticeLabel(mNotice->text, input, mRig));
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

double Session::knownMs() const {
    return mMeshesMs + (mLook ? mLook->controller().onCostMs() : 0.0);
}

Status Session::setEffects(std::vector<render::EffectSettings> effects) {
    if (mLook) {
        mLook.reset();
        logInfo("quality: fixed from now on (effects switched by hand)");
    }
    return applyEffects(std::move(effects));
}

Status Session::applyEffects(std::vector<render::EffectSettings> effects) {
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

Status Session::setSizeMode(render::SizeMode mode) {
    render::PointSize size = mScene.render.pointSize;  // metres of the data
    size.mode = mode;
    render::PointSize world = size;
    world.sizeM /= mClouds.unitToMetre;
    PCVR_TRY(mRenderer->setPointSize(world));
    if (mClouds.stores) mClouds.stores->setAdaptiveSpacing(mode == render::SizeMode::Adaptive);
    mScene.render.pointSize = size;
    return Ok{};
}

Status Session::saveMeasurements(const std::filesystem::path& file) const {
    std::vector<interaction::Measurement> all;
    if (mShared) all = *mShared->others();
    const std::vector<interaction::Measurement> own = mTools->measurements();
    all.insert(all.end(), own.begin(), own.end());
    return interaction::writeMeasurements(file, all, mClouds.unitToMetre, mClouds.toFirstCloud());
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
    if (mShared) {
        const auto& ended = mTools->ended();
        for (; mSharedEnded < ended.size(); ++mSharedEnded) mShared->send(ended[mSharedEnded]);
        if (!mShared->flush(kShareFlush))
            logWarn(
                "the measurements of this session's end were not all shared: the server "
                "did not answer");
    }
    return frames;
}

}  // namespace pcvr::session
