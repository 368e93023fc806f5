#include "hmd/Script.h"

#include "hmd/Profiles.h"
#include "hmd/detail/Orientation.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace pcvr::hmd {
namespace {

// ---- Tracks: one value over time, as keyframes ------------------------------------------------

glm::dvec3 blend(const glm::dvec3& a, const glm::dvec3& b, double f) {
    return glm::mix(a, b, f);
}
double blend(double a, double b, double f) {
    return a + (b - a) * f;
}
glm::dquat blend(const glm::dquat& a, const glm::dquat& b, double f) {
    return glm::normalize(glm::slerp(a, b, f));
}

/** A value that moves: linear (slerp for orientations) between keyframes, held outside them.
 *  Motions on one track must not overlap, which is what makes "from" well defined. */
template <typename V>
class MotionTrack {
  public:
    explicit MotionTrack(V initial) : mInitial(initial) {}
    V at(TimeNs t) const {
        if (mKeys.empty()) return mInitial;
        // The first key after t: every key at t is behind it, so a change "at once" (two keys at
        // one time) has happened at that time, whatever motions follow it.
        const auto next = std::upper_bound(mKeys.begin(), mKeys.end(), t,
                                           [](TimeNs v, const auto& k) { return v < k.first; });
        if (next == mKeys.begin()) return mKeys.front().second;
        if (next == mKeys.end()) return mKeys.back().second;
        const auto& [t1, v1] = *next;
        const auto& [t0, v0] = *(next - 1);
        return blend(v0, v1, static_cast<double>(t - t0) / static_cast<double>(t1 - t0));
    }
    /** Moves to target over [t0, t1]; false if that starts before the track's last motion ends. */
    bool moveTo(TimeNs t0, TimeNs t1, V target) {
        if (!mKeys.empty() && t0 < mKeys.back().first) return false;
        const V from = at(t0);
        mKeys.emplace_back(t0, from);
        mKeys.emplace_back(t1, target);
        return true;
    }
    TimeNs endNs() const { return mKeys.empty() ? 0 : mKeys.back().first; }

  private:
    V mInitial;
    std::vector<std::pair<TimeNs, V>> mKeys;
};

/** A value that steps: the latest change at or before t; a later line wins a tie. */
template <typename V>
class StepTrack {
  public:
    StepTrack() = default;
    explicit StepTrack(V initial) : mInitial(initial) {}
    V at(TimeNs t) const {
        V v = mInitial;
        for (const auto& [kt, kv] : mKeys)
            if (kt <= t) v = kv;
        return v;
    }
    /** Holds v over [t0, t1), then returns to the initial value. */
    void holdFor(TimeNs t0, TimeNs t1, V v) {
        insert(t0, v);
        insert(t1, mInitial);
    }
    TimeNs endNs() const { return mKeys.empty() ? 0 : mKeys.back().first; }

  private:
    void insert(TimeNs t, V v) {
        const auto pos = std::upper_bound(mKeys.begin(), mKeys.end(), t,
                                          [](TimeNs x, const auto& k) { return x < k.first; });
        mKeys.insert(pos, {t, v});
    }
    V mInitial{};
    std::vector<std::pair<TimeNs, V>> mKeys;
};

// ---- The body model ------------------------------------------------------------------------

glm::dquat yawRotation(double deg) {
    return glm::angleAxis(glm::radians(deg), glm::dvec3(0.0, 1.0, 0.0));
}

struct HandTracks {
    explicit HandTracks(glm::dvec3 rest) : offset(rest) {}
    MotionTrack<glm::dvec3> offset;  // from the head, in the body frame
    MotionTrack<glm::dquat> orientation{glm::dquat(1, 0, 0, 0)};  // in the body frame
    StepTrack<float> trigger;
    StepTrack<bool> grip, menu, a, b, axisTouched, axisClicked;
    StepTrack<glm::vec2> axis{glm::vec2(0.0f)};
    StepTrack<bool> lost;
};

struct Body {
    MotionTrack<glm::dvec3> head{glm::dvec3(0.0, 1.7, 0.0)};
    MotionTrack<double> yawDeg{0.0};      // the body's facing, about +Y, 0 facing -Z
    MotionTrack<double> lookYawDeg{0.0};  // the head relative to the body
    MotionTrack<double> lookPitchDeg{0.0};
    StepTrack<bool> headLost;
    std::array<HandTracks, 2> hands{HandTracks(glm::dvec3(-0.2, -0.5, -0.3)),
                                    HandTracks(glm::dvec3(0.2, -0.5, -0.3))};
    std::map<std::string, StepTrack<bool>> keys;
    std::map<std::string, StepTrack<bool>> padButtons;
    std::array<StepTrack<glm::vec2>, 2> sticks{StepTrack<glm::vec2>(glm::vec2(0.0f)),
                                               StepTrack<glm::vec2>(glm::vec2(0.0f))};
    std::array<StepTrack<float>, 2> padTriggers;

