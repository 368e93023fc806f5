#include "app/session/Scene.h"

#include <cmath>
#include <fstream>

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

}  // namespace

Result<Scene> parseScene(const json& doc, const std::string& file,
                         const std::filesystem::path& baseDir) {
    if (!doc.is_object()) return badInput(file, "", "a scene must be a JSON object");
    if (doc.value("format", "") != "pcvr-scene")
        return badInput(file, "format", "must be \"pcvr-scene\"");
    if (!doc.contains("version") || !doc["version"].is_number_integer() ||
        doc["version"].get<int>() != Scene::kVersion)
        return badInput(file, "version", "must be " + std::to_string(Scene::kVersion));
    Scene scene;
    scene.file = file;
    if (!doc.contains("clouds") || !doc["clouds"].is_array() || doc["clouds"].empty())
        return badInput(file, "clouds", "must be a non-empty array");
    for (std::size_t i = 0; i < doc["clouds"].size(); ++i) {
        const json& c = doc["clouds"][i];
        const std::string key = "clouds[" + std::to_string(i) + "]";
        if (!c.is_object() || !c.contains("path") || !c["path"].is_string())
            return badInput(file, key, "needs a \"path\" string");
        std::filesystem::path p = c["path"].get<std::string>();
        scene.clouds.push_back(p.is_absolute() ? p : (baseDir / p).lexically_normal());
    }
    if (doc.contains("start")) {
        const json& s = doc["start"];
        if (!s.is_object()) return badInput(file, "start", "must be an object");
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
    }
    if (doc.contains("render")) {
        const json& r = doc["render"];
        if (!r.is_object()) return badInput(file, "render", "must be an object");
        if (r.contains("point_size_px")) {
            auto s = finiteNumber(r["point_size_px"], file, "render.point_size_px");
            if (!s) return s.error();
            if (*s < 1.0 || *s > 64.0)
                return badInput(file, "render.point_size_px", "must be within 1..64");
            scene.pointSizePx = static_cast<float>(*s);
        }
        if (r.contains("background")) {
            auto b = numbers<3>(r["background"], file, "render.background");
            if (!b) return b.error();
            scene.background = glm::vec3(glm::clamp(*b, 0.0, 1.0));
        }
    }
    if (doc.contains("budget")) {
        const json& b = doc["budget"];
        if (!b.is_object()) return badInput(file, "budget", "must be an object");
        if (b.contains("points")) {
            const json& n = b["points"];
            const std::uint64_t top = Scene::kMaxBudgetPoints;
            if (!n.is_number_integer() || n.get<std::int64_t>() < 1 || n.get<std::uint64_t>() > top)
                return badInput(file, "budget.points",
                                "must be an integer from 1 to " + std::to_string(top));
            scene.budgetPoints = n.get<std::uint64_t>();
        }
    }
    if (doc.contains("locomotion")) {
        auto loco = locomotion::parseConfig(doc["locomotion"], file);
        if (!loco) return loco.error();
        scene.locomotion = *loco;
    }
    return scene;
}

Result<Scene> loadScene(const std::filesystem::path& file) {
    std::ifstream in(file);
    if (!in) return badInput(file.string(), "", "cannot open scene");
    json doc = json::parse(in, nullptr, false);
    if (doc.is_discarded()) return badInput(file.string(), "", "not valid JSON");
    return parseScene(doc, file.string(), file.parent_path());
}

}  // namespace pcvr::session
