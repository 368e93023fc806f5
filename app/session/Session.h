#pragma once
// One session, one frame step: headset input -> rig -> views -> selection and streaming -> draw.
// Replay, view, demo and profile all drive it through Session::run.

#include "app/session/Scene.h"
#include "app/session/SessionClouds.h"
#include "core/Math.h"
#include "core/Result.h"
#include "core/Rig.h"
#include "hmd/Hmd.h"
#include "render/StereoRenderer.h"
#include "render/StoreClouds.h"

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>

namespace pcvr::session {

/** How a session runs. */
struct SessionOptions {
    /** true (replays): stores stream synchronously and every frame reports its own GPU time, so
     *  the same scene and trace give the same frames. false (live): stores stream in the
     *  background and GPU times arrive a few frames late, so nothing waits. */
    bool replay = true;
    /** The locomotion to use instead of the scene's (a command-line override). */
    std::optional<locomotion::Config> locomotion;
};

/** The render settings a scene asks for: the one place where scene keys become
 *  render::RenderSettings. */
render::RenderSettings renderSettingsFor(const Scene& scene, const SessionOptions& options);

/** What one step did. */
struct FrameResult {
    std::int64_t frameIndex = 0;
    TimeNs displayTimeNs = 0;
    Rig rig;                    ///< after this frame's locomotion
    Pose headWorld;             ///< world <- head
    std::array<View, 2> views;  ///< the eyes drawn
    render::FrameTimes times;   ///< the renderer's
    /** Where the stores' part of the frame went; nullopt for a scene without stores. */
    std::optional<render::StoreFrameTimes> storeTimes;
    /** Wall time from the start of the step to the end of the submit, ms (Session::run sets
     *  it; profiling only). */
    double cpuMs = 0.0;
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
     *  Returns the frames run; the first error of a step, a submit or the sink ends it. */
    Result<std::int64_t> run(const FrameSink& sink = {});

    const Scene& scene() const { return mScene; }
    hmd::Hmd& hmd() { return mHmd; }
    render::StereoRenderer& renderer() { return *mRenderer; }
    const SessionClouds& clouds() const { return mClouds; }
    const Rig& rig() const { return mRig; }
    /** Wall time from create() starting to open the clouds to the end of the first step's draw,
     *  ms (stores: only the nodes that frame selects are read); 0 before the first step. */
    double firstFrameMs() const { return mFirstFrameMs; }

  private:
    Session(const Scene& scene, hmd::Hmd& hmd) : mScene(scene), mHmd(hmd) {}

    Scene mScene;
    hmd::Hmd& mHmd;
    std::unique_ptr<render::StereoRenderer> mRenderer;
    SessionClouds mClouds;
    Rig mRig;
    std::int64_t mSteps = 0;
    std::chrono::steady_clock::time_point mLoadStart;  ///< create() began loading the clouds
    double mFirstFrameMs = 0.0;
};

}  // namespace pcvr::session
