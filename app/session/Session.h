#pragma once
// One session, one frame step: headset input -> rig -> views -> selection and streaming -> draw.
// Replay, view, demo and profile all drive it through Session::run.

#include "app/session/ReferenceView.h"
#include "app/session/Scene.h"
#include "app/session/SessionClouds.h"
#include "app/session/SessionMeshes.h"
#include "app/session/SessionPick.h"
#include "app/session/SharedMeasurements.h"
#include "core/Math.h"
#include "core/Result.h"
#include "core/Rig.h"
#include "hmd/Hmd.h"
#include "interaction/Menu.h"
#include "interaction/Tools.h"
#include "render/BudgetController.h"
#include "render/Overlay.h"
#include "render/StereoRenderer.h"
#include "render/StoreClouds.h"

#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pcvr::session {

/** How a session runs. */
struct SessionOptions {
    /** true (replays): stores stream synchronously and every frame reports its own GPU time, so
     *  the same scene and trace give the same frames. false (live): stores stream in the
     *  background and GPU times arrive a few frames late, so nothing waits. */
    bool replay = true;
    /** The locomotion to use instead of the scene's (a command-line override). */
    std::optional<locomotion::Config> locomotion;
    /** render.accuracy: reference renderings shared with other sessions of the same scene and
     *  trace (a profile's techniques); null: this session draws its own. */
    std::shared_ptr<ReferenceCache> referenceCache;
    /** Where the measurements are saved on request (desk key F12, the menu's "save" row):
     *  DIR/measurements.json of `pcvr view --out DIR`; empty: a request only says how to ask
     *  for it. */
    std::filesystem::path measurementsFile;
    /** A `pcvr serve` server to share measurements with (`--server URL`; SharedMeasurements):
     *  the scene must be the server's (create checks). Null: the session measures alone. */
    std::shared_ptr<MeasurementLink> server;
};

/** The render settings a scene asks for: the one place where scene keys become
 *  render::RenderSettings. */
render::RenderSettings renderSettingsFor(const Scene& scene, const SessionOptions& options);
/** Effects whose lengths are metres of the data (ssao radius_m) with those lengths in world
 *  units: divided by unitToMetre (metres per world unit), as the renderer measures in world units.
 */
std::vector<render::EffectSettings> effectsInWorldUnits(std::vector<render::EffectSettings> effects,
                                                        double unitToMetre);
/** The scene with its render lengths in metres of the data (render.point_size.size_m and the
 *  effects' radius_m) turned into world units; a session creates its renderers from this. */
Scene renderInWorldUnits(Scene scene, double unitToMetre);
/** How the scene's stores stream and draw: its budget, node order, colours, adaptive spacing;
 *  synchronous for replays. maxBudgetPoints is the dynamic budget's ceiling, or the fixed
 *  budget. */
render::StoreCloudsSettings storeSettingsFor(const Scene& scene, const SessionOptions& options);
/** budget.mode, or its default: fixed for replays, dynamic for live sessions. */
BudgetMode budgetModeFor(const Scene& scene, const SessionOptions& options);
/** render.quality, or its default: fixed for replays, dynamic for live sessions. */
QualityMode qualityModeFor(const Scene& scene, const SessionOptions& options);
/** The eye views of a headset at the scene's hmd.resolution_scale (at least 1 pixel; an eye of
 *  no size, a desk's mono mirror's second, keeps none). */
std::array<View, 2> scaledViews(std::array<View, 2> views, double resolutionScale);

/** The session's run-time settings: each is one row of the menu (in this order) and one desk
 *  key, so a trace reaches it through either (its `key` lines, or the menu's buttons); a desk key
 *  sets the command's next value (docs/interaction.md, "Commands"). */
