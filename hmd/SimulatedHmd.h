#pragma once
// A headset driven by a trace: no device, no wall clock. Frame i is displayed at
// trace start + i / refresh rate; its poses are the trace sampled at that time.

#include "hmd/Profiles.h"
#include "hmd/Trace.h"

namespace pcvr::hmd {

class SimulatedHmd final : public Hmd {
  public:
    /** The trace must not be empty. frameLimit > 0 stops after that many frames. */
    SimulatedHmd(HmdProfile profile, Trace trace, std::int64_t frameLimit = 0);

    std::string name() const override { return "sim:" + mProfile.name; }
    const EyeInfo& eye(Eye e) const override { return mProfile.eyes[static_cast<int>(e)]; }
    double refreshHz() const override { return mProfile.refreshHz; }
    bool waitFrame(FrameInput& out) override;
    Status submit(unsigned, unsigned) override { return Ok{}; }

    /** The display time of frame i: start + round(i * 1e9 / refreshHz) ns, free of drift. */
    TimeNs frameTimeNs(std::int64_t frame) const;
    /** Frames until the trace ends (or the frame limit). */
    std::int64_t frameCount() const;

  private:
    HmdProfile mProfile;
    Trace mTrace;
    std::int64_t mFrameLimit;
    std::int64_t mNextFrame = 0;
};

}  // namespace pcvr::hmd
