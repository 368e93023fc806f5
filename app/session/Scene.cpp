#include "app/session/Scene.h"

#include "app/session/Generated.h"
#include "cloud/source/Http.h"
#include "cloud/source/Sources.h"
#include "render/Layers.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <type_traits>

namespace pcvr::session {
namespace {

using nlohmann::json;

Result<double> finiteNumber(const json& j, const std::string& file, const std::string& key) {
    if (!j.is_number() || !std::isfinite(j.get<double>()))
        return badInput(file, key, "must be a finite number");
    return j.get<double>();
}

template <int N>
Result<glm::vec<N, double>> numbers(const json& j, const std::string& file,
                                    const std::string& key) {
    if (!j.is_array() || j.size() != N)
        return badInput(file, key, "must be an array of " + std::to_string(N) + " numbers");
    glm::vec<N, double> v(0.0);
    for (int i = 0; i < N; ++i) {
        auto x = finiteNumber(j[i], file, key);
        if (!x) return x.error();
        v[i] = *x;
    }
    return v;
}

/** BadInput `file: prefix.key: unknown key (known: ...)` for the first key of obj not in known:
 *  a misspelt key must not silently change nothing. */
Status knownKeys(const json& obj, const std::string& file, const std::string& prefix,
                 std::initializer_list<const char*> known) {
    for (auto it = obj.begin(); it != obj.end(); ++it) {
        bool found = false;
        for (const char* k : known) found = found || it.key() == k;
        if (found) continue;
        std::string list;
        for (const char* k : known) list += (list.empty() ? "" : ", ") + std::string(k);
        return badInput(file, prefix.empty() ? it.key() : prefix + "." + it.key(),
                        "unknown key (known: " + list + ")");
    }
    return Ok{};
}

/** A JSON integer within lo..hi. */
Result<std::uint64_t> count(const json& j, const std::string& file, const std::string& key,
                            std::uint64_t lo, std::uint64_t hi) {
    if (!j.is_number_integer() || j.get<std::int64_t>() < static_cast<std::int64_t>(lo) ||
        j.get<std::uint64_t>() > hi)
        return badInput(
            file, key,
            "must be an integer from " + std::to_string(lo) + " to " + std::to_string(hi));
    return j.get<std::uint64_t>();
}

/** A finite number within lo..hi. */
Result<double> within(const json& j, const std::string& file, const std::string& key, double lo,
                      double hi) {
    auto x = finiteNumber(j, file, key);
    if (!x) return x.error();
    if (*x < lo || *x > hi) {
        std::ostringstream what;
        what << "must be within " << lo << ".." << hi;
        return badInput(file, key, what.str());
    }
    return *x;
}

/** j[name] into out when j has it: a number within lo..hi (for an integral out, an integer);
 *  errors name key.name. */
template <typename T>
Status optionalNumber(const json& j, const std::string& file, const std::string& key,
                      const char* name, double lo, double hi, T& out) {
    if (!j.contains(name)) return Ok{};
    if constexpr (std::is_integral_v<T>) {
        auto n = count(j[name], file, key + "." + name, static_cast<std::uint64_t>(lo),
                       static_cast<std::uint64_t>(hi));
        if (!n) return n.error();
        out = static_cast<T>(*n);
    } else {
        auto v = within(j[name], file, key + "." + name, lo, hi);
        if (!v) return v.error();
        out = static_cast<T>(*v);
    }
    return Ok{};
}

/** One of the names parse() knows for E, listed in the error. */
template <typename E>
Status named(const json& j, const std::string& file, const std::string& key,
             std::initializer_list<E> all, E& out) {
    std::string list;
    for (E e : all) list += (list.empty() ? "" : ", ") + std::string(render::nameOf(e));
    if (!j.is_string() || !render::parse(j.get<std::string>(), out))
        return badInput(file, key, "must be one of " + list);
    return Ok{};
}

Result<cloud::ScanOptions> parseGenerate(const json& g, const std::string& file,
                                         const std::string& key) {
    if (!g.is_object()) return badInput(file, key, "must be an object");
    PCVR_TRY(
        knownKeys(g, file, key, {"kind", "points", "seed", "origin", "intensity_bits", "rgb"}));
    cloud::ScanOptions scan;
    if (!g.contains("kind") || !g["kind"].is_string())
        return badInput(file, key + ".kind", "must be aerial, mobile or indoor");
    auto kind = cloud::parseScanKind(g["kind"].get<std::string>());
    if (!kind) return badInput(file, key + ".kind", "must be aerial, mobile or indoor");
    scan.kind = *kind;
    if (!g.contains("points")) return badInput(file, key + ".points", "is required");
    auto points = count(g["points"], file, key + ".points", 1, Scene::kMaxBudgetPoints);
    if (!points) return points.error();
    scan.points = *points;
    if (g.contains("seed")) {
        auto seed = count(g["seed"], file, key + ".seed", 0, ~std::uint64_t{0} >> 1);
        if (!seed) return seed.error();
        scan.seed = *seed;
    }
    if (g.contains("origin")) {
        auto o = numbers<3>(g["origin"], file, key + ".origin");
        if (!o) return o.error();
        scan.origin = *o;
    }
    if (g.contains("intensity_bits")) {
        auto bits = count(g["intensity_bits"], file, key + ".intensity_bits", 1, 16);
        if (!bits) return bits.error();
        scan.intensityBits = static_cast<int>(*bits);
    }
    if (g.contains("rgb")) {
        if (!g["rgb"].is_boolean()) return badInput(file, key + ".rgb", "must be true or false");
        scan.rgb = g["rgb"].get<bool>();
    }
    return scan;
}

Status parsePointSize(const json& j, const std::string& file, render::PointSize& size,
                      const std::string& key = "render.point_size") {
    if (!j.is_object()) return badInput(file, key, "must be an object with a \"mode\"");
    PCVR_TRY(knownKeys(j, file, key, {"mode", "px", "size_m", "scale", "min_px", "max_px"}));
    if (!j.contains("mode")) return badInput(file, key + ".mode", "is required");
    using render::SizeMode;
    PCVR_TRY(named(j["mode"], file, key + ".mode",
                   {SizeMode::Fixed, SizeMode::Attenuated, SizeMode::Adaptive}, size.mode));
    PCVR_TRY(optionalNumber(j, file, key, "px", 1.0, 64.0, size.px));
    PCVR_TRY(optionalNumber(j, file, key, "size_m", 1e-6, 1e6, size.sizeM));
    PCVR_TRY(optionalNumber(j, file, key, "scale", 0.01, 100.0, size.scale));
    PCVR_TRY(optionalNumber(j, file, key, "min_px", 1.0, 64.0, size.minPx));
    PCVR_TRY(optionalNumber(j, file, key, "max_px", 1.0, 256.0, size.maxPx));
    if (size.minPx > render::maxPxOf(size))
        return badInput(file, key, "min_px must not exceed max_px");
    return Ok{};
}

/** One entry of render.effects: a name ("edl") or an object with "name" and the effect's
 *  parameters; the ranges are render::validate()'s. */
Result<render::EffectSettings> parseEffect(const json& j, const std::string& file,
                                           const std::string& key) {
    using render::EffectKind;
    render::EffectSettings e;
    const json name = j.is_object() && j.contains("name") ? j["name"] : j;
    PCVR_TRY(named(
        name, file, key + ".name",
        {EffectKind::Fill, EffectKind::Edl, EffectKind::Ssao, EffectKind::Blur, EffectKind::Edges},
        e.kind));
    if (!j.is_object()) return e;
    switch (e.kind) {
        case EffectKind::Fill:
            PCVR_TRY(
                knownKeys(j, file, key, {"name", "radius_px", "depth_threshold", "min_neighbors"}));
            PCVR_TRY(optionalNumber(j, file, key, "radius_px", 1, 8, e.fill.radiusPx));
            PCVR_TRY(optionalNumber(j, file, key, "depth_threshold", 1e-6, 0.999,
                                    e.fill.depthThreshold));
            PCVR_TRY(optionalNumber(j, file, key, "min_neighbors", 1, 16, e.fill.minNeighbors));
            break;
        case EffectKind::Edl:
            PCVR_TRY(knownKeys(j, file, key, {"name", "strength", "radius_px", "neighbors"}));
            PCVR_TRY(optionalNumber(j, file, key, "strength", 0.0, 100.0, e.edl.strength));
            PCVR_TRY(optionalNumber(j, file, key, "radius_px", 0.1, 16.0, e.edl.radiusPx));
            PCVR_TRY(optionalNumber(j, file, key, "neighbors", 4, 8, e.edl.neighbors));
            break;
        case EffectKind::Ssao:
            PCVR_TRY(
                knownKeys(j, file, key, {"name", "samples", "radius_m", "strength", "blur_px"}));
            PCVR_TRY(optionalNumber(j, file, key, "samples", 1, 64, e.ssao.samples));
            PCVR_TRY(optionalNumber(j, file, key, "radius_m", 1e-6, 1e6, e.ssao.radiusM));
            PCVR_TRY(optionalNumber(j, file, key, "strength", 0.0, 1.0, e.ssao.strength));
            PCVR_TRY(optionalNumber(j, file, key, "blur_px", 0, 8, e.ssao.blurPx));
            break;
        case EffectKind::Blur:
            PCVR_TRY(knownKeys(j, file, key, {"name", "radius_px", "depth_sigma"}));
            PCVR_TRY(optionalNumber(j, file, key, "radius_px", 1, 8, e.blur.radiusPx));
            PCVR_TRY(optionalNumber(j, file, key, "depth_sigma", 1e-6, 1e3, e.blur.depthSigma));
            break;
        case EffectKind::Edges:
            PCVR_TRY(
                knownKeys(j, file, key, {"name", "threshold", "strength", "width_px", "color"}));
            PCVR_TRY(optionalNumber(j, file, key, "threshold", 1e-6, 1e3, e.edges.threshold));
            PCVR_TRY(optionalNumber(j, file, key, "strength", 0.0, 1.0, e.edges.strength));
            PCVR_TRY(optionalNumber(j, file, key, "width_px", 1, 4, e.edges.widthPx));
            if (j.contains("color")) {
                auto c = numbers<3>(j["color"], file, key + ".color");
                if (!c) return c.error();
                e.edges.color = glm::vec3(glm::clamp(*c, 0.0, 1.0));
            }
            break;
    }
    if (const std::string wrong = render::validate(e); !wrong.empty())
        return badInput(file, key, wrong);
    return e;
}

Status parseEffects(const json& j, const std::string& file, render::RenderSettings& settings,
                    const std::string& key = "render.effects") {
    if (!j.is_array()) return badInput(file, key, "must be an array");
    settings.effects.clear();
    for (std::size_t i = 0; i < j.size(); ++i) {
        auto e = parseEffect(j[i], file, key + "[" + std::to_string(i) + "]");
        if (!e) return e.error();
        settings.effects.push_back(*e);
    }
    if (const std::string wrong = render::validate(settings.effects); !wrong.empty())
        return badInput(file, key, wrong);
    return Ok{};
}

Status parseRender(const json& r, const std::string& file, Scene& scene) {
    if (!r.is_object()) return badInput(file, "render", "must be an object");
    PCVR_TRY(knownKeys(r, file, "render",
                       {"point_size_px", "point_size", "primitive", "color", "constant_color",
                        "msaa", "hidden_area", "node_order", "stereo", "background", "method",
                        "compute_quality", "effects", "accuracy", "intensity_range",
                        "intensity_gamma", "elevation_range", "quality"}));
    render::RenderSettings& settings = scene.render;
    if (r.contains("effects")) PCVR_TRY(parseEffects(r["effects"], file, settings));
    if (r.contains("quality")) {
        const json& q = r["quality"];
        if (q == "fixed")
            scene.quality = QualityMode::Fixed;
        else if (q == "dynamic")
            scene.quality = QualityMode::Dynamic;
        else
            return badInput(file, "render.quality", "must be \"fixed\" or \"dynamic\"");
    }
    if (r.contains("accuracy")) {
        if (!r["accuracy"].is_boolean())
            return badInput(file, "render.accuracy", "must be true or false");
        scene.accuracy = r["accuracy"].get<bool>();
    }
    if (r.contains("point_size_px") && r.contains("point_size"))
        return badInput(file, "render.point_size_px",
                        "give either point_size_px (shorthand for a fixed size) or point_size");
    if (r.contains("point_size_px")) {
        auto s = within(r["point_size_px"], file, "render.point_size_px", 1.0, 64.0);
        if (!s) return s.error();
        settings.pointSize.mode = render::SizeMode::Fixed;
        settings.pointSize.px = static_cast<float>(*s);
    }
    if (r.contains("point_size"))
        PCVR_TRY(parsePointSize(r["point_size"], file, settings.pointSize));
    using render::Primitive;
    if (r.contains("primitive"))
        PCVR_TRY(named(r["primitive"], file, "render.primitive",
                       {Primitive::Square, Primitive::Round, Primitive::Paraboloid},
                       settings.primitive));
    using render::ColorMode;
    if (r.contains("color"))
        PCVR_TRY(
            named(r["color"], file, "render.color",
                  {ColorMode::Auto, ColorMode::Rgb, ColorMode::Intensity, ColorMode::Classification,
                   ColorMode::Elevation, ColorMode::Return, ColorMode::Constant},
                  settings.color.mode));
    if (r.contains("constant_color")) {
        auto c = numbers<3>(r["constant_color"], file, "render.constant_color");
        if (!c) return c.error();
        settings.color.constant = glm::vec3(glm::clamp(*c, 0.0, 1.0));
    }
    // A range of values fixed by hand: [lo, hi], lo below hi.
    const auto range = [&](const char* name, double lo, double hi,
                           std::optional<std::array<double, 2>>& out) -> Status {
        if (!r.contains(name)) return Ok{};
        const std::string key = std::string("render.") + name;
        auto v = numbers<2>(r[name], file, key);
        if (!v) return v.error();
        if (!((*v)[0] >= lo && (*v)[0] < (*v)[1] && (*v)[1] <= hi))
            return badInput(file, key,
                            "must be [lo, hi] with lo < hi" +
                                (std::isfinite(lo) ? " within " + std::to_string(int(lo)) + ".." +
                                                         std::to_string(int(hi))
                                                   : std::string()));
        out = std::array<double, 2>{(*v)[0], (*v)[1]};
        return Ok{};
    };
    constexpr double kInf = std::numeric_limits<double>::infinity();
    PCVR_TRY(range("intensity_range", 0.0, 65535.0, settings.color.intensityRange));
    PCVR_TRY(range("elevation_range", -kInf, kInf, settings.color.elevationRange));
    if (r.contains("intensity_gamma")) {
        auto g = within(r["intensity_gamma"], file, "render.intensity_gamma", 0.05, 20.0);
        if (!g) return g.error();
        settings.color.intensityGamma = *g;
    }
    if (r.contains("msaa")) {
        const json& m = r["msaa"];
        const int v = m.is_number_integer() ? m.get<int>() : -1;
        if (v != 0 && v != 2 && v != 4 && v != 8)
            return badInput(file, "render.msaa", "must be 0 (off), 2, 4 or 8");
        settings.msaa = v;
    }
    if (r.contains("hidden_area")) {
        if (!r["hidden_area"].is_boolean())
            return badInput(file, "render.hidden_area", "must be true or false");
        settings.hiddenArea = r["hidden_area"].get<bool>();
    }
    using render::NodeOrder;
    if (r.contains("node_order"))
        PCVR_TRY(named(r["node_order"], file, "render.node_order",
                       {NodeOrder::FrontToBack, NodeOrder::Unordered}, scene.nodeOrder));
    using render::StereoMode;
    if (r.contains("stereo"))
        PCVR_TRY(named(r["stereo"], file, "render.stereo",
                       {StereoMode::TwoPass, StereoMode::SinglePass}, settings.stereo));
    using render::RenderMethod;
    if (r.contains("method"))
        PCVR_TRY(named(r["method"], file, "render.method",
                       {RenderMethod::Points, RenderMethod::Compute, RenderMethod::Auto},
                       settings.method));
    using render::ComputeQuality;
    if (r.contains("compute_quality"))
        PCVR_TRY(named(r["compute_quality"], file, "render.compute_quality",
                       {ComputeQuality::Basic, ComputeQuality::High}, settings.computeQuality));
    if (settings.method == RenderMethod::Compute && settings.msaa != 0)
        return badInput(file, "render.msaa",
                        "the compute method draws without MSAA (compute_quality high blends "
                        "instead); use msaa 0 or method points");
    if (r.contains("background")) {
        auto b = numbers<3>(r["background"], file, "render.background");
        if (!b) return b.error();
        settings.background = glm::vec3(glm::clamp(*b, 0.0, 1.0));
    }
    return Ok{};
}

/** [lo, hi] with lo <= hi, finite. */
Status closedRange(const json& j, const std::string& file, const std::string& key,
                   std::optional<std::array<double, 2>>& out) {
    auto v = numbers<2>(j, file, key);
    if (!v) return v.error();
    if (!((*v)[0] <= (*v)[1])) return badInput(file, key, "must be [lo, hi] with lo <= hi");
    out = std::array<double, 2>{(*v)[0], (*v)[1]};
    return Ok{};
}

Status parseSelect(const json& j, const std::string& file, const std::string& key,
                   std::size_t clouds, render::LayerSelect& out) {
    if (!j.is_object()) return badInput(file, key, "must be an object ({} selects every point)");
    PCVR_TRY(
        knownKeys(j, file, key,
                  {"classes", "return", "intensity", "elevation", "gps_time", "cloud", "changed"}));
    if (j.contains("classes")) {
        const json& c = j["classes"];
        if (!c.is_array() || c.empty())
            return badInput(file, key + ".classes", "must be a non-empty array of classes 0..255");
        for (const json& v : c) {
            if (!v.is_number_integer() || v.get<int>() < 0 || v.get<int>() > 255)
                return badInput(file, key + ".classes",
                                "must be a non-empty array of classes 0..255");
            out.classes.push_back(static_cast<std::uint8_t>(v.get<int>()));
        }
    }
    if (j.contains("return")) {
        const json& r = j["return"];
        if (r.is_number_integer()) {
            out.returns = render::ReturnRule::Number;
            out.returnNumber = r.get<int>();
            if (out.returnNumber < 1 || out.returnNumber > 15)
                return badInput(file, key + ".return", "a return number is 1..15");
        } else if (!r.is_string() || !render::parse(r.get<std::string>(), out.returns) ||
                   out.returns == render::ReturnRule::Number) {
            return badInput(file, key + ".return",
                            "must be first, last, single, intermediate or a number 1..15");
        }
    }
    if (j.contains("intensity"))
        PCVR_TRY(closedRange(j["intensity"], file, key + ".intensity", out.intensity));
    if (j.contains("elevation"))
        PCVR_TRY(closedRange(j["elevation"], file, key + ".elevation", out.elevation));
    if (j.contains("gps_time"))
        PCVR_TRY(closedRange(j["gps_time"], file, key + ".gps_time", out.gpsTime));
    if (j.contains("cloud")) {
        auto c = count(j["cloud"], file, key + ".cloud", 0, clouds - 1);
        if (!c) return c.error();
        out.cloud = static_cast<int>(*c);
    }
    if (j.contains("changed")) {
        if (!j["changed"].is_boolean())
            return badInput(file, key + ".changed", "must be true or false");
        out.changed = j["changed"].get<bool>();
    }
    return Ok{};
}

Status parseStyle(const json& j, const std::string& file, const std::string& key,
                  const render::RenderSettings& scene, render::LayerSettings& out) {
    if (!j.is_object()) return badInput(file, key, "must be an object");
    PCVR_TRY(knownKeys(j, file, key,
                       {"color", "constant_color", "point_size", "point_size_px", "primitive"}));
    using render::ColorMode;
    if (j.contains("color") || j.contains("constant_color")) {
        render::ColorSettings color = scene.color;
        color.mode = j.contains("color") ? ColorMode::Auto : ColorMode::Constant;
        if (j.contains("color"))
            PCVR_TRY(named(
                j["color"], file, key + ".color",
                {ColorMode::Auto, ColorMode::Rgb, ColorMode::Intensity, ColorMode::Classification,
                 ColorMode::Elevation, ColorMode::Return, ColorMode::Constant},
                color.mode));
        if (j.contains("constant_color")) {
            auto c = numbers<3>(j["constant_color"], file, key + ".constant_color");
            if (!c) return c.error();
            color.constant = glm::vec3(glm::clamp(*c, 0.0, 1.0));
        }
        out.color = color;
    }
    if (j.contains("point_size_px") && j.contains("point_size"))
        return badInput(file, key + ".point_size_px", "give either point_size_px or point_size");
    if (j.contains("point_size_px")) {
        auto px = within(j["point_size_px"], file, key + ".point_size_px", 1.0, 64.0);
        if (!px) return px.error();
        render::PointSize size = scene.pointSize;
        size.mode = render::SizeMode::Fixed;
        size.px = static_cast<float>(*px);
        out.pointSize = size;
    }
    if (j.contains("point_size")) {
        render::PointSize size = scene.pointSize;
        PCVR_TRY(parsePointSize(j["point_size"], file, size, key + ".point_size"));
        out.pointSize = size;
    }
    using render::Primitive;
    if (j.contains("primitive")) {
        Primitive p = scene.primitive;
        PCVR_TRY(named(j["primitive"], file, key + ".primitive",
                       {Primitive::Square, Primitive::Round, Primitive::Paraboloid}, p));
        out.primitive = p;
    }
    return Ok{};
}

/** The top-level "styles" object (named render styles, docs/scene.md), after "render": each
 *  style's unset keys are the scene's. */
Status parseStyles(const json& j, const std::string& file, Scene& scene) {
    if (!j.is_object()) return badInput(file, "styles", "must be an object of named styles");
    if (j.size() > Scene::kMaxStyles)
        return badInput(file, "styles",
                        "at most " + std::to_string(Scene::kMaxStyles) + " named styles");
    for (const auto& entry : j.items()) {
        const std::string& name = entry.key();
        const std::string key = "styles." + name;
        if (const std::string why = styleNameProblem(name); !why.empty())
            return badInput(file, key, why);
        json look = entry.value();
        if (!look.is_object()) return badInput(file, key, "must be an object");
        PCVR_TRY(knownKeys(
            look, file, key,
            {"color", "constant_color", "point_size", "point_size_px", "primitive", "effects"}));
        const json effects = look.contains("effects") ? look["effects"] : json();
        look.erase("effects");
        // Colour, sizes and primitive as a layer's style has them; effects as render's.
        render::LayerSettings parsed;
        PCVR_TRY(parseStyle(look, file, key, scene.render, parsed));
        render::RenderSettings style = scene.render;
        if (parsed.color) style.color = *parsed.color;
        if (parsed.pointSize) style.pointSize = *parsed.pointSize;
        if (parsed.primitive) style.primitive = *parsed.primitive;
        if (!effects.is_null()) PCVR_TRY(parseEffects(effects, file, style, key + ".effects"));
        scene.styles[name] = style;
    }
    return Ok{};
}

/** The top-level "change" object (docs/layers.md, "Change between epochs"), after "clouds":
 *  clouds of exactly two epochs. */
Status parseChange(const json& j, const std::string& file, Scene& scene) {
    if (!j.is_object()) return badInput(file, "change", "must be an object");
    PCVR_TRY(knownKeys(j, file, "change", {"distance"}));
    if (!j.contains("distance")) return badInput(file, "change.distance", "is required");
    auto d = within(j["distance"], file, "change.distance", 0.0, 1e9);
    if (!d) return d.error();
    scene.changeDistance = *d;
    std::vector<double> epochs;
    for (const std::optional<double>& e : scene.cloudEpochs)
        if (e && std::find(epochs.begin(), epochs.end(), *e) == epochs.end()) epochs.push_back(*e);
    if (epochs.size() != 2)
        return badInput(file, "change",
                        "needs clouds of exactly two epochs (clouds[].epoch), not " +
                            std::to_string(epochs.size()));
    return Ok{};
}

/** The top-level "layers" list and "focus" object (docs/layers.md), after "render" (a style's
 *  unset fields start from the scene's). */
Status parseLayers(const json& doc, const std::string& file, Scene& scene) {
    render::RenderSettings& settings = scene.render;
    if (doc.contains("layers")) {
        const json& list = doc["layers"];
        if (!list.is_array() || list.empty())
            return badInput(file, "layers", "must be a non-empty array");
        if (list.size() > render::kMaxLayers)
            return badInput(file, "layers",
                            "at most " + std::to_string(render::kMaxLayers) + " layers");
        for (std::size_t i = 0; i < list.size(); ++i) {
            const json& j = list[i];
            const std::string key = "layers[" + std::to_string(i) + "]";
            if (!j.is_object()) return badInput(file, key, "must be an object");
            PCVR_TRY(knownKeys(j, file, key, {"name", "select", "priority", "style", "visible"}));
            render::LayerSettings layer;
            if (!j.contains("name") || !j["name"].is_string() ||
                j["name"].get<std::string>().empty())
                return badInput(file, key + ".name", "must be a non-empty string");
            layer.name = j["name"].get<std::string>();
            if (!j.contains("select")) return badInput(file, key + ".select", "is required");
            PCVR_TRY(
                parseSelect(j["select"], file, key + ".select", scene.clouds.size(), layer.select));
            if (layer.select.changed && !scene.changeDistance)
                return badInput(file, key + ".select.changed",
                                "needs the scene's change block (change.distance)");
            if (j.contains("priority"))
                PCVR_TRY(named(j["priority"], file, key + ".priority",
                               {render::LayerPriority::Focus, render::LayerPriority::Context,
                                render::LayerPriority::Neutral},
                               layer.priority));
            if (j.contains("style"))
                PCVR_TRY(parseStyle(j["style"], file, key + ".style", settings, layer));
            if (j.contains("visible")) {
                if (!j["visible"].is_boolean())
                    return badInput(file, key + ".visible", "must be true or false");
                layer.visible = j["visible"].get<bool>();
            }
            settings.layers.push_back(std::move(layer));
        }
    }
    if (doc.contains("focus")) {
        const json& f = doc["focus"];
        if (!f.is_object()) return badInput(file, "focus", "must be an object");
        PCVR_TRY(knownKeys(f, file, "focus",
                           {"technique", "blend", "halo_px", "blueprint_px", "blueprint_color"}));
        if (f.contains("technique"))
            PCVR_TRY(named(f["technique"], file, "focus.technique",
                           {render::FocusTechnique::None, render::FocusTechnique::Mask,
                            render::FocusTechnique::Blend, render::FocusTechnique::Halo,
                            render::FocusTechnique::Blueprint},
                           settings.focus.technique));
        PCVR_TRY(optionalNumber(f, file, "focus", "blend", 0.0, 1.0, settings.focus.blend));
        PCVR_TRY(optionalNumber(f, file, "focus", "halo_px", 1, 16, settings.focus.haloPx));
        PCVR_TRY(
            optionalNumber(f, file, "focus", "blueprint_px", 1, 16, settings.focus.blueprintPx));
        if (f.contains("blueprint_color")) {
            auto c = numbers<3>(f["blueprint_color"], file, "focus.blueprint_color");
            if (!c) return c.error();
            if (glm::any(glm::lessThan(*c, glm::dvec3(0.0))) ||
                glm::any(glm::greaterThan(*c, glm::dvec3(1.0))))
                return badInput(file, "focus.blueprint_color", "each component must be 0..1");
            settings.focus.blueprintColor = glm::vec3(*c);
        }
    }
    // What only the settings as a whole can tell (a focus technique without layers, layers
    // under the compute method): "key: why".
    if (const std::string wrong = render::validate(settings); !wrong.empty()) {
        const std::size_t colon = wrong.find(": ");
        if (colon == std::string::npos) return badInput(file, "layers", wrong);
        return badInput(file, wrong.substr(0, colon), wrong.substr(colon + 2));
    }
    return Ok{};
}

Status parseBudget(const json& b, const std::string& file, Scene& scene) {
    if (!b.is_object()) return badInput(file, "budget", "must be an object");
    PCVR_TRY(
        knownKeys(b, file, "budget",
                  {"points", "mode", "target_ms", "min_points", "max_points", "points_per_pixel"}));
    if (b.contains("points_per_pixel")) {
        auto d = within(b["points_per_pixel"], file, "budget.points_per_pixel", 1e-3, 1e12);
        if (!d) return d.error();
        scene.pointsPerPixel = *d;
    }
    const std::uint64_t top = Scene::kMaxBudgetPoints;
    if (b.contains("points")) {
        auto n = count(b["points"], file, "budget.points", 1, top);
        if (!n) return n.error();
        scene.budgetPoints = *n;
    }
    if (b.contains("mode")) {
        const json& m = b["mode"];
        if (m == "fixed")
            scene.budgetMode = BudgetMode::Fixed;
        else if (m == "dynamic")
            scene.budgetMode = BudgetMode::Dynamic;
        else
            return badInput(file, "budget.mode", "must be \"fixed\" or \"dynamic\"");
    }
    if (b.contains("target_ms")) {
        auto t = within(b["target_ms"], file, "budget.target_ms", 0.1, 10000.0);
        if (!t) return t.error();
        scene.budgetTargetMs = *t;
    }
    if (b.contains("min_points")) {
        auto n = count(b["min_points"], file, "budget.min_points", 1, top);
        if (!n) return n.error();
        scene.budget.minPoints = *n;
    }
    if (b.contains("max_points")) {
        auto n = count(b["max_points"], file, "budget.max_points", 1, top);
        if (!n) return n.error();
        scene.budget.maxPoints = *n;
    }
    if (scene.budget.minPoints > scene.budget.maxPoints)
        return badInput(file, "budget.min_points", "must not exceed budget.max_points");
    return Ok{};
}

}  // namespace

Result<UnitsOverride> parseUnits(const json& j, const std::string& file, const std::string& key) {
    UnitsOverride u;
    if (j.is_number()) {
        auto m = within(j, file, key, 1e-9, 1e9);
        if (!m) return m.error();
        u.unitToMetre = *m;
        std::ostringstream name;
        name << *m << " m";
        u.name = name.str();
        return u;
    }
    const std::string what =
        "must be metres per unit (a number) or one of metre, m, foot, ft, us_survey_foot, us_ft, "
        "degree";
    if (!j.is_string()) return badInput(file, key, what);
    const std::string n = j.get<std::string>();
    if (n == "metre" || n == "m") {
        u.name = "metre";
    } else if (n == "foot" || n == "ft") {
        u.unitToMetre = 0.3048;
        u.name = "foot";
    } else if (n == "us_survey_foot" || n == "us_ft") {
        u.unitToMetre = 1200.0 / 3937.0;
        u.name = "US survey foot";
    } else if (n == "degree") {
        u.geographic = true;
        u.name = "degree";
    } else {
        return badInput(file, key, what);
    }
    return u;
}

/** meshes[]: path, origin, rotation_deg, scale, units, up, opacity, visible. */
Status parseMeshes(const json& list, const std::string& file, const std::filesystem::path& baseDir,
                   Scene& scene) {
    if (!list.is_array()) return badInput(file, "meshes", "must be an array");
    for (std::size_t i = 0; i < list.size(); ++i) {
        const json& m = list[i];
        const std::string key = "meshes[" + std::to_string(i) + "]";
        if (!m.is_object() || !m.contains("path") || !m["path"].is_string())
            return badInput(file, key, "needs a \"path\" string");
        PCVR_TRY(knownKeys(
            m, file, key,
            {"path", "origin", "rotation_deg", "scale", "units", "up", "opacity", "visible"}));
        SceneMesh out;
        const std::filesystem::path p = m["path"].get<std::string>();
        out.path = p.is_absolute() ? p : (baseDir / p).lexically_normal();
        if (m.contains("origin")) {
            auto o = numbers<3>(m["origin"], file, key + ".origin");
            if (!o) return o.error();
            out.placement.origin = *o;
        }
        if (m.contains("rotation_deg")) {
            auto r = numbers<3>(m["rotation_deg"], file, key + ".rotation_deg");
            if (!r) return r.error();
            out.placement.rotationDeg = *r;
        }
        PCVR_TRY(optionalNumber(m, file, key, "scale", 1e-9, 1e9, out.placement.scale));
        PCVR_TRY(optionalNumber(m, file, key, "opacity", 0.0, 1.0, out.placement.opacity));
        if (m.contains("units")) {
            auto units = parseUnits(m["units"], file, key + ".units");
            if (!units) return units.error();
            if (units->geographic)
                return badInput(file, key + ".units", "a model's units must be a length");
            out.unitToMetre = units->unitToMetre;
        }
        if (m.contains("up")) {
            if (m["up"] != "y" && m["up"] != "z")
                return badInput(file, key + ".up", "must be \"y\" or \"z\"");
            out.up = m["up"] == "z" ? mesh::UpAxis::Z : mesh::UpAxis::Y;
        }
        if (m.contains("visible")) {
            if (!m["visible"].is_boolean())
                return badInput(file, key + ".visible", "must be true or false");
            out.placement.visible = m["visible"].get<bool>();
        }
        scene.meshes.push_back(out);
    }
    return Ok{};
}

Scene sceneForClouds(std::vector<std::filesystem::path> clouds) {
    Scene scene;
    scene.file = clouds.empty() ? std::filesystem::path() : clouds.front();
    scene.cloudUnits.resize(clouds.size());
    scene.clouds = std::move(clouds);
    scene.locomotionBySize = Scene::BySize::TechniqueAndSpeeds;
    return scene;
}

Result<Scene> parseScene(const json& doc, const std::string& file,
                         const std::filesystem::path& baseDir) {
    if (!doc.is_object()) return badInput(file, "", "a scene must be a JSON object");
    // Compared as JSON: value() would throw on a format that is not a string.
    if (!doc.contains("format") || doc["format"] != "pcvr-scene")
        return badInput(file, "format", "must be \"pcvr-scene\"");
    if (!doc.contains("version") || !doc["version"].is_number_integer() ||
        doc["version"].get<int>() != Scene::kVersion)
        return badInput(file, "version", "must be " + std::to_string(Scene::kVersion));
    PCVR_TRY(
        knownKeys(doc, file, "",
                  {"format", "version", "clouds", "meshes", "start", "hmd", "render", "locomotion",
                   "budget", "interaction", "layers", "focus", "styles", "change"}));
    Scene scene;
    scene.file = file;
    if (!doc.contains("clouds") || !doc["clouds"].is_array() || doc["clouds"].empty())
        return badInput(file, "clouds", "must be a non-empty array");
    for (std::size_t i = 0; i < doc["clouds"].size(); ++i) {
        const json& c = doc["clouds"][i];
        const std::string key = "clouds[" + std::to_string(i) + "]";
        if (c.is_object() && c.contains("generate")) {
            PCVR_TRY(knownKeys(c, file, key, {"generate"}));
            auto scan = parseGenerate(c["generate"], file, key + ".generate");
            if (!scan) return scan.error();
            scene.generated.push_back(*scan);
            scene.clouds.push_back(generatedStorePath(*scan));
            scene.cloudUnits.emplace_back();
            scene.cloudEpochs.emplace_back();
            continue;
        }
        if (!c.is_object() || !c.contains("path") || !c["path"].is_string())
            return badInput(file, key, "needs a \"path\" string or a \"generate\" object");
        PCVR_TRY(knownKeys(c, file, key, {"path", "units", "epoch"}));
        std::filesystem::path p = c["path"].get<std::string>();
        // A URL is taken as it is; a relative path is the scene file's folder's.
        const bool asIs = p.is_absolute() || cloud::isUrl(p.string());
        scene.clouds.push_back(asIs ? p : (baseDir / p).lexically_normal());
        scene.cloudUnits.emplace_back();
        if (c.contains("units")) {
            auto units = parseUnits(c["units"], file, key + ".units");
            if (!units) return units.error();
            scene.cloudUnits.back() = *units;
        }
        scene.cloudEpochs.emplace_back();
        if (c.contains("epoch")) {
            if (!c["epoch"].is_number() || !std::isfinite(c["epoch"].get<double>()))
                return badInput(file, key + ".epoch", "must be a number");
            scene.cloudEpochs.back() = c["epoch"].get<double>();
        }
    }
    if (doc.contains("change")) PCVR_TRY(parseChange(doc["change"], file, scene));
    if (doc.contains("meshes")) PCVR_TRY(parseMeshes(doc["meshes"], file, baseDir, scene));
    if (doc.contains("start")) {
        const json& s = doc["start"];
        if (!s.is_object()) return badInput(file, "start", "must be an object");
        PCVR_TRY(
            knownKeys(s, file, "start", {"position", "bounds_fraction", "heading_deg", "scale"}));
        if (s.contains("bounds_fraction")) {
            auto f = numbers<3>(s["bounds_fraction"], file, "start.bounds_fraction");
            if (!f) return f.error();
            scene.startFraction = *f;
            scene.startGiven = true;
        }
        if (s.contains("position")) {
            auto p = numbers<3>(s["position"], file, "start.position");
            if (!p) return p.error();
            scene.start.positionWorld = *p;
            scene.startGiven = true;
        }
        if (s.contains("heading_deg")) {
            auto h = finiteNumber(s["heading_deg"], file, "start.heading_deg");
            if (!h) return h.error();
            scene.start.headingDeg = *h;
        }
        if (s.contains("scale")) {
            auto k = finiteNumber(s["scale"], file, "start.scale");
            if (!k) return k.error();
            if (*k <= 0.0) return badInput(file, "start.scale", "must be positive");
            scene.start.scale = *k;
        }
    }
    if (doc.contains("hmd")) {
        const json& h = doc["hmd"];
        if (!h.is_object()) return badInput(file, "hmd", "must be an object");
        PCVR_TRY(knownKeys(h, file, "hmd", {"profile", "ipd_m", "effects", "resolution_scale"}));
        if (h.contains("profile")) {
            if (!h["profile"].is_string()) return badInput(file, "hmd.profile", "must be a string");
            scene.hmdProfile = h["profile"].get<std::string>();
        }
        if (h.contains("ipd_m")) {
            auto ipd = finiteNumber(h["ipd_m"], file, "hmd.ipd_m");
            if (!ipd) return ipd.error();
            if (*ipd <= 0.0 || *ipd > 0.1)
                return badInput(file, "hmd.ipd_m", "must be within (0, 0.1]");
            scene.ipdM = *ipd;
        }
        if (h.contains("effects")) scene.hmdEffects = h["effects"];
        if (h.contains("resolution_scale")) {
            auto k = within(h["resolution_scale"], file, "hmd.resolution_scale", 0.05, 2.0);
            if (!k) return k.error();
            scene.resolutionScale = *k;
        }
    }
    if (doc.contains("render")) PCVR_TRY(parseRender(doc["render"], file, scene));
    if (doc.contains("styles")) PCVR_TRY(parseStyles(doc["styles"], file, scene));
    PCVR_TRY(parseLayers(doc, file, scene));
    if (doc.contains("budget")) PCVR_TRY(parseBudget(doc["budget"], file, scene));
    if (doc.contains("locomotion")) {
        auto loco = locomotion::parseConfig(doc["locomotion"], file);
        if (!loco) return loco.error();
        scene.locomotion = *loco;
    }
    if (doc.contains("interaction")) {
        auto tools = interaction::parseConfig(doc["interaction"], file);
        if (!tools) return tools.error();
        scene.interaction = *tools;
    }
    // The lens pass and its test are the point pipeline's (docs/layers.md, "Lens").
    if (scene.interaction.tool == interaction::Tool::Lens &&
        scene.render.method == render::RenderMethod::Compute)
        return badInput(file, "interaction.tool",
                        "the lens is drawn by the point pipeline only (render.method points or "
                        "auto, which takes points)");
    return scene;
}

Result<Scene> loadScene(const std::filesystem::path& file) {
    std::ifstream in(file);
    if (!in) return badInput(file.string(), "", "cannot open scene");
    json doc = json::parse(in, nullptr, false);
    if (doc.is_discarded()) return badInput(file.string(), "", "not valid JSON");
    return parseScene(doc, file.string(), file.parent_path());
}

Result<Scene> openInputs(const std::vector<std::string>& inputs,
                         const std::filesystem::path& storeDir,
                         std::optional<std::uint64_t> storeAbovePoints) {
    if (inputs.empty()) return badInput("", "", "name a scene file or point cloud files");
    std::vector<std::filesystem::path> clouds;
    std::vector<SceneMesh> meshes;
    for (const std::string& in : inputs) {
        const std::filesystem::path p = in;
        if (cloud::isUrl(in)) {
            clouds.push_back(p);  // a LOD source over HTTP, opened when the session loads
            continue;
        }
        std::error_code ec;
        if (cloud::isEptPath(in)) {
            // An EPT dataset's ept.json: a cloud, not a scene file.
            if (!std::filesystem::exists(p, ec)) return badInput(in, "", "no such file");
            clouds.push_back(p);
            continue;
        }
        if (!std::filesystem::exists(p, ec)) return badInput(in, "", "no such file");
        if (p.extension() == ".json") {
            if (inputs.size() != 1)
                return badInput(in, "",
                                "a scene file is opened alone (name its clouds in the scene)");
            auto scene = loadScene(p);
            if (!scene) return scene.error();
            if (!storeDir.empty()) scene->storeDir = storeDir;
            if (storeAbovePoints) scene->storeAbovePoints = *storeAbovePoints;
            return scene;
        }
        if (mesh::isModelFile(p))
            meshes.push_back(SceneMesh{p});
        else
            clouds.push_back(p);
    }
    if (clouds.empty()) return badInput(inputs.front(), "", "name a point cloud beside the models");
    Scene scene = sceneForClouds(std::move(clouds));
    scene.meshes = std::move(meshes);
    scene.storeDir = storeDir;
    if (storeAbovePoints) scene.storeAbovePoints = *storeAbovePoints;
    return scene;
}

std::string styleNameProblem(const std::string& name) {
    if (name.empty() || name.size() > 64) return "a style's name has 1 to 64 characters";
    for (const char ch : name)
        if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-')
            return "a style's name has letters, digits, '_' and '-' only";
    render::EffectKind kind;
    if (name == "scene" || name == "none" || render::parse(name, kind))
        return "'" + name + "' names an effect style already (scene, none, an effect)";
    return {};
}

}  // namespace pcvr::session