    glm::dvec3 handPosition(int h, TimeNs t) const {
        return head.at(t) + yawRotation(yawDeg.at(t)) * hands[h].offset.at(t);
    }

    TraceSample sample(TimeNs t) const {
        TraceSample s;
        s.tNs = t;
        const glm::dquat body = yawRotation(yawDeg.at(t));
        s.head.valid = !headLost.at(t);
        s.head.pose.position = head.at(t);
        s.head.pose.orientation =
            glm::normalize(body * yawRotation(lookYawDeg.at(t)) *
                           glm::angleAxis(glm::radians(lookPitchDeg.at(t)), glm::dvec3(1, 0, 0)));
        for (int h = 0; h < 2; ++h) {
            const HandTracks& k = hands[h];
            s.controllers[h].valid = !k.lost.at(t);
            s.controllers[h].pose.position = handPosition(h, t);
            s.controllers[h].pose.orientation = glm::normalize(body * k.orientation.at(t));
            ControllerState& b = s.buttons[h];
            b.trigger = k.trigger.at(t);
            b.grip = k.grip.at(t);
            b.menu = k.menu.at(t);
            b.a = k.a.at(t);
            b.b = k.b.at(t);
            b.axis = k.axis.at(t);
            b.axisTouched = k.axisTouched.at(t);
            b.axisClicked = k.axisClicked.at(t);
        }
        for (const auto& [name, track] : keys)
            if (track.at(t)) s.desktop.keysDown.push_back(name);
        for (const auto& [name, track] : padButtons)
            if (track.at(t)) s.desktop.buttonsDown.push_back(name);
        s.desktop.leftStick = sticks[0].at(t);
        s.desktop.rightStick = sticks[1].at(t);
        s.desktop.leftTrigger = padTriggers[0].at(t);
        s.desktop.rightTrigger = padTriggers[1].at(t);
        return s;
    }
};

// ---- Parsing --------------------------------------------------------------------------------

/** The words of one line, read left to right; every failure names the line. */
class Line {
  public:
    Line(const std::string& file, std::size_t number, const std::string& text)
        : mFile(file), mNumber(number) {
        std::istringstream in(text.substr(0, text.find('#')));
        for (std::string w; in >> w;) mWords.push_back(w);
    }
    bool empty() const { return mWords.empty(); }
    bool done() const { return mPos >= mWords.size(); }
    Error fail(const std::string& what) const { return badInputLine(mFile, mNumber, what); }
    const std::string& peek() const {
        static const std::string kNone;
        return done() ? kNone : mWords[mPos];
    }
    bool accept(const std::string& w) {
        if (peek() != w) return false;
        ++mPos;
        return true;
    }
    Result<std::string> word(const char* what) {
        if (done()) return fail(std::string("expected ") + what);
        return mWords[mPos++];
    }
    Status expect(const std::string& w) {
        if (!accept(w))
            return fail("expected '" + w + "'" + (done() ? "" : ", found '" + peek() + "'"));
        return Ok{};
    }
    Result<double> number(const char* what) {
        if (done()) return fail(std::string("expected ") + what);
        const std::string& w = mWords[mPos];
        char* end = nullptr;
        const double v = std::strtod(w.c_str(), &end);
        if (end != w.c_str() + w.size() || !std::isfinite(v))
            return fail(std::string("expected ") + what + ", found '" + w + "'");
        ++mPos;
        return v;
    }
    Result<glm::dvec3> vec3(const char* what) {
        glm::dvec3 v{0.0};
        for (int i = 0; i < 3; ++i) {
            auto x = number(what);
            if (!x) return x.error();
            v[i] = *x;
        }
        return v;
    }
    /** "T s" or "T ms" as nanoseconds (>= 0). */
    Result<TimeNs> duration() {
        auto v = number("a duration");
        if (!v) return v.error();
        double scale = 0.0;
        if (accept("s"))
            scale = 1e9;
        else if (accept("ms"))
            scale = 1e6;
        else
            return fail("a duration needs a unit, s or ms");
        if (*v < 0.0 || *v > kMaxScriptSeconds) return fail("duration out of range");
        return static_cast<TimeNs>(std::llround(*v * scale));
    }
    /** An optional "in T s"; 0 when absent (the change happens at once). */
    Result<TimeNs> optionalIn() {
        if (!accept("in")) return TimeNs{0};
        return duration();
    }
    Result<TimeNs> requiredFor() {
        PCVR_TRY(expect("for"));
        return duration();
    }
    Status end() {
        if (!done()) return fail("unexpected '" + peek() + "'");
        return Ok{};
    }
    Result<int> hand() {
        auto w = word("left or right");
        if (!w) return w.error();
        if (*w == "left") return 0;
        if (*w == "right") return 1;
        return fail("expected left or right, found '" + *w + "'");
    }

