#include "hmd/Effects.h"

#include <cmath>
#include <initializer_list>

namespace pcvr::hmd {
namespace {

using nlohmann::json;

/** Parsing context: the file and the dotted key path, so that every error names both. */
struct Ctx {
    const std::string& file;
    std::string where;
    Ctx at(const std::string& key) const { return Ctx{file, where + "." + key}; }
    Error fail(const std::string& what) const { return badInput(file, where, what); }
};

Status onlyKeys(const Ctx& c, const json& obj, std::initializer_list<const char*> keys) {
    if (!obj.is_object()) return c.fail("must be an object");
    for (const auto& [key, value] : obj.items()) {
        bool known = false;
        for (const char* k : keys) known = known || key == k;
        if (!known) return c.fail("unknown key '" + key + "'");
    }
    return Ok{};
}

/** obj[key] as a finite number within [lo, hi], or fallback when absent. */
Result<double> number(const Ctx& c, const json& obj, const char* key, double fallback, double lo,
                      double hi) {
    if (!obj.contains(key)) return fallback;
    const json& j = obj[key];
    const Ctx k = c.at(key);
    if (!j.is_number() || !std::isfinite(j.get<double>())) return k.fail("must be a number");
    const double v = j.get<double>();
    if (v < lo || v > hi)
        return k.fail("must be within " + std::to_string(lo) + ".." + std::to_string(hi));
    return v;
}

/** Seeds are unsigned 64-bit integers; effects without their own seed derive one from the
 *  top-level seed and a per-effect salt, so that two effects never draw the same numbers. */
Result<std::uint64_t> seed(const Ctx& c, const json& obj, std::uint64_t fallback) {
    if (!obj.contains("seed")) return fallback;
    const json& j = obj["seed"];
    if (!j.is_number_unsigned() && !(j.is_number_integer() && j.get<std::int64_t>() >= 0))
        return c.at("seed").fail("must be a non-negative integer");
    return j.get<std::uint64_t>();
}

Result<unsigned> devices(const Ctx& c, const json& obj) {
    const Ctx k = c.at("device");
    if (!obj.contains("device") || !obj["device"].is_string())
        return k.fail("must be one of head, left, right, controllers, all");
    const std::string d = obj["device"].get<std::string>();
    if (d == "head") return unsigned{kHeadDevice};
    if (d == "left") return unsigned{kLeftDevice};
    if (d == "right") return unsigned{kRightDevice};
    if (d == "controllers") return unsigned{kLeftDevice | kRightDevice};
    if (d == "all") return unsigned{kHeadDevice | kLeftDevice | kRightDevice};
    return k.fail("unknown device '" + d + "' (head, left, right, controllers, all)");
}

Result<std::vector<std::int64_t>> frameList(const Ctx& c, const json& obj, const char* key) {
    std::vector<std::int64_t> out;
    if (!obj.contains(key)) return out;
    const Ctx k = c.at(key);
    if (!obj[key].is_array()) return k.fail("must be an array of frame indices");
    for (const json& f : obj[key]) {
        if (!f.is_number_integer() || f.get<std::int64_t>() < 0)
            return k.fail("must be an array of non-negative frame indices");
        out.push_back(f.get<std::int64_t>());
    }
    return out;
}

Result<NoiseParams> noise(const Ctx& c, const json& obj) {
    PCVR_TRY(onlyKeys(c, obj,
                      {"position_std_m", "orientation_std_deg", "tremor_std_m", "tremor_std_deg",
                       "tremor_time_s"}));
    NoiseParams p;
    auto get = [&](const char* key, double& dst, double fallback, double lo, double hi) -> Status {
        auto v = number(c, obj, key, fallback, lo, hi);
        if (!v) return v.error();
        dst = *v;
        return Ok{};
    };
    PCVR_TRY(get("position_std_m", p.positionStdM, 0.0, 0.0, 1.0));
    PCVR_TRY(get("orientation_std_deg", p.orientationStdDeg, 0.0, 0.0, 45.0));
    PCVR_TRY(get("tremor_std_m", p.tremorStdM, 0.0, 0.0, 1.0));
    PCVR_TRY(get("tremor_std_deg", p.tremorStdDeg, 0.0, 0.0, 45.0));
    PCVR_TRY(get("tremor_time_s", p.tremorTimeS, 0.5, 1e-3, 1e3));
    return p;
}

/** A key that is present and not null: null switches an effect off (so that a scene can remove
 *  one that its trace asks for). */
bool has(const json& obj, const char* key) {
    return obj.contains(key) && !obj[key].is_null();
}

TimeNs secondsToNs(double s) {
    return static_cast<TimeNs>(std::llround(s * 1e9));
}

constexpr std::uint64_t kJitterSalt = 0x6a09e667f3bcc909ull;
constexpr std::uint64_t kLossSalt = 0xbb67ae8584caa73bull;
constexpr std::uint64_t kTimingSalt = 0x3c6ef372fe94f82bull;

}  // namespace

Result<EffectsConfig> parseEffects(const json& doc, const std::string& file) {
    EffectsConfig out;
    if (doc.is_null()) return out;
    const Ctx top{file, "effects"};
    PCVR_TRY(onlyKeys(
        top, doc, {"seed", "jitter", "tracking_loss", "latency", "frame_timing", "hidden_area"}));
    auto base = seed(top, doc, 1);
    if (!base) return base.error();

    if (has(doc, "jitter")) {
        const Ctx c = top.at("jitter");
        const json& j = doc["jitter"];
        PCVR_TRY(onlyKeys(c, j, {"seed", "head", "controllers"}));
        JitterEffect e;
        auto s = seed(c, j, *base ^ kJitterSalt);
        if (!s) return s.error();
        e.seed = *s;
        for (auto [key, dst] : {std::pair{"head", &e.head}, {"controllers", &e.controllers}}) {
            if (!j.contains(key)) continue;
            auto n = noise(c.at(key), j[key]);
            if (!n) return n.error();
            *dst = *n;
        }
        out.jitter = e;
    }

    if (has(doc, "tracking_loss")) {
        const Ctx c = top.at("tracking_loss");
        const json& j = doc["tracking_loss"];
        PCVR_TRY(onlyKeys(c, j, {"seed", "intervals", "random"}));
        TrackingLossEffect e;
        auto s = seed(c, j, *base ^ kLossSalt);
        if (!s) return s.error();
        e.seed = *s;
        if (j.contains("intervals")) {
            if (!j["intervals"].is_array()) return c.at("intervals").fail("must be an array");
            for (std::size_t i = 0; i < j["intervals"].size(); ++i) {
                const Ctx ci = c.at("intervals[" + std::to_string(i) + "]");
                const json& iv = j["intervals"][i];
                PCVR_TRY(onlyKeys(ci, iv, {"device", "from_s", "to_s"}));
                auto d = devices(ci, iv);
                if (!d) return d.error();
                if (!iv.contains("from_s") || !iv.contains("to_s"))
                    return ci.fail("needs from_s and to_s");
                auto from = number(ci, iv, "from_s", 0.0, 0.0, 1e7);
                if (!from) return from.error();
                auto to = number(ci, iv, "to_s", 0.0, 0.0, 1e7);
                if (!to) return to.error();
                if (*to <= *from) return ci.fail("to_s must be after from_s");
                e.intervals.push_back(LossInterval{*d, secondsToNs(*from), secondsToNs(*to)});
            }
        }
        if (j.contains("random")) {
            const Ctx cr = c.at("random");
            const json& r = j["random"];
            PCVR_TRY(onlyKeys(cr, r, {"device", "rate_per_s", "duration_s"}));
            auto d = devices(cr, r);
            if (!d) return d.error();
            auto rate = number(cr, r, "rate_per_s", 0.0, 0.0, 1e3);
            if (!rate) return rate.error();
            auto dur = number(cr, r, "duration_s", 0.2, 1e-3, 1e3);
            if (!dur) return dur.error();
            e.random = RandomLoss{*d, *rate, *dur};
        }
        out.trackingLoss = e;
    }

    if (has(doc, "latency")) {
        const Ctx c = top.at("latency");
        const json& j = doc["latency"];
        PCVR_TRY(onlyKeys(c, j, {"ms", "prediction", "velocity_window_ms"}));
        if (!j.contains("ms")) return c.fail("needs ms");
        LatencyEffect e;
        auto ms = number(c, j, "ms", 0.0, 0.0, 1000.0);
        if (!ms) return ms.error();
        e.latencyNs = secondsToNs(*ms / 1e3);
        if (j.contains("prediction")) {
            const std::string p =
                j["prediction"].is_string() ? j["prediction"].get<std::string>() : std::string();
            if (p == "none")
                e.prediction = Prediction::None;
            else if (p == "constant_velocity")
                e.prediction = Prediction::ConstantVelocity;
            else
                return c.at("prediction").fail("must be \"none\" or \"constant_velocity\"");
        }
        auto w = number(c, j, "velocity_window_ms", 0.0, 0.0, 1000.0);
        if (!w) return w.error();
        e.velocityWindowNs = secondsToNs(*w / 1e3);
        out.latency = e;
    }

    if (has(doc, "frame_timing")) {
        const Ctx c = top.at("frame_timing");
        const json& j = doc["frame_timing"];
        PCVR_TRY(onlyKeys(c, j,
                          {"seed", "late_probability", "drop_probability", "max_late_periods",
                           "late_at", "drop_at"}));
        FrameTimingEffect e;
        auto s = seed(c, j, *base ^ kTimingSalt);
        if (!s) return s.error();
        e.seed = *s;
        auto late = number(c, j, "late_probability", 0.0, 0.0, 1.0);
        if (!late) return late.error();
        auto drop = number(c, j, "drop_probability", 0.0, 0.0, 1.0);
        if (!drop) return drop.error();
        if (*late + *drop > 1.0) return c.fail("late_probability + drop_probability exceeds 1");
        auto maxLate = number(c, j, "max_late_periods", 1.0, 1.0, 100.0);
        if (!maxLate) return maxLate.error();
        if (*maxLate != std::floor(*maxLate))
            return c.at("max_late_periods").fail("must be an integer");
        e.lateProbability = *late;
        e.dropProbability = *drop;
        e.maxLatePeriods = static_cast<int>(*maxLate);
        auto lateAt = frameList(c, j, "late_at");
        if (!lateAt) return lateAt.error();
        auto dropAt = frameList(c, j, "drop_at");
        if (!dropAt) return dropAt.error();
        e.lateAt = std::move(*lateAt);
        e.dropAt = std::move(*dropAt);
        out.frameTiming = e;
    }

    if (has(doc, "hidden_area")) {
        const Ctx c = top.at("hidden_area");
        const json& j = doc["hidden_area"];
        HiddenAreaEffect e;
        if (!j.is_boolean()) {
            PCVR_TRY(onlyKeys(c, j, {"radius", "segments"}));
            if (j.contains("radius")) {
                const json& r = j["radius"];
                const Ctx cr = c.at("radius");
                if (!r.is_array() || r.size() != 2 || !r[0].is_number() || !r[1].is_number())
                    return cr.fail("must be [x, y], fractions of the viewport");
                const glm::dvec2 v{r[0].get<double>(), r[1].get<double>()};
                if (!(v.x >= 0.05 && v.x <= 2.0 && v.y >= 0.05 && v.y <= 2.0))
                    return cr.fail("each radius must be within 0.05..2");
                e.radius = v;
            }
            auto seg = number(c, j, "segments", 64.0, 8.0, 4096.0);
            if (!seg) return seg.error();
            e.segments = static_cast<int>(*seg);
            out.hiddenArea = e;
        } else if (j.get<bool>()) {
            out.hiddenArea = e;
        }
    }
    return out;
}

Result<EffectsConfig> resolveEffects(const json& traceEffects, const std::string& traceFile,
                                     const json& sceneEffects, const std::string& sceneFile) {
    auto fromTrace = parseEffects(traceEffects, traceFile);
    if (!fromTrace) return fromTrace.error();
    auto fromScene = parseEffects(sceneEffects, sceneFile);
    if (!fromScene) return fromScene.error();
    if (sceneEffects.is_null()) return fromTrace;
    if (traceEffects.is_null()) return fromScene;
    json merged = traceEffects;
    merged.merge_patch(sceneEffects);
    return parseEffects(merged, sceneFile);
}

}  // namespace pcvr::hmd