enum class Command {
    Tool,           ///< measure, tape, transform, lens, none
    MeasureMode,    ///< distance, area
    Triangulation,  ///< advancing_front, bowyer_watson
    Locomotion,     ///< the techniques, locomotion::allTechniques() order
    Points,         ///< the primitive: square, round, paraboloid
    Size,           ///< the size mode: fixed, attenuated, adaptive
    Fill,           ///< the post effects, each off or on
    Edl,
    Ssao,
    Blur,
    Edges,
    Save,  ///< save the measurements (--out DIR)
    /** Data layers (docs/layers.md): which of the scene's layers the next two rows set ("none"
     *  without layers), whether it is shown, and its priority (neutral, focus, context). */
    Layer,
    LayerShown,
    LayerPriority,
    Lens,  ///< the lens tool's shape: sphere, box, cone (docs/layers.md, "Lens")
};
struct CommandInfo {
    Command id;
    const char* name;  ///< the menu row's label
    const char* key;   ///< the desk key (GLFW's name) that sets the next value
};
inline constexpr std::array<CommandInfo, 16> kCommands{{
    {Command::Tool, "tool", "F2"},
    {Command::MeasureMode, "measure", "F3"},
    {Command::Triangulation, "triangulation", "F4"},
    {Command::Locomotion, "locomotion", "F5"},
    {Command::Points, "points", "F6"},
    {Command::Size, "size", "P"},
    {Command::Fill, "fill", "F7"},
    {Command::Edl, "edl", "F8"},
    {Command::Ssao, "ssao", "F9"},
    {Command::Blur, "blur", "F10"},
    {Command::Edges, "edges", "F11"},
    {Command::Save, "save measurements", "F12"},
    {Command::Layer, "layer", "Y"},
    {Command::LayerShown, "layer shown", "U"},
    {Command::LayerPriority, "layer priority", "H"},
    {Command::Lens, "lens", "V"},
}};
/** kCommands' entry of c. */
constexpr const CommandInfo& commandInfo(Command c) {
    return kCommands[static_cast<std::size_t>(c)];
}
static_assert(commandInfo(Command::Save).id == Command::Save &&
                  commandInfo(Command::LayerPriority).id == Command::LayerPriority &&
                  commandInfo(Command::Lens).id == Command::Lens,
              "kCommands is in Command order");

/** The order a switched-on effect takes among the others. */
inline constexpr std::array<render::EffectKind, 5> kEffectOrder{
    render::EffectKind::Fill, render::EffectKind::Ssao, render::EffectKind::Edl,
    render::EffectKind::Blur, render::EffectKind::Edges};
/** effects without kind if listed, else with kind (its defaults) inserted by kEffectOrder. */
std::vector<render::EffectSettings> toggled(const std::vector<render::EffectSettings>& effects,
                                            render::EffectKind kind);
/** "fill, edl", or "none". */
std::string effectList(const std::vector<render::EffectSettings>& effects);

/** What one step did. */
struct FrameResult {
    std::int64_t frameIndex = 0;
    TimeNs displayTimeNs = 0;
    Rig rig;                    ///< after this frame's locomotion
    Pose headWorld;             ///< world <- head
    std::array<View, 2> views;  ///< the eyes drawn
    render::FrameTimes times;   ///< the renderer's
    /** The overlay's passes ("overlay", "labels", "vignette"), those that ran this frame. */
    std::vector<render::PassTime> overlayTimes;
    /** Where the stores' part of the frame went; nullopt for a scene without stores. */
    std::optional<render::StoreFrameTimes> storeTimes;
    std::uint64_t budget = 0;  ///< store points this frame could select (0 without stores)
    std::uint32_t nodes = 0;   ///< store nodes it drew
    double targetMs = 0.0;     ///< the frame time the budget aims for
    /** The frame took longer than targetMs: the slower of times.gpuMs (the newest measured
     *  frame's GPU time) and the step's own wall time. */
    bool missed = false;
    /** Wall time from the start of the step to the end of the submit, ms (Session::run sets
     *  it; profiling only). */
    double cpuMs = 0.0;
    /** The left eye against its reference rendering (render.accuracy in a replay), measured
     *  after the frame's own times were taken; nullopt otherwise. */
    std::optional<render::Accuracy> accuracy;
    /** Wall time the reference rendering and the comparison took, ms; not part of cpuMs. */
    double accuracyMs = 0.0;
};