  private:
    const std::string& mFile;
    std::size_t mNumber;
    std::vector<std::string> mWords;
    std::size_t mPos = 0;
};

/** Runs one command starting at t0; returns its duration (how far it moves the clock). */
Result<TimeNs> command(Line& l, Body& body, TimeNs t0) {
    auto name = l.word("a command");
    if (!name) return name.error();
    const std::string& cmd = *name;
    const auto motion = [&](auto& track, TimeNs d, auto target,
                            const char* what) -> Result<TimeNs> {
        PCVR_TRY(l.end());
        if (!track.moveTo(t0, t0 + d, target))
            return l.fail(std::string("overlaps the previous motion of the ") + what);
        return d;
    };

    if (cmd == "hold") {
        auto d = l.duration();
        if (!d) return d.error();
        PCVR_TRY(l.end());
        return *d;
    }
    if (cmd == "walk") {
        glm::dvec3 target;
        if (l.accept("to")) {
            auto p = l.vec3("x y z");
            if (!p) return p.error();
            target = *p;
        } else {
            auto dir = l.word("to, forward, back, left, right, up or down");
            if (!dir) return dir.error();
            static const std::map<std::string, glm::dvec3> kDirs = {
                {"forward", {0, 0, -1}}, {"back", {0, 0, 1}}, {"left", {-1, 0, 0}},
                {"right", {1, 0, 0}},    {"up", {0, 1, 0}},   {"down", {0, -1, 0}}};
            const auto it = kDirs.find(*dir);
            if (it == kDirs.end()) return l.fail("unknown direction '" + *dir + "'");
            auto dist = l.number("a distance in metres");
            if (!dist) return dist.error();
            target = body.head.at(t0) + yawRotation(body.yawDeg.at(t0)) * (it->second * *dist);
        }
        PCVR_TRY(l.expect("in"));
        auto d = l.duration();
        if (!d) return d.error();
        return motion(body.head, *d, target, "head");
    }
    if (cmd == "turn") {
        const bool by = l.accept("by");
        if (!by) PCVR_TRY(l.expect("to"));
        auto deg = l.number("degrees");
        if (!deg) return deg.error();
        auto d = l.optionalIn();
        if (!d) return d.error();
        return motion(body.yawDeg, *d, by ? body.yawDeg.at(t0) + *deg : *deg, "body's turn");
    }
    if (cmd == "look") {
        auto yaw = l.number("yaw degrees");
        if (!yaw) return yaw.error();
        auto pitch = l.number("pitch degrees");
        if (!pitch) return pitch.error();
        if (std::abs(*pitch) > 90.0) return l.fail("pitch must be within -90..90 degrees");
        auto d = l.optionalIn();
        if (!d) return d.error();
        PCVR_TRY(l.end());
        if (!body.lookYawDeg.moveTo(t0, t0 + *d, *yaw) ||
            !body.lookPitchDeg.moveTo(t0, t0 + *d, *pitch))
            return l.fail("overlaps the previous motion of the head's look");
        return *d;
    }
    if (cmd == "start") {
        auto p = l.vec3("x y z");
        if (!p) return p.error();
        if (t0 != 0) return l.fail("start must come before the first motion");
        return motion(body.head, 0, *p, "head");
    }
    if (cmd == "hand") {
        auto h = l.hand();
        if (!h) return h.error();
        PCVR_TRY(l.expect("at"));
        auto p = l.vec3("dx dy dz (right, up, back of the head)");
        if (!p) return p.error();
        auto d = l.optionalIn();
        if (!d) return d.error();
        return motion(body.hands[*h].offset, *d, *p, "hand");
    }
    if (cmd == "point") {
        auto h = l.hand();
        if (!h) return h.error();
        PCVR_TRY(l.expect("at"));
        auto p = l.vec3("x y z");
        if (!p) return p.error();
        auto d = l.optionalIn();
        if (!d) return d.error();
        // Aim from where the hand will be when the motion ends.
        const TimeNs t1 = t0 + *d;
        const glm::dvec3 dir = *p - body.handPosition(*h, t1);
        if (glm::length(dir) < 1e-9) return l.fail("the target is where the hand is");
        const glm::dquat local =
            glm::inverse(yawRotation(body.yawDeg.at(t1))) * detail::lookAlong(dir);
        return motion(body.hands[*h].orientation, *d, glm::normalize(local), "hand's aim");
    }
    if (cmd == "press") {
        auto h = l.hand();
        if (!h) return h.error();
        auto button = l.word("a button");
        if (!button) return button.error();
        HandTracks& k = body.hands[*h];
        if (*button == "trigger") {
            double value = 1.0;
            if (l.peek() != "for") {
                auto v = l.number("a trigger value 0..1");
                if (!v) return v.error();
                if (*v < 0.0 || *v > 1.0) return l.fail("trigger value must be within 0..1");
                value = *v;
            }
            auto d = l.requiredFor();
            if (!d) return d.error();
            PCVR_TRY(l.end());
            k.trigger.holdFor(t0, t0 + *d, static_cast<float>(value));
            return *d;
        }
        StepTrack<bool>* track = *button == "grip"   ? &k.grip
                                 : *button == "menu" ? &k.menu
                                 : *button == "a"    ? &k.a
                                 : *button == "b"    ? &k.b
                                                     : nullptr;
        if (!track) return l.fail("unknown button '" + *button + "' (trigger, grip, menu, a, b)");
        auto d = l.requiredFor();
        if (!d) return d.error();
        PCVR_TRY(l.end());
        track->holdFor(t0, t0 + *d, true);
        return *d;
    }
    if (cmd == "touch" || cmd == "click") {
        auto h = l.hand();
        if (!h) return h.error();
        PCVR_TRY(l.expect("axis"));
        auto x = l.number("axis x");
        if (!x) return x.error();
        auto y = l.number("axis y");
        if (!y) return y.error();
        if (std::abs(*x) > 1.0 || std::abs(*y) > 1.0) return l.fail("axis must be within -1..1");
        auto d = l.requiredFor();
        if (!d) return d.error();
        PCVR_TRY(l.end());
        HandTracks& k = body.hands[*h];
        k.axis.holdFor(t0, t0 + *d, glm::vec2(static_cast<float>(*x), static_cast<float>(*y)));
        k.axisTouched.holdFor(t0, t0 + *d, true);
        if (cmd == "click") k.axisClicked.holdFor(t0, t0 + *d, true);
        return *d;
    }
    if (cmd == "lose") {
        auto w = l.word("head, left or right");
        if (!w) return w.error();
        StepTrack<bool>* track = *w == "head"    ? &body.headLost
                                 : *w == "left"  ? &body.hands[0].lost
                                 : *w == "right" ? &body.hands[1].lost
                                                 : nullptr;
        if (!track) return l.fail("expected head, left or right, found '" + *w + "'");
        auto d = l.requiredFor();
        if (!d) return d.error();
        PCVR_TRY(l.end());
        track->holdFor(t0, t0 + *d, true);
        return *d;
    }
    if (cmd == "key" || cmd == "button") {
        std::vector<std::string> names;
        while (!l.done() && l.peek() != "for") names.push_back(*l.word("a name"));
        if (names.empty()) return l.fail("expected at least one name");
        auto d = l.requiredFor();
        if (!d) return d.error();
        PCVR_TRY(l.end());
        auto& map = cmd == "key" ? body.keys : body.padButtons;
        for (const std::string& n : names) map[n].holdFor(t0, t0 + *d, true);
        return *d;
    }
    if (cmd == "stick" || cmd == "pad_trigger") {
        auto h = l.hand();
        if (!h) return h.error();
        if (cmd == "stick") {
            auto x = l.number("stick x");
            if (!x) return x.error();
            auto y = l.number("stick y");
            if (!y) return y.error();
            if (std::abs(*x) > 1.0 || std::abs(*y) > 1.0)
                return l.fail("stick must be within -1..1");
            auto d = l.requiredFor();
            if (!d) return d.error();
            PCVR_TRY(l.end());
            body.sticks[*h].holdFor(t0, t0 + *d,
                                    glm::vec2(static_cast<float>(*x), static_cast<float>(*y)));
            return *d;
        }
        auto v = l.number("a trigger value 0..1");
        if (!v) return v.error();
        if (*v < 0.0 || *v > 1.0) return l.fail("trigger value must be within 0..1");
        auto d = l.requiredFor();
        if (!d) return d.error();
        PCVR_TRY(l.end());
        body.padTriggers[*h].holdFor(t0, t0 + *d, static_cast<float>(*v));
        return *d;
    }
    return l.fail("unknown command '" + cmd + "'");
}

}  // namespace

