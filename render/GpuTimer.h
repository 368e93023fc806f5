#pragma once
// Named GPU pass timings from GL_TIMESTAMP query pairs, read frames later so that reading never
// stalls the pipeline in a live session; waitAll() gives exact per-frame numbers in replay.

#include "render/gl/Gl.h"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pcvr::render {

/** The GPU time of one named pass in one frame. */
struct PassTime {
    std::string name;
    double gpuMs = 0.0;
};

/** Every timed pass of one frame, in the order they ran. */
struct TimedFrame {
    std::uint64_t frame = 0;  ///< the index beginFrame() gave it, counted from 0
    std::vector<PassTime> passes;
    /** Parts of passes (beginPart), in the order they ran; not counted in totalMs(). */
    std::vector<PassTime> parts;
    double totalMs() const;
    /** Sum of passes called name (a pass may run more than once in a frame); 0 when absent. */
    double ms(std::string_view name) const;
};

/** A ring of frames in flight, each with its own queries. Frame protocol: beginFrame(), then any
 *  number of non-nested begin(name)/end() pairs (or PassScope), then endFrame(). Needs a current
 *  GL context for its whole life. */
class GpuTimer {
  public:
    /** framesInFlight >= 1: how many frames may wait for results before beginFrame() has to block
     *  for the oldest one. */
    explicit GpuTimer(int framesInFlight = 4);

    /** Starts a frame; first collects, without waiting, every earlier frame whose results are in.
     */
    void beginFrame();
    void begin(std::string_view name);
    void end();
    /** A part of the pass now open, timed under name in TimedFrame::parts: how a pass breaks
     *  its time down. Parts do not nest. */
    void beginPart(std::string_view name);
    void endPart();
    void endFrame();

    /** The newest frame whose results have all arrived, if any. */
    const std::optional<TimedFrame>& latest() const { return mLatest; }
    /** Blocks until every ended frame has its results; then latest() is the last ended frame. */
    const std::optional<TimedFrame>& waitAll();
    /** Index the next beginFrame() will give. */
    std::uint64_t nextFrame() const { return mNextFrame; }

  private:
    /** A pass timed by two GL_TIMESTAMP counters rather than a GL_TIME_ELAPSED query: Mesa's
     *  llvmpipe measures a context's first elapsed-time query from time zero. */
    struct Entry {
        std::string name;
        gl::Query start;
        gl::Query stop;
        bool part = false;
    };
    struct Slot {
        std::uint64_t frame = 0;
        bool pending = false;  ///< ended, results not yet read
        std::size_t used = 0;
        std::vector<Entry> entries;
    };
    bool ready(const Slot& slot) const;
    void collect(Slot& slot);
    void collectReady();

    std::vector<Slot> mSlots;
    std::uint64_t mNextFrame = 0;
    /** The next entry of the current slot, made when the slot has none left. */
    Entry& nextEntry();

    Slot* mCurrent = nullptr;
    bool mInPass = false;
    bool mInPart = false;
    std::size_t mPassEntry = 0;  ///< the open pass's entry in the current slot
    std::optional<TimedFrame> mLatest;
};

/** A named pass for its lifetime: a GL debug group (when KHR_debug is present), timed under the
 *  same name when timer is not null. */
class PassScope {
  public:
    PassScope(GpuTimer* timer, std::string_view name);
    ~PassScope();
    PassScope(const PassScope&) = delete;
    PassScope& operator=(const PassScope&) = delete;

  private:
    GpuTimer* mTimer;
    bool mGroup;
};

/** A part of the open pass (GpuTimer::beginPart) for its lifetime; nothing when timer is null. */
class PartScope {
  public:
    PartScope(GpuTimer* timer, std::string_view name) : mTimer(timer) {
        if (mTimer) mTimer->beginPart(name);
    }
    ~PartScope() {
        if (mTimer) mTimer->endPart();
    }
    PartScope(const PartScope&) = delete;
    PartScope& operator=(const PartScope&) = delete;

  private:
    GpuTimer* mTimer;
};

}  // namespace pcvr::render
