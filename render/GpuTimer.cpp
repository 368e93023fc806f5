#include "render/GpuTimer.h"

#include <cassert>

namespace pcvr::render {

double TimedFrame::totalMs() const {
    double sum = 0.0;
    for (const PassTime& p : passes) sum += p.gpuMs;
    return sum;
}

double TimedFrame::ms(std::string_view name) const {
    double sum = 0.0;
    for (const PassTime& p : passes)
        if (p.name == name) sum += p.gpuMs;
    return sum;
}

GpuTimer::GpuTimer(int framesInFlight) : mSlots(static_cast<std::size_t>(framesInFlight)) {
    assert(framesInFlight >= 1);
}

bool GpuTimer::ready(const Slot& slot) const {
    for (std::size_t i = 0; i < slot.used; ++i)
        if (!slot.entries[i].stop.available()) return false;
    return true;
}

void GpuTimer::collect(Slot& slot) {
    TimedFrame frame;
    frame.frame = slot.frame;
    frame.passes.reserve(slot.used);
    for (std::size_t i = 0; i < slot.used; ++i) {
        const Entry& e = slot.entries[i];
        const std::uint64_t t0 = e.start.result();
        const std::uint64_t t1 = e.stop.result();
        (e.part ? frame.parts : frame.passes)
            .push_back(PassTime{e.name, t1 > t0 ? static_cast<double>(t1 - t0) * 1e-6 : 0.0});
    }
    slot.pending = false;
    if (!mLatest || mLatest->frame < frame.frame) mLatest = std::move(frame);
}

void GpuTimer::collectReady() {
    // Oldest first, and stop at the first frame still in flight: results of one context arrive in
    // submission order, so nothing newer can be complete either.
    const std::size_t n = mSlots.size();
    for (std::size_t k = 0; k < n; ++k) {
        Slot& slot = mSlots[(mNextFrame + k) % n];
        if (!slot.pending) continue;
        if (!ready(slot)) break;
        collect(slot);
    }
}

void GpuTimer::beginFrame() {
    assert(!mCurrent && "beginFrame() twice without endFrame()");
    collectReady();
    Slot& slot = mSlots[mNextFrame % mSlots.size()];
    if (slot.pending) collect(slot);  // the ring is full: this waits for the oldest frame
    slot.frame = mNextFrame;
    slot.used = 0;
    mCurrent = &slot;
}

GpuTimer::Entry& GpuTimer::nextEntry() {
    Slot& slot = *mCurrent;
    if (slot.used == slot.entries.size())
        slot.entries.push_back(Entry{std::string(), gl::Query::create(GL_TIMESTAMP),
                                     gl::Query::create(GL_TIMESTAMP), false});
    return slot.entries[slot.used];
}

void GpuTimer::begin(std::string_view name) {
    assert(mCurrent && "begin() outside a frame");
    assert(!mInPass && "passes do not nest");
    // A part entry may be open below a pass's: the pass's entry is the one after the parts.
    Entry& e = nextEntry();
    e.name.assign(name);
    e.part = false;
    glQueryCounter(e.start.id(), GL_TIMESTAMP);
    mPassEntry = mCurrent->used++;
    mInPass = true;
}

void GpuTimer::end() {
    assert(mInPass && !mInPart);
    glQueryCounter(mCurrent->entries[mPassEntry].stop.id(), GL_TIMESTAMP);
    mInPass = false;
}

void GpuTimer::beginPart(std::string_view name) {
    assert(mInPass && "a part belongs to an open pass");
    assert(!mInPart && "parts do not nest");
    Entry& e = nextEntry();
    e.name.assign(name);
    e.part = true;
    glQueryCounter(e.start.id(), GL_TIMESTAMP);
    mInPart = true;
}

void GpuTimer::endPart() {
    assert(mInPart);
    glQueryCounter(mCurrent->entries[mCurrent->used].stop.id(), GL_TIMESTAMP);
    ++mCurrent->used;
    mInPart = false;
}

void GpuTimer::endFrame() {
    assert(mCurrent && !mInPass);
    mCurrent->pending = true;
    mCurrent = nullptr;
    ++mNextFrame;
}

const std::optional<TimedFrame>& GpuTimer::waitAll() {
    const std::size_t n = mSlots.size();
    for (std::size_t k = 0; k < n; ++k) {
        Slot& slot = mSlots[(mNextFrame + k) % n];
        if (slot.pending) collect(slot);
    }
    return mLatest;
}

PassScope::PassScope(GpuTimer* timer, std::string_view name)
    : mTimer(timer), mGroup(epoxy_gl_version() >= 43 || epoxy_has_gl_extension("GL_KHR_debug")) {
    if (mGroup)
        glPushDebugGroup(GL_DEBUG_SOURCE_APPLICATION, 0, static_cast<GLsizei>(name.size()),
                         name.data());
    if (mTimer) mTimer->begin(name);
}

PassScope::~PassScope() {
    if (mTimer) mTimer->end();
    if (mGroup) glPopDebugGroup();
}

}  // namespace pcvr::render
