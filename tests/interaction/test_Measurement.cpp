// Distances, areas and tapes in double: exact at georeferenced coordinates, defined on
// degenerate input, written to measurements.json in full precision.

#include "interaction/Measurement.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

namespace pcvr::interaction {
namespace {

void expectFinite(const Measurement& m) {
    EXPECT_TRUE(std::isfinite(m.lengthM));
    EXPECT_TRUE(std::isfinite(m.areaM2));
    for (double e : m.edgesM) EXPECT_TRUE(std::isfinite(e));
    for (const glm::dvec3& p : m.polygon)
        EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
}

TEST(Measure, DistanceIsExactAtFiveMillionMetres) {
    const glm::dvec3 pts[2] = {{5e6 + 0.125, 5e6 - 3.0, 100.0}, {5e6 + 3.125, 5e6 + 1.0, 112.0}};
    const Measurement m = measureDistance(pts);
    EXPECT_EQ(m.kind, MeasureKind::Distance);
    EXPECT_NEAR(m.lengthM, 13.0, 13.0 * 1e-9);  // 3, 4, 12
    EXPECT_EQ(measureDistance(std::span(pts, 1)).lengthM, 0.0);
}

/** A 10 m x 6 m rectangle spanned by u and v (unit, orthogonal) at base, in picking order. */
std::vector<glm::dvec3> rectangle(const glm::dvec3& base, const glm::dvec3& u,
                                  const glm::dvec3& v) {
    return {base, base + 10.0 * u, base + 10.0 * u + 6.0 * v, base + 6.0 * v};
}

TEST(Measure, AreaIsExactAtFiveMillionMetresInAnyPlane) {
    const glm::dvec3 base(5e6 + 0.5, 5e6 - 0.25, 312.0);
    struct Plane {
        glm::dvec3 u, v;
    };
    const Plane planes[] = {
        {{1, 0, 0}, {0, 1, 0}},       // level
        {{0.6, 0.8, 0}, {0, 0, 1}},   // vertical (a facade)
        {{0.6, 0, 0.8}, {0, 1, 0}},   // a roof
        {{0, 0, 1}, {0.8, -0.6, 0}},  // vertical, picked upwards first
    };
    for (const Plane& p : planes) {
        for (auto method : {Triangulation::BowyerWatson, Triangulation::AdvancingFront}) {
            const Measurement m = measureArea(rectangle(base, p.u, p.v), method);
            EXPECT_TRUE(m.message.empty()) << m.message;
            EXPECT_NEAR(m.areaM2, 60.0, 60.0 * 1e-9);
            ASSERT_EQ(m.edgesM.size(), 4u);
            EXPECT_NEAR(m.edgesM[0], 10.0, 1e-8);
            EXPECT_NEAR(m.edgesM[1], 6.0, 6e-9);
            EXPECT_NEAR(m.edgesM[2], 10.0, 1e-8);
            EXPECT_NEAR(m.edgesM[3], 6.0, 6e-9);
            EXPECT_EQ(m.triangles.size(), 2u);
        }
    }
}

TEST(Measure, NoisyPicksAreProjectedOntoTheFittedPlane) {
    const glm::dvec3 base(4e5, 5.6e6, 40.0);
    std::vector<glm::dvec3> pts = rectangle(base, {1, 0, 0}, {0, 1, 0});
    pts[0].z += 0.01;  // 1 cm above and below: the plane runs through the middle
    pts[1].z -= 0.01;
    pts[2].z += 0.01;
    pts[3].z -= 0.01;
    const Measurement m = measureArea(pts, Triangulation::AdvancingFront);
    ASSERT_TRUE(m.plane);
    EXPECT_NEAR(m.plane->rmsM, 0.01, 1e-3);
    EXPECT_NEAR(m.areaM2, 60.0, 1e-3);
    ASSERT_EQ(m.polygon.size(), 4u);
    for (const glm::dvec3& p : m.polygon)
        EXPECT_NEAR(glm::dot(p - m.plane->origin, m.plane->normal), 0.0, 1e-9);
}

TEST(Measure, DegenerateAreasHaveADefinedResult) {
    const glm::dvec3 a(5e6, 5e6, 0), b(5e6 + 4, 5e6, 0), c(5e6 + 4, 5e6 + 3, 0);
    for (auto method : {Triangulation::BowyerWatson, Triangulation::AdvancingFront}) {
        // Duplicates are dropped: a triangle of 6 m^2.
        const Measurement dup = measureArea(std::vector{a, b, b, c, a}, method);
        EXPECT_NEAR(dup.areaM2, 6.0, 1e-9);
        EXPECT_TRUE(dup.message.empty());
        EXPECT_EQ(dup.polygon.size(), 3u);
        EXPECT_EQ(dup.points.size(), 5u);  // as picked
        expectFinite(dup);

        const Measurement same = measureArea(std::vector{a, a, a, a}, method);
        EXPECT_EQ(same.areaM2, 0.0);
        EXPECT_EQ(same.message, "an area needs three distinct points");
        EXPECT_TRUE(same.edgesM.empty());
        expectFinite(same);

        const Measurement two = measureArea(std::vector{a, b}, method);
        EXPECT_EQ(two.areaM2, 0.0);
        ASSERT_EQ(two.edgesM.size(), 1u);
        EXPECT_NEAR(two.edgesM[0], 4.0, 1e-9);

        const Measurement line =
            measureArea(std::vector{a, b, a + 2.0 * (b - a), a + 0.5 * (b - a)}, method);
        EXPECT_EQ(line.areaM2, 0.0);
        EXPECT_EQ(line.message, "the points lie on one line");
        EXPECT_EQ(line.edgesM.size(), 4u);
        expectFinite(line);

        const glm::dvec3 d(5e6, 5e6 + 3, 0);
        const Measurement bowtie = measureArea(std::vector{a, c, b, d}, method);
        EXPECT_EQ(bowtie.areaM2, 0.0);
        EXPECT_EQ(bowtie.message, "the polygon crosses itself");
        EXPECT_EQ(bowtie.edgesM.size(), 4u);
        expectFinite(bowtie);

        // A vertical wall of 4 x 3 m picked at 5e6.
        const Measurement wall = measureArea(
            std::vector{a, b, b + glm::dvec3(0, 0, 3), a + glm::dvec3(0, 0, 3)}, method);
        EXPECT_NEAR(wall.areaM2, 12.0, 12e-9);
        expectFinite(wall);
    }
}

TEST(Measure, TapeAndItsMarkings) {
    const Measurement t = measureTape({5e6, 5e6, 1.0}, {5e6, 5e6 + 2.5, 1.0});
    EXPECT_EQ(t.kind, MeasureKind::Tape);
    EXPECT_NEAR(t.lengthM, 2.5, 1e-9);
    EXPECT_DOUBLE_EQ(tapeMarkSpacingM(0.37), 0.02);
    EXPECT_DOUBLE_EQ(tapeMarkSpacingM(100.0), 5.0);
    EXPECT_DOUBLE_EQ(tapeMarkSpacingM(2.0), 0.1);
    EXPECT_DOUBLE_EQ(tapeMarkSpacingM(61.0), 5.0);
    EXPECT_EQ(tapeMarkSpacingM(0.0), 0.0);
    for (double len : {1e-4, 0.3, 7.0, 999.0, 12345.0}) {
        const double s = tapeMarkSpacingM(len);
        EXPECT_LE(len / s, 20.0 + 1e-9) << len;
        EXPECT_GT(len / s, 20.0 / 2.5 - 1e-9) << len;  // never more than a 1-2-5 step too coarse
    }
}

TEST(Measure, JsonKeepsEveryBitOfTheCoordinates) {
    const glm::dvec3 p(5123456.123456789, 5654321.987654321, 123.456789012345);
    const glm::dvec3 q = p + glm::dvec3(1.0 / 3.0, 2.0 / 7.0, 0.1);
    std::vector<Measurement> list{
        measureDistance(std::vector{p, q}),
        measureArea(std::vector{p, q, q + glm::dvec3(0, 0, 1)}, Triangulation::BowyerWatson),
        measureTape(p, q)};
    const auto file = pcvr::test::scratchDir("measurements") / "measurements.json";
    ASSERT_TRUE(writeMeasurements(file, list).ok());
    std::ifstream in(file);
    const nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_EQ(j["format"], "pcvr-measurements");
    EXPECT_EQ(j["version"], 1);
    const auto& ms = j["measurements"];
    ASSERT_EQ(ms.size(), 3u);
    EXPECT_EQ(ms[0]["kind"], "distance");
    EXPECT_EQ(ms[0]["points"][0][0].get<double>(), p.x);
    EXPECT_EQ(ms[0]["points"][0][1].get<double>(), p.y);
    EXPECT_EQ(ms[0]["points"][1][2].get<double>(), q.z);
    EXPECT_EQ(ms[0]["length_m"].get<double>(), list[0].lengthM);
    EXPECT_EQ(ms[1]["kind"], "area");
    EXPECT_EQ(ms[1]["area_m2"].get<double>(), list[1].areaM2);
    EXPECT_EQ(ms[1]["edges_m"].size(), 3u);
    EXPECT_EQ(ms[1]["triangulation"], "bowyer_watson");
    EXPECT_FALSE(ms[1].contains("length_m"));
    EXPECT_EQ(ms[2]["kind"], "tape");
    // A scan in feet: lengths and areas in metres, points as they are.
    const nlohmann::json feet = measurementsJson(list, 0.3048);
    EXPECT_DOUBLE_EQ(feet["measurements"][0]["length_m"].get<double>(), list[0].lengthM * 0.3048);
    EXPECT_DOUBLE_EQ(feet["measurements"][1]["area_m2"].get<double>(),
                     list[1].areaM2 * 0.3048 * 0.3048);
    EXPECT_DOUBLE_EQ(feet["measurements"][1]["edges_m"][0].get<double>(),
                     list[1].edgesM[0] * 0.3048);
    EXPECT_EQ(feet["measurements"][0]["points"][0][0].get<double>(), p.x);
}

}  // namespace
}  // namespace pcvr::interaction
