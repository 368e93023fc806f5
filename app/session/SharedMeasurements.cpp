#include "app/session/SharedMeasurements.h"

#include "core/Log.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace pcvr::session {
namespace {

std::optional<glm::dvec3> vec3Of(const nlohmann::json& j) {
    if (!j.is_array() || j.size() != 3) return std::nullopt;
    glm::dvec3 v(0.0);
    for (int c = 0; c < 3; ++c) {
        if (!j[c].is_number()) return std::nullopt;
        v[c] = j[c].get<double>();
    }
    return v;
}

std::string text(const glm::dvec3& v) {
    std::ostringstream s;
    s.precision(10);
    s << "(" << v.x << ", " << v.y << ", " << v.z << ")";
    return s.str();
}

}  // namespace

Result<std::unique_ptr<SharedMeasurements>> SharedMeasurements::join(
    std::shared_ptr<MeasurementLink> link, const Box3d& bounds, double unitToMetre) {
    const std::string url = link->url();
    auto sceneText = link->scene();
    if (!sceneText) return sceneText.error();
    const nlohmann::json scene = nlohmann::json::parse(*sceneText, nullptr, false);
    const auto bad = [&](const std::string& what) { return badInput(url, "/scene", what); };
    if (!scene.is_object() || !scene.contains("bounds") || !scene["bounds"].is_object())
        return bad("no bounds: is this a pcvr serve server?");
    const auto min = vec3Of(scene["bounds"].value("min", nlohmann::json()));
    const auto max = vec3Of(scene["bounds"].value("max", nlohmann::json()));
    if (!min || !max) return bad("bounds are not two points");
    const double theirUnit = scene.contains("unit_to_metre") && scene["unit_to_metre"].is_number()
                                 ? scene["unit_to_metre"].get<double>()
                                 : 0.0;
    // Data read alike gives the same bounds to the bit; the tolerance only forgives a
    // rounding of a different build.
    const double extent = bounds.empty() ? 1.0 : std::max(1.0, glm::length(bounds.size()));
    const double tolerance = 1e-6 * extent;
    const bool same =
        !bounds.empty() &&
        glm::all(glm::lessThanEqual(glm::abs(*min - bounds.min), glm::dvec3(tolerance))) &&
        glm::all(glm::lessThanEqual(glm::abs(*max - bounds.max), glm::dvec3(tolerance)));
    if (!same)
        return bad("the server shows other data: its bounds " + text(*min) + " .. " + text(*max) +
                   ", this scene's " + text(bounds.min) + " .. " + text(bounds.max) +
                   " (world units); join a server of the same scene");
    if (std::abs(theirUnit - unitToMetre) > 1e-9 * unitToMetre)
        return bad("the server's unit_to_metre " + std::to_string(theirUnit) +
                   " is not this scene's " + std::to_string(unitToMetre));
    std::unique_ptr<SharedMeasurements> shared(
        new SharedMeasurements(std::move(link), unitToMetre));
    shared->mThread = std::thread([s = shared.get()] { s->loop(); });
    logInfo("joined " + url + ": measurements are shared with its viewers");
    return shared;
}

SharedMeasurements::SharedMeasurements(std::shared_ptr<MeasurementLink> link, double unitToMetre)
    : mLink(std::move(link)),
      mUnitToMetre(unitToMetre),
      mOthers(std::make_shared<const std::vector<interaction::Measurement>>()) {}

SharedMeasurements::~SharedMeasurements() {
    {
        std::lock_guard lock(mMutex);
        mStop = true;
    }
    mWake.notify_all();
    if (mThread.joinable()) mThread.join();
}

void SharedMeasurements::send(const interaction::Measurement& m) {
    {
        std::lock_guard lock(mMutex);
        mQueue.push_back(m);
        mKick = true;
    }
    mWake.notify_all();
}

std::shared_ptr<const std::vector<interaction::Measurement>> SharedMeasurements::others() const {
    std::lock_guard lock(mMutex);
    return mOthers;
}

bool SharedMeasurements::reachable() const {
    std::lock_guard lock(mMutex);
    return mReachable;
}

bool SharedMeasurements::flush(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mMutex);
    // A round under way may have taken the queue before the last send: wait for the next.
    const std::uint64_t want = mStarted + 1;
    mKick = true;
    mWake.notify_all();
    const bool done = mDone.wait_for(lock, timeout, [&] { return mRounds >= want; });
    return done && mReachable;
}

void SharedMeasurements::loop() {
    std::unique_lock lock(mMutex);
    while (!mStop) {
        mKick = false;
        ++mStarted;
        lock.unlock();
        exchange();
        lock.lock();
        ++mRounds;
        mDone.notify_all();
        mWake.wait_for(lock, kPollInterval, [&] { return mStop || mKick; });
    }
}

bool SharedMeasurements::exchange() {
    for (;;) {
        std::optional<interaction::Measurement> next;
        {
            std::lock_guard lock(mMutex);
            if (!mQueue.empty()) next = mQueue.front();
        }
        if (!next) break;
        const std::string body =
            interaction::measurementsJson(std::span(&*next, 1), mUnitToMetre).dump();
        const Status posted = mLink->post(body);
        if (!posted) {
            noteReachable(false, posted.error().message());
            return false;
        }
        std::lock_guard lock(mMutex);
        mQueue.pop_front();
        mSent.push_back(next->points);
    }
    auto list = mLink->measurements(mRevision);
    if (!list) {
        noteReachable(false, list.error().message());
        return false;
    }
    noteReachable(true, {});
    if (!*list) return true;  // unchanged
    auto parsed = interaction::parseMeasurements((*list)->body, mLink->url() + "/measurements");
    if (!parsed) {
        logWarn("measurements not taken: " + parsed.error().message());
        return true;
    }
    // What this session sent comes back among the others: each sent one is matched once, by
    // its points (JSON keeps doubles exactly).
    std::vector<bool> matched(mSent.size(), false);
    auto others = std::make_shared<std::vector<interaction::Measurement>>();
    for (interaction::Measurement& m : *parsed) {
        std::size_t i = 0;
        while (i < mSent.size() && (matched[i] || mSent[i] != m.points)) ++i;
        if (i < mSent.size())
            matched[i] = true;
        else
            others->push_back(std::move(m));
    }
    mRevision = (*list)->revision;
    std::lock_guard lock(mMutex);
    mOthers = std::move(others);
    return true;
}

void SharedMeasurements::noteReachable(bool ok, const std::string& why) {
    std::lock_guard lock(mMutex);
    if (ok == mReachable) return;
    mReachable = ok;
    if (ok)
        logInfo(mLink->url() + ": the server answers again; measurements are shared again");
    else
        logWarn(why + "; the session goes on, its measurements queued until the server answers");
}

}  // namespace pcvr::session
