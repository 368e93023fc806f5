#include "hmd/TraceRecorder.h"

#include <cmath>

namespace pcvr::hmd {

namespace {

/** JSON has no NaN; a runtime that reports one has no pose to give, which is what invalid says. */
void sanitize(TrackedPose& p) {
    const glm::dvec3& x = p.pose.position;
    const glm::dquat& q = p.pose.orientation;
    const bool finite = std::isfinite(x.x) && std::isfinite(x.y) && std::isfinite(x.z) &&
                        std::isfinite(q.w) && std::isfinite(q.x) && std::isfinite(q.y) &&
                        std::isfinite(q.z);
    const double norm = finite ? glm::length(q) : 0.0;
    if (!finite || std::abs(norm - 1.0) > kQuaternionNormTolerance) p = TrackedPose{};
}

}  // namespace

TraceSample sampleFromFrame(const FrameInput& frame) {
    TraceSample s;
    s.tNs = frame.displayTimeNs;
    s.head = frame.head;
    s.controllers = frame.controllers;
    s.buttons = frame.buttons;
    s.desktop = frame.desktop;
    sanitize(s.head);
    for (TrackedPose& c : s.controllers) sanitize(c);
    return s;
}

TraceRecorder::TraceRecorder(AtomicFile out) : mOut(std::move(out)) {}

TraceRecorder::~TraceRecorder() = default;

Result<std::unique_ptr<TraceRecorder>> TraceRecorder::create(const std::filesystem::path& file,
                                                             const std::string& profile) {
    auto out = AtomicFile::create(file, AtomicFile::Uncommitted::Keep);
    if (!out) return out.error();
    std::unique_ptr<TraceRecorder> r(new TraceRecorder(std::move(out).value()));
    Trace header;
    header.profile = profile;
    header.timing = TraceTiming::Samples;
    // The header's JSON without its closing brace, then the samples array opened: every flush
    // leaves a file that finish() only has to close.
    std::string text = traceHeaderJson(header).dump();
    text.pop_back();
    r->mOut.stream() << text << ",\"samples\":[";
    PCVR_TRY(r->mOut.flush());
    return r;
}

Result<bool> TraceRecorder::add(const FrameInput& frame) {
    if (mFinished)
        return Error{ErrorKind::Other, mOut.path().string(), "", "recording already finished"};
    if (mSamples > 0 && frame.displayTimeNs <= mLastNs) return false;
    mOut.stream() << (mSamples > 0 ? ",\n" : "\n") << sampleToJson(sampleFromFrame(frame)).dump();
    if (mSamples == 0) mLastFlushNs = frame.displayTimeNs;
    ++mSamples;
    mLastNs = frame.displayTimeNs;
    if (mLastNs - mLastFlushNs >= 1'000'000'000) {
        PCVR_TRY(mOut.flush());
        mLastFlushNs = mLastNs;
    }
    if (!mOut.stream())
        return Error{ErrorKind::Other, mOut.partialPath().string(), "", "write failed"};
    return true;
}

Status TraceRecorder::finish() {
    if (mFinished) return Ok{};
    mFinished = true;
    if (mSamples == 0) {
        mOut.discard();
        return Error{ErrorKind::Other, mOut.path().string(), "", "no frame was recorded"};
    }
    mOut.stream() << "\n]}\n";
    return mOut.commit();
}

}  // namespace pcvr::hmd