Result<Trace> expandScript(std::span<const std::string> lines, const std::string& file,
                           double rateHz) {
    Trace trace;
    // Header lines first: they decide the rate whatever their place.
    bool rateGiven = false;
    for (std::size_t i = 0; i < lines.size(); ++i) {
        Line l(file, i + 1, lines[i]);
        if (l.accept("rate")) {
            auto r = l.number("a rate in Hz");
            if (!r) return r.error();
            if (*r < 1.0 || *r > 10000.0) return l.fail("rate must be within 1..10000 Hz");
            PCVR_TRY(l.end());
            rateHz = *r;
            rateGiven = true;
        } else if (l.accept("profile")) {
            auto name = l.word("a headset profile");
            if (!name) return name.error();
            PCVR_TRY(l.end());
            auto p = profileByName(*name);
            if (!p) return l.fail(p.error().what);
            trace.profile = *name;
            if (!rateGiven) rateHz = p->refreshHz;
        }
    }
    if (!(rateHz > 0.0)) return badInput(file, "", "sample rate must be positive");

    Body body;
    TimeNs cursor = 0;
    TimeNs lastStart = 0;
    TimeNs end = 0;
    for (std::size_t i = 0; i < lines.size(); ++i) {
        Line l(file, i + 1, lines[i]);
        if (l.empty() || l.peek() == "rate" || l.peek() == "profile") continue;
        // "and CMD" runs alongside the previous command instead of after it.
        const bool parallel = l.accept("and");
        const TimeNs t0 = parallel ? lastStart : cursor;
        auto d = command(l, body, t0);
        if (!d) return d.error();
        if (static_cast<double>(t0 + *d) > kMaxScriptSeconds * 1e9)
            return l.fail("the script runs past " + std::to_string(kMaxScriptSeconds) + " s");
        lastStart = t0;
        cursor = std::max(cursor, t0 + *d);
        end = std::max(end, cursor);
    }

    const auto count =
        static_cast<std::int64_t>(std::ceil(static_cast<double>(end) * 1e-9 * rateHz - 1e-9)) + 1;
    if (count > kMaxScriptSamples)
        return badInput(file, "",
                        "the script expands to " + std::to_string(count) + " samples (at most " +
                            std::to_string(kMaxScriptSamples) + "); lower its rate or length");
    trace.samples.reserve(static_cast<std::size_t>(count));
    for (std::int64_t k = 0; k < count; ++k) {
        const TimeNs t =
            std::min(end, static_cast<TimeNs>(std::llround(static_cast<double>(k) * 1e9 / rateHz)));
        if (!trace.samples.empty() && t <= trace.samples.back().tNs) break;
        trace.samples.push_back(body.sample(t));
    }
    if (trace.samples.back().tNs < end) trace.samples.push_back(body.sample(end));
    return trace;
}

Result<Trace> parseScriptText(const std::string& text, const std::string& file, double rateHz) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return expandScript(lines, file, rateHz);
}

Result<Trace> loadScript(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) return badInput(file.string(), "", "cannot open script");
    std::ostringstream text;
    text << in.rdbuf();
    return parseScriptText(text.str(), file.string(), 90.0);
}

}  // namespace pcvr::hmd
