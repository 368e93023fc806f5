#include "app/session/Session.h"

#include "core/Log.h"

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
    render::RenderSettings settings;
    settings.pointSizePx = scene.pointSizePx;
    settings.background = scene.background;
    // Replays report each frame's own GPU time; they need not hold a frame rate.
    settings.syncGpuTimes = options.replay;
    return settings;
}

Result<std::unique_ptr<Session>> Session::create(const Scene& scene, hmd::Hmd& hmd,
                                                 const SessionOptions& options) {
    std::unique_ptr<Session> s(new Session(scene, hmd));
    auto renderer = render::StereoRenderer::create(renderSettingsFor(scene, options));
    if (!renderer) return renderer.error();
    s->mRenderer = std::move(renderer).value();
    s->mLoadStart = std::chrono::steady_clock::now();
    auto clouds = SessionClouds::load(scene, options.locomotion.value_or(scene.locomotion),
                                      *s->mRenderer, /*synchronous=*/options.replay);
    if (!clouds) return clouds.error();
    s->mClouds = std::move(clouds).value();
    s->mRig = startRig(scene, s->mClouds.bounds);
    return s;
}

Session::~Session() = default;

Result<FrameResult> Session::step(const hmd::FrameInput& input) {
    mClouds.locomotion->update(input, mRig);
    FrameResult r;
    r.frameIndex = input.frameIndex;
    r.displayTimeNs = input.displayTimeNs;
    r.views = hmd::eyeViews(mHmd, mRig, input.head.pose);
    auto times = mClouds.render(*mRenderer, r.views);
    if (!times) return times.error();
    r.times = std::move(times).value();
    r.rig = mRig;
    r.headWorld = mRig.worldPose(input.head.pose);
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

Result<std::int64_t> Session::run(const FrameSink& sink) {
    hmd::FrameInput input;
    std::int64_t frames = 0;
    while (mHmd.waitFrame(input)) {
        const auto start = std::chrono::steady_clock::now();
        auto frame = step(input);
        if (!frame) return frame.error();
        PCVR_TRY(mHmd.submit(mRenderer->colorTexture(0), mRenderer->colorTexture(1)));
        frame->cpuMs = msSince(start);
        if (sink) PCVR_TRY(sink(input, *frame));
        ++frames;
    }
    return frames;
}

}  // namespace pcvr::session
