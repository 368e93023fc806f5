#include "hmd/SimulatedHmd.h"

#include <cassert>
#include <cmath>

namespace pcvr::hmd {

SimulatedHmd::SimulatedHmd(HmdProfile profile, Trace trace, std::int64_t frameLimit)
    : mProfile(std::move(profile)), mTrace(std::move(trace)), mFrameLimit(frameLimit) {
    assert(!mTrace.samples.empty());
}

TimeNs SimulatedHmd::frameTimeNs(std::int64_t frame) const {
    // From the frame index each time, so that rounding never accumulates.
    return mTrace.startNs() +
           static_cast<TimeNs>(std::llround(static_cast<double>(frame) * 1e9 / mProfile.refreshHz));
}

std::int64_t SimulatedHmd::frameCount() const {
    const double span = static_cast<double>(mTrace.endNs() - mTrace.startNs());
    std::int64_t n =
        static_cast<std::int64_t>(std::floor(span * mProfile.refreshHz / 1e9 + 1e-9)) + 1;
    if (mFrameLimit > 0) n = std::min(n, mFrameLimit);
    return n;
}

bool SimulatedHmd::waitFrame(FrameInput& out) {
    if (mNextFrame >= frameCount()) return false;
    const TimeNs t = frameTimeNs(mNextFrame);
    const TraceSample s = sampleAt(mTrace, t);
    out.frameIndex = mNextFrame;
    out.displayTimeNs = t;
    out.head = s.head;
    out.controllers = s.controllers;
    out.buttons = s.buttons;
    out.desktop = s.desktop;
    ++mNextFrame;
    return true;
}

}  // namespace pcvr::hmd
