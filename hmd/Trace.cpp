#include "hmd/Trace.h"

#include "core/AtomicFile.h"
#include "hmd/Profiles.h"
#include "hmd/Script.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <string_view>

namespace pcvr::hmd {
namespace {

using nlohmann::json;

/** Parsing context: which sample, to make every error name it. */
struct Ctx {
    const std::string& file;
    std::string where;
    Error fail(const std::string& what) const { return badInput(file, where, what); }
};

Result<double> number(const Ctx& c, const json& j, const char* key) {
    if (!j.is_number()) return c.fail(std::string(key) + " must be a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) return c.fail(std::string(key) + " is not finite");
    return v;
}

template <int N>
Result<glm::vec<N, double>> vector(const Ctx& c, const json& obj, const char* key) {
    const auto it = obj.find(key);
    if (it == obj.end()) return c.fail(std::string("missing ") + key);
    if (!it->is_array() || it->size() != N)
        return c.fail(std::string(key) + " must be an array of " + std::to_string(N) + " numbers");
    glm::vec<N, double> v;
    for (int i = 0; i < N; ++i) {
        // NaN cannot be written in JSON; null is what writers produce for it.
        if ((*it)[i].is_null()) return c.fail(std::string(key) + " is NaN or null");
        auto x = number(c, (*it)[i], key);
        if (!x) return x.error();
        v[i] = *x;
    }
    return v;
}

Result<TrackedPose> pose(const Ctx& c, const json& obj) {
    if (!obj.is_object()) return c.fail("pose must be an object");
    TrackedPose out;
    if (obj.contains("valid") && !obj["valid"].is_boolean())
        return c.fail("valid must be true or false");
    out.valid = obj.value("valid", true);
    auto p = vector<3>(c, obj, "position");
    if (!p) return p.error();
    auto q = vector<4>(c, obj, "orientation");
    if (!q) return q.error();
    const glm::dvec4 qv = *q;
    const double norm = glm::length(qv);
    if (std::abs(norm - 1.0) > kQuaternionNormTolerance)
        return c.fail("orientation is not a unit quaternion (norm " + std::to_string(norm) + ")");
    out.pose.position = *p;
    // A quaternion normalised in double is left bit for bit as written, so that a recording
    // reads back as it was recorded; only visibly unnormalised ones are divided by their norm.
    const double scale = std::abs(norm - 1.0) > 1e-12 ? 1.0 / norm : 1.0;
    out.pose.orientation = glm::dquat(qv[0] * scale, qv[1] * scale, qv[2] * scale, qv[3] * scale);
    return out;
}

Status controller(const Ctx& c, const json& obj, TrackedPose& poseOut, ControllerState& st) {
    auto p = pose(c, obj);
    if (!p) return p.error();
    poseOut = *p;
    if (obj.contains("trigger")) {
        auto t = number(c, obj["trigger"], "trigger");
        if (!t) return t.error();
        if (*t < 0.0 || *t > 1.0) return c.fail("trigger must be within 0..1");
        st.trigger = static_cast<float>(*t);
    }
    if (obj.contains("axis")) {
        auto a = vector<2>(c, obj, "axis");
        if (!a) return a.error();
        st.axis = glm::vec2(glm::clamp(*a, -1.0, 1.0));
    }
    const auto flag = [&](const char* key, bool& dst) -> Status {
        dst = false;
        if (!obj.contains(key)) return Ok{};
        if (!obj[key].is_boolean()) return c.fail(std::string(key) + " must be true or false");
        dst = obj[key].get<bool>();
        return Ok{};
    };
    PCVR_TRY(flag("grip", st.grip));
    PCVR_TRY(flag("axis_touched", st.axisTouched));
    PCVR_TRY(flag("axis_clicked", st.axisClicked));
    PCVR_TRY(flag("menu", st.menu));
    PCVR_TRY(flag("a", st.a));
    PCVR_TRY(flag("b", st.b));
    return Ok{};
}

Status desktop(const Ctx& c, const json& obj, DesktopInput& d) {
    if (!obj.is_object()) return c.fail("desktop must be an object");
    const auto strings = [&](const char* key, std::vector<std::string>& dst) -> Status {
        if (!obj.contains(key)) return Ok{};
        if (!obj[key].is_array()) return c.fail(std::string(key) + " must be an array of names");
        for (const json& k : obj[key]) {
            if (!k.is_string()) return c.fail(std::string(key) + " must be an array of names");
            dst.push_back(k.get<std::string>());
        }
        return Ok{};
    };
    PCVR_TRY(strings("keys", d.keysDown));
    PCVR_TRY(strings("buttons", d.buttonsDown));
    for (auto [key, dst] :
         {std::pair{"left_stick", &d.leftStick}, {"right_stick", &d.rightStick}}) {
        if (!obj.contains(key)) continue;
        auto v = vector<2>(c, obj, key);
        if (!v) return v.error();
        *dst = glm::vec2(glm::clamp(*v, -1.0, 1.0));
    }
    for (auto [key, dst] :
         {std::pair{"left_trigger", &d.leftTrigger}, {"right_trigger", &d.rightTrigger}}) {
        if (!obj.contains(key)) continue;
        auto v = number(c, obj[key], key);
        if (!v) return v.error();
        *dst = static_cast<float>(std::clamp(*v, 0.0, 1.0));
    }
    return Ok{};
}

json poseJson(const TrackedPose& p) {
    const glm::dquat& q = p.pose.orientation;
    json j = {{"position", {p.pose.position.x, p.pose.position.y, p.pose.position.z}},
              {"orientation", {q.w, q.x, q.y, q.z}}};
    if (!p.valid) j["valid"] = false;
    return j;
}

}  // namespace

Result<Trace> parseTrace(const json& doc, const std::string& file) {
    Ctx top{file, ""};
    if (!doc.is_object()) return top.fail("a trace must be a JSON object");
    // Compared as JSON: value() would throw on a format that is not a string.
    if (!doc.contains("format") || doc["format"] != "pcvr-trace")
        return top.fail("format must be \"pcvr-trace\"");
    if (!doc.contains("version") || !doc["version"].is_number_integer())
        return top.fail("missing integer version");
    const int version = doc["version"].get<int>();
    if (version != Trace::kVersion)
        return top.fail("unknown trace version " + std::to_string(version) + " (this build reads " +
                        std::to_string(Trace::kVersion) + ")");
    // A key this build does not know (a typo, or one meant for another form) is named, never
    // dropped: it would otherwise change nothing and say nothing.
    static constexpr std::array<std::string_view, 9> kKeys = {"format",  "version", "profile",
                                                              "timing",  "effects", "description",
                                                              "samples", "script",  "rate_hz"};
    for (const auto& item : doc.items())
        if (std::find(kKeys.begin(), kKeys.end(), item.key()) == kKeys.end())
            return Ctx{file, item.key()}.fail(
                "unknown key (a trace has format, version, profile, timing, effects, "
                "description, and samples or script with rate_hz)");
    if (doc.contains("rate_hz") && !doc.contains("script"))
        return Ctx{file, "rate_hz"}.fail("used only with a script (samples carry their own times)");
    Trace trace;
    if (doc.contains("profile") && !doc["profile"].is_string())
        return top.fail("profile must be a string");
    trace.profile = doc.value("profile", "");
    if (doc.contains("timing")) {
        const json& timing = doc["timing"];
        if (timing == "samples")
            trace.timing = TraceTiming::Samples;
        else if (timing != "refresh")
            return top.fail("timing must be \"refresh\" or \"samples\"");
    }
    if (doc.contains("effects")) {
        if (!doc["effects"].is_object() && !doc["effects"].is_null())
            return top.fail("effects must be an object");
        trace.effects = doc["effects"];
    }
    if (doc.contains("script")) {
        if (doc.contains("samples")) return top.fail("a trace has samples or a script, not both");
        const json& script = doc["script"];
        if (!script.is_array() || script.empty())
            return top.fail("script must be a non-empty array of lines");
        std::vector<std::string> lines;
        for (const json& line : script) {
            if (!line.is_string()) return top.fail("script must be a non-empty array of lines");
            lines.push_back(line.get<std::string>());
        }
        double rate = 90.0;
        if (doc.contains("rate_hz")) {
            auto r = number(top, doc["rate_hz"], "rate_hz");
            if (!r) return r.error();
            rate = *r;
        } else if (!trace.profile.empty()) {
            auto p = profileByName(trace.profile);
            if (!p) return top.fail(p.error().what);
            rate = p->refreshHz;
        }
        // rate and profile lines inside the script win over the header, as in a .pcvrscript.
        auto expanded = expandScript(lines, file, rate);
        if (!expanded) return expanded.error();
        expanded->effects = trace.effects;
        expanded->timing = trace.timing;
        if (expanded->profile.empty()) expanded->profile = trace.profile;
        return expanded;
    }
    if (!doc.contains("samples") || !doc["samples"].is_array() || doc["samples"].empty())
        return top.fail("samples must be a non-empty array");
    const json& samples = doc["samples"];
    trace.samples.reserve(samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) {
        Ctx c{file, "sample " + std::to_string(i)};
        const json& s = samples[i];
        if (!s.is_object()) return c.fail("a sample must be an object");
        if (!s.contains("t_ns") || !s["t_ns"].is_number_integer())
            return c.fail("missing integer t_ns");
        TraceSample out;
        out.tNs = s["t_ns"].get<TimeNs>();
        if (!trace.samples.empty() && out.tNs <= trace.samples.back().tNs)
            return c.fail("t_ns " + std::to_string(out.tNs) +
                          " is not after the previous sample's " +
                          std::to_string(trace.samples.back().tNs));
        if (!s.contains("head")) return c.fail("missing head");
        auto head = pose(c, s["head"]);
        if (!head) return head.error();
        out.head = *head;
        const char* hands[2] = {"left", "right"};
        for (int h = 0; h < 2; ++h) {
            if (!s.contains(hands[h])) continue;
            PCVR_TRY(controller(c, s[hands[h]], out.controllers[h], out.buttons[h]));
        }
        if (s.contains("desktop")) PCVR_TRY(desktop(c, s["desktop"], out.desktop));
        trace.samples.push_back(std::move(out));
    }
    return trace;
}

Result<Trace> loadTrace(const std::filesystem::path& file) {
    if (file.extension() == ".pcvrscript") return loadScript(file);
    std::ifstream in(file);
    if (!in) return badInput(file.string(), "", "cannot open trace");
    json doc = json::parse(in, nullptr, false);
    if (doc.is_discarded()) return badInput(file.string(), "", "not valid JSON");
    return parseTrace(doc, file.string());
}

json sampleToJson(const TraceSample& s) {
    json j = {{"t_ns", s.tNs}, {"head", poseJson(s.head)}};
    const char* hands[2] = {"left", "right"};
    for (int h = 0; h < 2; ++h) {
        const TrackedPose& p = s.controllers[h];
        const ControllerState& b = s.buttons[h];
        if (!p.valid && b == ControllerState{}) continue;
        json c = poseJson(p);
        c["trigger"] = b.trigger;
        c["axis"] = {b.axis.x, b.axis.y};
        c["grip"] = b.grip;
        c["axis_touched"] = b.axisTouched;
        c["axis_clicked"] = b.axisClicked;
        c["menu"] = b.menu;
        c["a"] = b.a;
        c["b"] = b.b;
        j[hands[h]] = c;
    }
    if (!(s.desktop == DesktopInput{})) {
        const DesktopInput& d = s.desktop;
        j["desktop"] = {{"keys", d.keysDown},
                        {"buttons", d.buttonsDown},
                        {"left_stick", {d.leftStick.x, d.leftStick.y}},
                        {"right_stick", {d.rightStick.x, d.rightStick.y}},
                        {"left_trigger", d.leftTrigger},
                        {"right_trigger", d.rightTrigger}};
    }
    return j;
}

json traceHeaderJson(const Trace& trace) {
    json doc = {{"format", "pcvr-trace"}, {"version", Trace::kVersion}};
    if (!trace.profile.empty()) doc["profile"] = trace.profile;
    if (!trace.effects.is_null()) doc["effects"] = trace.effects;
    if (trace.timing == TraceTiming::Samples) doc["timing"] = "samples";
    return doc;
}

json traceToJson(const Trace& trace) {
    json samples = json::array();
    for (const TraceSample& s : trace.samples) samples.push_back(sampleToJson(s));
    json doc = traceHeaderJson(trace);
    doc["samples"] = std::move(samples);
    return doc;
}

Status saveTrace(const std::filesystem::path& file, const Trace& trace) {
    auto out = AtomicFile::create(file);
    if (!out) return out.error();
    out->stream() << traceToJson(trace).dump(1) << "\n";
    return out->commit();
}

TraceSample sampleAt(const Trace& trace, TimeNs t) {
    const auto& s = trace.samples;
    if (t <= s.front().tNs) return s.front();
    if (t >= s.back().tNs) return s.back();
    const auto next = std::upper_bound(s.begin(), s.end(), t,
                                       [](TimeNs v, const TraceSample& x) { return v < x.tNs; });
    const TraceSample& b = *next;
    const TraceSample& a = *(next - 1);
    // At a sample's own time, that sample exactly: slerp at 0 need not return its input bit for
    // bit, and a recording replayed at its own times must give back what was recorded.
    if (a.tNs == t) return a;
    TraceSample out = a;
    out.tNs = t;
    const double f = static_cast<double>(t - a.tNs) / static_cast<double>(b.tNs - a.tNs);
    const auto blend = [f](TrackedPose& dst, const TrackedPose& pa, const TrackedPose& pb) {
        if (!pa.valid || !pb.valid) return;
        dst.pose.position = glm::mix(pa.pose.position, pb.pose.position, f);
        dst.pose.orientation =
            glm::normalize(glm::slerp(pa.pose.orientation, pb.pose.orientation, f));
    };
    blend(out.head, a.head, b.head);
    for (int h = 0; h < 2; ++h) blend(out.controllers[h], a.controllers[h], b.controllers[h]);
    return out;
}

}  // namespace pcvr::hmd
