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

TraceRecorder::TraceRecorder(std::filesystem::path file, std::filesystem::path partial)
    : mFile(std::move(file)), mPartial(std::move(partial)) {}

TraceRecorder::~TraceRecorder() = default;

Result<std::unique_ptr<TraceRecorder>> TraceRecorder::create(const std::filesystem::path& file,
                                                             const std::string& profile) {
    std::unique_ptr<TraceRecorder> r(new TraceRecorder(file, file.string() + ".partial"));
    r->mOut.open(r->mPartial, std::ios::trunc);
    if (!r->mOut)
        return Error{ErrorKind::Other, r->mPartial.string(), "", "cannot write the recording"};
    Trace header;
    header.profile = profile;
    header.timing = TraceTiming::Samples;
    // The header's JSON without its closing brace, then the samples array opened: every flush
    // leaves a file that finish() only has to close.
    std::string text = traceHeaderJson(header).dump();
    text.pop_back();
    r->mOut << text << ",\"samples\":[";
    r->mOut.flush();
    if (!r->mOut) return Error{ErrorKind::Other, r->mPartial.string(), "", "write failed"};
    return r;
}

Result<bool> TraceRecorder::add(const FrameInput& frame) {
    if (mFinished) return Error{ErrorKind::Other, mFile.string(), "", "recording already finished"};
    if (mSamples > 0 && frame.displayTimeNs <= mLastNs) return false;
    mOut << (mSamples > 0 ? ",\n" : "\n") << sampleToJson(sampleFromFrame(frame)).dump();
    if (mSamples == 0) mLastFlushNs = frame.displayTimeNs;
    ++mSamples;
    mLastNs = frame.displayTimeNs;
    if (mLastNs - mLastFlushNs >= 1'000'000'000) {
        mOut.flush();
        mLastFlushNs = mLastNs;
    }
    if (!mOut) return Error{ErrorKind::Other, mPartial.string(), "", "write failed"};
    return true;
}

Status TraceRecorder::finish() {
    if (mFinished) return Ok{};
    mFinished = true;
    if (mSamples == 0) {
        mOut.close();
        std::error_code ec;
        std::filesystem::remove(mPartial, ec);
        return Error{ErrorKind::Other, mFile.string(), "", "no frame was recorded"};
    }
    mOut << "\n]}\n";
    mOut.close();
    if (!mOut) return Error{ErrorKind::Other, mPartial.string(), "", "write failed"};
    std::error_code ec;
    std::filesystem::rename(mPartial, mFile, ec);
    if (ec) return Error{ErrorKind::Other, mFile.string(), "", "rename failed: " + ec.message()};
    return Ok{};
}

}  // namespace pcvr::hmd