/** A scene open on a headset: its clouds, renderer, locomotion and rig. Needs the GL context
 *  current that the headset submits from; must be destroyed before that context and the
 *  headset. Not thread-safe. */
class Session {
  public:
    /** Loads the scene's clouds and builds the renderer the scene asks for. Errors: the
     *  renderer's (MissingRuntime without GL 4.5), the clouds' read errors. */
    static Result<std::unique_ptr<Session>> create(const Scene& scene, hmd::Hmd& hmd,
                                                   const SessionOptions& options);
    ~Session();
    Session(const Session&) = delete;
    Session& operator=(const Session&) = delete;

    /** One frame: moves the rig by the scene's locomotion, forms both eyes' views, selects,
     *  streams and draws them. Does not submit. Errors are the stores' (a damaged node). */
    Result<FrameResult> step(const hmd::FrameInput& input);

    /** Called after each frame has been submitted; an error ends the session with it. */
    using FrameSink = std::function<Status(const hmd::FrameInput&, const FrameResult&)>;
    /** Runs the session until the headset ends it: waitFrame, step, submit, then sink (if set).
     *  Returns the frames run; the first error of a step, a submit or the sink ends it. A joined
     *  session then sends what is queued and takes the server's list once more (at most
     *  kShareFlush; a server that does not answer is logged, not an error). */
    Result<std::int64_t> run(const FrameSink& sink = {});

    /** Replaces the post effects from the next step on (a menu, desk keys or a trace toggling
     *  them): the renderer rebuilds its chain, and adaptive effects (render.quality dynamic)
     *  stop: the list chosen by hand stays. BadInput for a list render::validate rejects, which
     *  changes nothing. */
    Status setEffects(std::vector<render::EffectSettings> effects);
    /** Replaces the point primitive from the next step on (the menu, desk key F6). Errors are
     *  the renderer's (nothing changes). */
    Status setPrimitive(render::Primitive primitive);
    /** Replaces the point size mode from the next step on (the menu, desk key P), with the
     *  scene's sizes (render.point_size); stores compute their adaptive spacing only in
     *  adaptive. Errors are the renderer's (nothing changes). */
    Status setSizeMode(render::SizeMode mode);
    /** A command's values and the current one, as the session runs now (its menu row). */
    interaction::MenuRow commandState(Command c) const;
    /** Sets command c to its value `value` (taken modulo its values: current + 1 is the next)
     *  and logs it; what a menu row, a desk key and a trace do. Errors are setPrimitive's,
     *  setSizeMode's, setEffects' and the save's (nothing changes). */
    Status setCommand(Command c, int value);

    const Scene& scene() const { return mScene; }
    hmd::Hmd& hmd() { return mHmd; }
    render::StereoRenderer& renderer() { return *mRenderer; }
    const SessionClouds& clouds() const { return mClouds; }
    const SessionMeshes& meshes() const { return mMeshes; }
    const Rig& rig() const { return mRig; }
    /** The tools (interaction.*), stepped after locomotion each frame; their measurements. */
    const interaction::Tools& tools() const { return *mTools; }
    /** The menu on the hand without the tool (docs/interaction.md): its rows are what the
     *  session runs. */
    const interaction::Menu& menu() const { return *mMenu; }
    /** Writes the measurements so far to file (measurements.json, docs/interaction.md): points
     *  in the clouds' own coordinates (degrees for a geographic cloud viewed in a local frame),
     *  lengths and areas in metres. A joined session writes the others' (as last taken from
     *  the server) before its own. */
    Status saveMeasurements(const std::filesystem::path& file) const;
    /** What the view says for a while (a save, or why nothing was saved), and until when. */
    struct Notice {
        std::string text;
        TimeNs untilNs = 0;  ///< display time it goes at
    };
    /** The notice shown this frame, if any: kNoticeNs of display time from the request. */
    const std::optional<Notice>& notice() const { return mNotice; }
    static constexpr TimeNs kNoticeNs = 3'000'000'000;
    /** How long the end of a joined session waits for the server. */
    static constexpr std::chrono::milliseconds kShareFlush{5000};
    /** The joined server's share (SessionOptions::server); null when not joined. */
    SharedMeasurements* shared() const { return mShared.get(); }
    /** Wall time of the frame's last pick, ms (0 before any). */
    double pickMs() const { return mPicker ? mPicker->lastMs() : 0.0; }
    /** The tools' picks (through the lens drawn in the last frame, if any). */
    SessionPicker& picker() { return *mPicker; }
    /** Whether a frame had something to overlay yet (only then is the overlay renderer made). */
    bool overlayAllocated() const { return mOverlay != nullptr; }
    /** Wall time from create() starting to open the clouds to the end of the first step's draw,
     *  ms (stores: only the nodes that frame selects are read); 0 before the first step. */
    double firstFrameMs() const { return mFirstFrameMs; }
    BudgetMode budgetMode() const { return mBudgetMode; }
    /** Dynamic when a QualityController switched the effects (render.quality). */
    QualityMode qualityMode() const { return mQualityMode; }
    /** The effects a QualityController switches (render.quality dynamic with effects listed,
     *  until effects are switched by hand); null otherwise. */
    const AdaptiveEffects* adaptiveEffects() const { return mLook ? &*mLook : nullptr; }
    /** The frame time the budget aims for: budget.target_ms, else the headset's refresh period. */
    double targetMs() const { return mTargetMs; }

