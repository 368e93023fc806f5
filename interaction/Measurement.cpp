#include "interaction/Measurement.h"

#include "core/AtomicFile.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

namespace pcvr::interaction {

std::string_view measureKindName(MeasureKind k) {
    switch (k) {
        case MeasureKind::Distance:
            return "distance";
        case MeasureKind::Area:
            return "area";
        case MeasureKind::Tape:
            return "tape";
    }
    return "distance";
}

Measurement measureDistance(std::span<const glm::dvec3> points) {
    assert(points.size() <= 2);
    Measurement m;
    m.kind = MeasureKind::Distance;
    m.points.assign(points.begin(), points.end());
    if (points.size() == 2) m.lengthM = glm::length(points[1] - points[0]);
    return m;
}

Measurement measureTape(const glm::dvec3& from, const glm::dvec3& to) {
    Measurement m;
    m.kind = MeasureKind::Tape;
    m.points = {from, to};
    m.lengthM = glm::length(to - from);
    return m;
}

namespace {

std::vector<double> closedEdges(std::span<const glm::dvec3> pts) {
    std::vector<double> edges;
    if (pts.size() == 2) edges.push_back(glm::length(pts[1] - pts[0]));
    if (pts.size() >= 3)
        for (std::size_t i = 0; i < pts.size(); ++i)
            edges.push_back(glm::length(pts[(i + 1) % pts.size()] - pts[i]));
    return edges;
}

}  // namespace

Measurement measureArea(std::span<const glm::dvec3> points, Triangulation method) {
    Measurement m;
    m.kind = MeasureKind::Area;
    m.triangulation = method;
    m.points.assign(points.begin(), points.end());
    Box3d box;
    for (const glm::dvec3& p : points) box.extend(p);
    const glm::dvec3 size = box.size();
    const double sameM = 1e-9 * std::max({size.x, size.y, size.z});
    std::vector<glm::dvec3> distinct;
    for (const glm::dvec3& p : points) {
        const bool seen = std::any_of(distinct.begin(), distinct.end(), [&](const glm::dvec3& q) {
            return glm::length(p - q) <= sameM;
        });
        if (!seen) distinct.push_back(p);
    }
    if (distinct.size() < 3) {
        m.polygon = distinct;
        m.edgesM = closedEdges(distinct);
        m.message = "an area needs three distinct points";
        return m;
    }
    m.plane = fitPlane(distinct);
    if (!m.plane) {
        m.polygon = distinct;
        m.edgesM = closedEdges(distinct);
        m.message = "the points lie on one line";
        return m;
    }
    std::vector<glm::dvec2> flat;
    for (const glm::dvec3& p : distinct) {
        flat.push_back(m.plane->project(p));
        m.polygon.push_back(m.plane->unproject(flat.back()));
    }
    // Edges from plane coordinates: differences of small numbers, exact at any georeference.
    for (std::size_t i = 0; i < flat.size(); ++i)
        m.edgesM.push_back(glm::length(flat[(i + 1) % flat.size()] - flat[i]));
    if (selfIntersecting(flat)) {
        m.message = "the polygon crosses itself";
        return m;
    }
    m.triangles = triangulate(flat, method);
    m.areaM2 = trianglesArea(flat, m.triangles);
    if (m.triangles.empty()) m.message = "the points enclose no area";
    return m;
}

nlohmann::json measurementsJson(std::span<const Measurement> measurements, double metresPerUnit,
                                const PointMap& toCloud) {
    nlohmann::json list = nlohmann::json::array();
    for (const Measurement& m : measurements) {
        nlohmann::json j;
        j["kind"] = measureKindName(m.kind);
        nlohmann::json pts = nlohmann::json::array();
        for (const glm::dvec3& world : m.points) {
            const glm::dvec3 p = toCloud ? toCloud(world) : world;
            pts.push_back({p.x, p.y, p.z});
        }
        j["points"] = std::move(pts);
        if (m.kind == MeasureKind::Area) {
            j["area_m2"] = m.areaM2 * metresPerUnit * metresPerUnit;
            std::vector<double> edges;
            for (double e : m.edgesM) edges.push_back(e * metresPerUnit);
            j["edges_m"] = edges;
            j["triangulation"] = triangulationName(m.triangulation);
            if (!m.message.empty()) j["message"] = m.message;
        } else {
            j["length_m"] = m.lengthM * metresPerUnit;
        }
        list.push_back(std::move(j));
    }
    return {{"format", "pcvr-measurements"}, {"version", 1}, {"measurements", std::move(list)}};
}

Status writeMeasurements(const std::filesystem::path& file,
                         std::span<const Measurement> measurements, double metresPerUnit,
                         const PointMap& toCloud) {
    auto out = AtomicFile::create(file);
    if (!out) return out.error();
    PCVR_TRY(out->write(measurementsJson(measurements, metresPerUnit, toCloud).dump(2) + "\n"));
    return out->commit();
}

double tapeMarkSpacingM(double lengthM) {
    if (!(lengthM > 0.0) || !std::isfinite(lengthM)) return 0.0;
    double power = std::pow(10.0, std::floor(std::log10(lengthM / 20.0)));
    for (;;) {
        for (double f : {1.0, 2.0, 5.0})
            if (lengthM / (f * power) <= 20.0 + 1e-9) return f * power;
        power *= 10.0;
    }
}

namespace {

Result<Measurement> parseMeasurement(const nlohmann::json& j, const std::string& file,
                                     const std::string& prefix) {
    const auto badParam = [&](const std::string& where, const std::string& what) {
        return badInput(file, where, what);
    };
    const auto key = [&](const std::string& name) {
        return prefix.empty() ? name : prefix + "." + name;
    };
    if (!j.is_object()) return badParam(prefix.empty() ? "body" : prefix, "not an object");
    if (!j.contains("kind") || !j["kind"].is_string())
        return badParam(key("kind"), "missing, or not distance, tape or area");
    const std::string kind = j["kind"].get<std::string>();
    if (kind != "distance" && kind != "tape" && kind != "area")
        return badParam(key("kind"), "'" + kind + "' is not distance, tape or area");
    if (!j.contains("points") || !j["points"].is_array())
        return badParam(key("points"), "missing, or not a list of [x, y, z]");
    const nlohmann::json& list = j["points"];
    if (list.size() > kMaxMeasurementPoints)
        return badParam(key("points"),
                        "more than " + std::to_string(kMaxMeasurementPoints) + " points");
    std::vector<glm::dvec3> points;
    for (std::size_t i = 0; i < list.size(); ++i) {
        const nlohmann::json& p = list[i];
        bool ok = p.is_array() && p.size() == 3;
        glm::dvec3 v(0.0);
        for (int c = 0; ok && c < 3; ++c) {
            ok = p[c].is_number() && std::isfinite(p[c].get<double>());
            if (ok) v[c] = p[c].get<double>();
        }
        if (!ok)
            return badParam(key("points") + "[" + std::to_string(i) + "]",
                            "not three finite numbers");
        points.push_back(v);
    }
    if (kind == "area") {
        if (points.size() < 3) return badParam(key("points"), "an area needs three points");
        return measureArea(points, Triangulation::AdvancingFront);
    }
    if (points.size() != 2) return badParam(key("points"), "a " + kind + " needs two points");
    return kind == "tape" ? measureTape(points[0], points[1]) : measureDistance(points);
}

}  // namespace

Result<std::vector<Measurement>> parseMeasurements(std::string_view body, const std::string& file) {
    const auto badParam = [&](const std::string& where, const std::string& what) {
        return badInput(file, where, what);
    };
    const nlohmann::json doc = nlohmann::json::parse(body, nullptr, false);
    if (doc.is_discarded()) return badParam("body", "not JSON");
    std::vector<Measurement> out;
    if (doc.is_object() && doc.contains("measurements")) {
        const nlohmann::json& list = doc["measurements"];
        if (!list.is_array()) return badParam("measurements", "not a list");
        for (std::size_t i = 0; i < list.size(); ++i) {
            auto m = parseMeasurement(list[i], file, "measurements[" + std::to_string(i) + "]");
            if (!m) return m.error();
            out.push_back(std::move(*m));
        }
        return out;
    }
    auto m = parseMeasurement(doc, file, "");
    if (!m) return m.error();
    out.push_back(std::move(*m));
    return out;
}

}  // namespace pcvr::interaction
