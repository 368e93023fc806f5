#pragma once
// Records what any headset delivers, frame by frame, as a trace that replays to the same poses.

#include "core/AtomicFile.h"
#include "hmd/Trace.h"

#include <filesystem>
#include <memory>

namespace pcvr::hmd {

/** The trace sample a frame amounts to (its display time and everything tracked). A pose with a
 *  non-finite component or an unnormalised quaternion becomes invalid (identity). */
TraceSample sampleFromFrame(const FrameInput& frame);

/** Writes a trace while a session runs. Samples stream to FILE.partial, flushed at least once a
 *  second of trace time; finish() completes the JSON and renames it to FILE, so FILE is never
 *  seen half-written; a crash, or the recorder gone without finish(), leaves an earlier FILE
 *  untouched and FILE.partial with every flushed frame (docs/trace.md). The trace is timed by its
 *  samples (docs/trace.md): replayed, frame i is displayed at the time the recorded frame i was,
 *  with the same poses and buttons. Not thread-safe. */
class TraceRecorder {
  public:
    /** Starts FILE.partial with the header; profile names the headset profile to replay with
     *  (may be empty). Error kind Other when the file cannot be written or another recorder is
     *  writing FILE. */
    static Result<std::unique_ptr<TraceRecorder>> create(const std::filesystem::path& file,
                                                         const std::string& profile);
    ~TraceRecorder();
    TraceRecorder(const TraceRecorder&) = delete;
    TraceRecorder& operator=(const TraceRecorder&) = delete;

    /** Appends the frame. A frame not later than the last one recorded (a live clock that
     *  stood still) is skipped, as traces need strictly increasing times; returns whether it was
     *  kept. */
    Result<bool> add(const FrameInput& frame);
    /** Closes the trace and moves it into place. With no frame recorded, an error (an empty
     *  trace is not a trace) and FILE is left as it was. */
    Status finish();
    std::int64_t sampleCount() const { return mSamples; }
    const std::filesystem::path& partialPath() const { return mOut.partialPath(); }

  private:
    explicit TraceRecorder(AtomicFile out);

    /** Kept when the recorder goes without finish(): an interrupted recording is recoverable. */
    AtomicFile mOut;
    std::int64_t mSamples = 0;
    TimeNs mLastNs = 0;
    TimeNs mLastFlushNs = 0;
    bool mFinished = false;
};

}  // namespace pcvr::hmd
