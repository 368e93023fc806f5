#pragma once
// A headset driven by a trace: no device, no wall clock. Frame i is displayed at
// trace start + i / refresh rate (or at sample i's time, for a trace timed by its samples); its
// poses are the trace sampled at that time. Effects of real
// hardware (hmd/Effects.h) change that only when asked for.

#include "hmd/Effects.h"
#include "hmd/Profiles.h"
#include "hmd/Trace.h"

#include <memory>

namespace pcvr::hmd {

class SimulatedHmd final : public Hmd {
  public:
    /** The trace must not be empty. frameLimit > 0 stops after that many frames. Without effects
     *  the headset is ideal: each frame's poses are exactly sampleAt(trace, frameTimeNs(i)). The
     *  trace's own effects are not read here; resolveEffects() combines them with a scene's. */
    SimulatedHmd(HmdProfile profile, Trace trace, std::int64_t frameLimit = 0,
                 const EffectsConfig& effects = {});
    ~SimulatedHmd() override;

    std::string name() const override { return "sim:" + mProfile.name; }
    const EyeInfo& eye(Eye e) const override { return mProfile.eyes[static_cast<int>(e)]; }
    double refreshHz() const override { return mProfile.refreshHz; }
    bool waitFrame(FrameInput& out) override;
    Status submit(unsigned, unsigned) override { return Ok{}; }

    /** The display time of refresh slot i: start + round(i * 1e9 / refreshHz) ns, free of drift;
     *  for a trace timed by its samples (recordings), sample i's time. Without late frames, frame
     *  i is displayed in slot i. */
    TimeNs frameTimeNs(std::int64_t frame) const;
    /** Frames until the trace ends (or the frame limit); late frames make fewer. */
    std::int64_t frameCount() const;
    /** The trace the headset replays. */
    const Trace& trace() const { return mTrace; }

  private:
    struct EffectState;
    bool waitFrameWithEffects(FrameInput& out);
    std::int64_t slotCount() const;

    HmdProfile mProfile;
    Trace mTrace;
    std::int64_t mFrameLimit;
    std::int64_t mNextFrame = 0;
    std::unique_ptr<EffectState> mFx;  ///< null for the ideal headset
};

}  // namespace pcvr::hmd