  private:
    Session(const Scene& scene, hmd::Hmd& hmd) : mScene(scene), mHmd(hmd) {}
    /** Saves to mMeasurementsFile on a request (F12, the menu), logging where and showing it
     *  (notice()). */
    Status saveOnRequest();
    /** The frame time the point budget does not own (BudgetController::setKnownMs), ms: the
     *  meshes' (the newest measured frame's) and the adaptive effects' (at their estimate). */
    double knownMs() const;
    /** The tools' lens to the renderer this frame: its pass made while the tool is the lens
     *  (the lens where the hand is tracked), freed while it is not. */
    Status applyLens();
    /** The lens just drawn, as the next frame's picks look through it (the tools' and the
     *  teleport and dash snap): seen from the left eye of views; none without a lens. */
    void applyPickLens(std::span<const View> views);
    /** setEffects without stopping the adaptive effects. */
    Status applyEffects(std::vector<render::EffectSettings> effects);

    Scene mScene;
    hmd::Hmd& mHmd;
    std::unique_ptr<render::StereoRenderer> mRenderer;
    SessionClouds mClouds;
    SessionMeshes mMeshes;
    /** render.accuracy in a replay; created after mRenderer and destroyed before it. */
    std::unique_ptr<ReferenceView> mReference;
    std::unique_ptr<SessionPicker> mPicker;  ///< over mRenderer, mClouds and mMeshes
    std::unique_ptr<interaction::Tools> mTools;
    std::unique_ptr<interaction::Menu> mMenu;
    std::unique_ptr<SharedMeasurements> mShared;  ///< SessionOptions::server
    std::size_t mSharedEnded = 0;                 ///< the tools' ended measurements already sent
    std::unique_ptr<render::OverlayRenderer> mOverlay;  ///< made at the first overlay
    std::vector<std::string> mPrevKeys;                 ///< desk keys held the previous frame
    std::filesystem::path mMeasurementsFile;            ///< SessionOptions::measurementsFile
    std::size_t mLayer = 0;  ///< the layer the layer rows set (Command::Layer)
    std::optional<Notice> mNotice;
    TimeNs mNowNs = 0;  ///< the display time of the frame being stepped
    Rig mRig;
    BudgetMode mBudgetMode = BudgetMode::Fixed;
    QualityMode mQualityMode = QualityMode::Fixed;
    double mTargetMs = 0.0;
    /** Set for a dynamic budget over stores. */
    std::optional<render::BudgetController> mBudget;
    std::optional<AdaptiveEffects> mLook;  ///< render.quality dynamic
    double mMeshesMs = 0.0;                ///< the "meshes" pass of the newest measured frame
    std::int64_t mSteps = 0;
    std::chrono::steady_clock::time_point mLoadStart;  ///< create() began loading the clouds
    double mFirstFrameMs = 0.0;
};

}  // namespace pcvr::session
