#pragma once
// Measurements: distances, areas and tapes over world points, in double, and the
// measurements.json a replay writes.

#include "core/Math.h"
#include "core/Result.h"
#include "interaction/Geometry.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace pcvr::interaction {

enum class MeasureKind { Distance, Area, Tape };

/** "distance", "area", "tape". */
std::string_view measureKindName(MeasureKind k);

/** One measurement. World coordinates are the clouds' own (docs/scene.md); lengths and areas
 *  are in world units (metres for data in metres; measurementsJson converts). */
struct Measurement {
    MeasureKind kind = MeasureKind::Distance;
    std::vector<glm::dvec3> points;  ///< as picked (distance: 1 or 2, tape: 2, area: any)
    double lengthM = 0.0;            ///< distance and tape: between the two points; 0 before
    // Area only:
    double areaM2 = 0.0;              ///< of the triangles over the polygon in the fitted plane
    std::vector<double> edgesM;       ///< the closed polygon's edges (one edge for two points)
    std::vector<glm::dvec3> polygon;  ///< the distinct points projected onto the plane
    std::vector<Triangle> triangles;  ///< into polygon
    std::optional<PlaneFit> plane;
    Triangulation triangulation = Triangulation::AdvancingFront;
    /** Why an area is zero ("the points lie on one line"...); empty when it is not. */
    std::string message;
};

/** A distance from one or two points (one point: length 0, a measurement under way). */
Measurement measureDistance(std::span<const glm::dvec3> points);
/** A tape between two world points. */
Measurement measureTape(const glm::dvec3& from, const glm::dvec3& to);

/** The area of the polygon the points form, in picking order:
 *  - a point within 1e-9 of the points' extent (longest box side) of an earlier one is dropped;
 *  - fewer than three distinct points: area 0, "an area needs three distinct points";
 *  - points on one line (fitPlane): area 0, "the points lie on one line";
 *  - the polygon projected into the fitted plane crosses itself: area 0, "the polygon crosses
 *    itself";
 *  - otherwise the triangles' area by method (see Triangulation for concave polygons).
 *  Edges are those of the projected polygon (of the distinct points where no plane fits). */
Measurement measureArea(std::span<const glm::dvec3> points, Triangulation method);

/** World point to the clouds' own coordinates (a local metric frame back to degrees). */
using PointMap = std::function<glm::dvec3(const glm::dvec3&)>;

/** The measurements as JSON: {"format": "pcvr-measurements", "version": 1, "measurements":
 *  [{"kind", "points": [[x, y, z]...], "length_m" | "area_m2" and "edges_m" (and "message",
 *  "triangulation" for areas)}]}; doubles in full (round-trip) precision. Points are as
 *  measured (world units: the clouds' own coordinates), through toCloud where set (a geographic
 *  cloud viewed in a local frame: its degrees); lengths and areas are those measured, converted
 *  to metres with metresPerUnit (a scan in feet: 0.3048). */
nlohmann::json measurementsJson(std::span<const Measurement> measurements,
                                double metresPerUnit = 1.0, const PointMap& toCloud = {});
/** Writes measurementsJson atomically to file. */
Status writeMeasurements(const std::filesystem::path& file,
                         std::span<const Measurement> measurements, double metresPerUnit = 1.0,
                         const PointMap& toCloud = {});

/** Points one measurement read by parseMeasurements may have. */
constexpr std::size_t kMaxMeasurementPoints = 1000;

/** Measurements from JSON text: one measurement, {"kind": "distance" | "tape" | "area",
 *  "points": [[x, y, z], ...]}, or a measurements.json document ({"measurements": [such, ...]}:
 *  its lengths and areas are ignored), points in world units. Each is measured anew
 *  (measureDistance, measureTape, measureArea with the advancing front). BadInput (file, where:
 *  the key, as "measurements[1].points") for malformed JSON, an unknown kind, a point that is not
 *  three finite numbers, a distance or tape without two points, an area with fewer than three,
 *  more than kMaxMeasurementPoints. What `pcvr serve` reads from a POST and a joined session
 *  from the server's GET. */
Result<std::vector<Measurement>> parseMeasurements(std::string_view body, const std::string& file);

/** The spacing of a tape's markings for a length: 1, 2 or 5 times a power of ten, the smallest
 *  that leaves at most 20 intervals (world metres; 0 for a zero length). */
double tapeMarkSpacingM(double lengthM);

}  // namespace pcvr::interaction
