// Plane fits and the two triangulations, with the degenerate inputs each one defines.

#include "interaction/Geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace pcvr::interaction {
namespace {

std::vector<glm::dvec2> regularPolygon(int n, double radius, glm::dvec2 centre = {0.0, 0.0}) {
    std::vector<glm::dvec2> p;
    for (int i = 0; i < n; ++i) {
        const double a = 2.0 * M_PI * i / n;
        p.push_back(centre + radius * glm::dvec2(std::cos(a), std::sin(a)));
    }
    return p;
}

TEST(PlaneFit, TiltedPlaneAtGeoreferencedCoordinates) {
    const glm::dvec3 base(5e6, 5e6, 250.0);
    const glm::dvec3 n = glm::normalize(glm::dvec3(0.3, -0.2, 1.0));
    const glm::dvec3 u = glm::normalize(glm::cross(n, glm::dvec3(1.0, 0.0, 0.0)));
    const glm::dvec3 v = glm::cross(n, u);
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> coord(-10.0, 10.0);
    std::vector<glm::dvec3> pts;
    for (int i = 0; i < 50; ++i) pts.push_back(base + u * coord(rng) + v * coord(rng));
    auto fit = fitPlane(pts);
    ASSERT_TRUE(fit);
    EXPECT_NEAR(std::abs(glm::dot(fit->normal, n)), 1.0, 1e-12);
    EXPECT_LT(fit->rmsM, 1e-8);  // the points' own rounding at 5e6 (1e-9 m)
    EXPECT_NEAR(glm::length(fit->u), 1.0, 1e-12);
    EXPECT_NEAR(glm::dot(fit->u, fit->v), 0.0, 1e-12);
    for (const glm::dvec3& p : pts)
        EXPECT_LT(glm::length(fit->unproject(fit->project(p)) - p), 1e-8);
}

TEST(PlaneFit, NearlyCollinearTripleAmongManyDoesNotTipThePlane) {
    // The first three points lie almost on a line; a three-point plane through them would be
    // anything. The fit uses all of them.
    std::vector<glm::dvec3> pts{{0, 0, 0}, {1, 1e-7, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
    auto fit = fitPlane(pts);
    ASSERT_TRUE(fit);
    EXPECT_NEAR(std::abs(fit->normal.z), 1.0, 1e-12);
}

TEST(PlaneFit, VerticalPlane) {
    std::vector<glm::dvec3> pts{
        {5e6, 5e6, 0}, {5e6 + 3, 5e6 + 4, 0}, {5e6 + 3, 5e6 + 4, 7}, {5e6, 5e6, 7}};
    auto fit = fitPlane(pts);
    ASSERT_TRUE(fit);
    EXPECT_NEAR(std::abs(fit->normal.z), 0.0, 1e-12);
    EXPECT_NEAR(std::abs(glm::dot(fit->normal, glm::dvec3(0.8, -0.6, 0.0))), 1.0, 1e-12);
}

TEST(PlaneFit, DegenerateInputFitsNoPlane) {
    EXPECT_FALSE(fitPlane(std::vector<glm::dvec3>{}));
    EXPECT_FALSE(fitPlane(std::vector<glm::dvec3>{{1, 2, 3}, {4, 5, 6}}));
    EXPECT_FALSE(fitPlane(std::vector<glm::dvec3>{{1, 2, 3}, {1, 2, 3}, {1, 2, 3}}));
    // All on one line, at georeferenced coordinates.
    std::vector<glm::dvec3> line;
    for (int i = 0; i < 10; ++i)
        line.push_back(glm::dvec3(5e6, 5e6, 10) + double(i) * glm::dvec3(1, 2, 0.5));
    EXPECT_FALSE(fitPlane(line));
}

TEST(Triangulation, NamesRoundTrip) {
    for (Triangulation t : {Triangulation::BowyerWatson, Triangulation::AdvancingFront})
        EXPECT_EQ(triangulationFromName(triangulationName(t)), t);
    EXPECT_FALSE(triangulationFromName("delaunay"));
}

TEST(Triangulation, ConvexPolygonsGiveTheSameAreaByBothMethods) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI);
    for (int n = 3; n <= 40; ++n) {
        // A regular polygon and a random convex one (points on an ellipse, sorted by angle).
        std::vector<double> a;
        for (int i = 0; i < n; ++i) a.push_back(angle(rng));
        std::sort(a.begin(), a.end());
        std::vector<glm::dvec2> ellipse;
        for (double t : a) ellipse.push_back({3.0 * std::cos(t), 1.5 * std::sin(t)});
        for (const auto& poly : {regularPolygon(n, 2.0, {7.0, -3.0}), ellipse}) {
            const double exact = std::abs(signedArea2(poly)) * 0.5;
            const auto bw = triangulate(poly, Triangulation::BowyerWatson);
            const auto af = triangulate(poly, Triangulation::AdvancingFront);
            EXPECT_EQ(af.size(), static_cast<std::size_t>(n - 2)) << n;
            EXPECT_NEAR(trianglesArea(poly, bw), exact, 1e-12 * exact) << n;
            EXPECT_NEAR(trianglesArea(poly, af), exact, 1e-12 * exact) << n;
        }
    }
}

TEST(Triangulation, TrianglesAreCounterClockwiseWhateverThePolygonsTurn) {
    auto poly = regularPolygon(7, 1.0);
    std::reverse(poly.begin(), poly.end());
    for (auto method : {Triangulation::BowyerWatson, Triangulation::AdvancingFront}) {
        const auto tris = triangulate(poly, method);
        ASSERT_EQ(tris.size(), 5u);
        for (const Triangle& t : tris) {
            const glm::dvec2 ab = poly[t[1]] - poly[t[0]];
            const glm::dvec2 ac = poly[t[2]] - poly[t[0]];
            EXPECT_GT(ab.x * ac.y - ab.y * ac.x, 0.0);
        }
    }
}

/** A random star-shaped (so simple) polygon, concave almost surely. */
std::vector<glm::dvec2> randomStar(std::mt19937& rng, int n) {
    std::uniform_real_distribution<double> r(0.3, 2.0);
    std::vector<glm::dvec2> p;
    for (int i = 0; i < n; ++i) {
        const double a = 2.0 * M_PI * i / n;
        const double rr = r(rng);
        p.push_back({rr * std::cos(a), rr * std::sin(a)});
    }
    return p;
}

TEST(Triangulation, AdvancingFrontCoversConcavePolygonsExactly) {
    std::mt19937 rng(11);
    for (int trial = 0; trial < 200; ++trial) {
        const auto poly = randomStar(rng, 4 + trial % 30);
        const double exact = std::abs(signedArea2(poly)) * 0.5;
        const auto af = triangulate(poly, Triangulation::AdvancingFront);
        EXPECT_EQ(af.size(), poly.size() - 2) << trial;
        EXPECT_NEAR(trianglesArea(poly, af), exact, 1e-12 * exact) << trial;
    }
    // An L: the reflex corner at (1, 1).
    const std::vector<glm::dvec2> l{{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
    EXPECT_NEAR(trianglesArea(l, triangulate(l, Triangulation::AdvancingFront)), 3.0, 1e-12);
}

TEST(Triangulation, BowyerWatsonKeepsDelaunayTrianglesInsideConcavePolygons) {
    // The documented behaviour: the Delaunay triangles of the vertices whose centroid is inside.
    std::mt19937 rng(12);
    for (int trial = 0; trial < 100; ++trial) {
        const auto poly = randomStar(rng, 4 + trial % 20);
        const auto bw = triangulate(poly, Triangulation::BowyerWatson);
        ASSERT_FALSE(bw.empty()) << trial;
        for (const Triangle& t : bw) {
            const glm::dvec2 a = poly[t[0]], b = poly[t[1]], c = poly[t[2]];
            // Empty circumcircle: no vertex strictly inside (up to rounding).
            const double d = 2.0 * (a.x * (b.y - c.y) + b.x * (c.y - a.y) + c.x * (a.y - b.y));
            const glm::dvec2 centre((glm::dot(a, a) * (b.y - c.y) + glm::dot(b, b) * (c.y - a.y) +
                                     glm::dot(c, c) * (a.y - b.y)) /
                                        d,
                                    (glm::dot(a, a) * (c.x - b.x) + glm::dot(b, b) * (a.x - c.x) +
                                     glm::dot(c, c) * (b.x - a.x)) /
                                        d);
            const double r = glm::length(a - centre);
            for (const glm::dvec2& p : poly) EXPECT_GE(glm::length(p - centre), r * (1 - 1e-9));
        }
        EXPECT_LE(trianglesArea(poly, bw), 4.0 * 4.0);
    }
    const std::vector<glm::dvec2> l{{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
    EXPECT_NEAR(trianglesArea(l, triangulate(l, Triangulation::BowyerWatson)), 3.0, 1e-12);
}

TEST(Triangulation, DegeneratePolygonsGetNoTriangles) {
    for (auto method : {Triangulation::BowyerWatson, Triangulation::AdvancingFront}) {
        // Fewer than three vertices.
        EXPECT_TRUE(triangulate(std::vector<glm::dvec2>{{0, 0}, {1, 0}}, method).empty());
        // All on one line.
        EXPECT_TRUE(
            triangulate(std::vector<glm::dvec2>{{0, 0}, {1, 1}, {2, 2}, {3, 3}}, method).empty());
        // One point.
        EXPECT_TRUE(triangulate(std::vector<glm::dvec2>{{1, 1}, {1, 1}, {1, 1}}, method).empty());
        // A duplicate vertex.
        EXPECT_TRUE(
            triangulate(std::vector<glm::dvec2>{{0, 0}, {1, 0}, {1, 0}, {0, 1}}, method).empty());
        // A bow tie crosses itself.
        const std::vector<glm::dvec2> bowtie{{0, 0}, {1, 1}, {1, 0}, {0, 1}};
        EXPECT_TRUE(selfIntersecting(bowtie));
        EXPECT_TRUE(triangulate(bowtie, method).empty());
    }
    EXPECT_FALSE(selfIntersecting(regularPolygon(6, 1.0)));
    // A spike folding back over its own edge.
    EXPECT_TRUE(selfIntersecting(std::vector<glm::dvec2>{{0, 0}, {2, 0}, {1, 0}, {1, 1}}));
}

TEST(Triangulation, CollinearVerticesOnAnEdgeAreCovered) {
    // A square with extra vertices along its bottom edge: still the whole square.
    const std::vector<glm::dvec2> poly{{0, 0}, {1, 0}, {2, 0}, {3, 0}, {3, 3}, {0, 3}};
    EXPECT_NEAR(trianglesArea(poly, triangulate(poly, Triangulation::AdvancingFront)), 9.0, 1e-12);
    EXPECT_NEAR(trianglesArea(poly, triangulate(poly, Triangulation::BowyerWatson)), 9.0, 1e-12);
}

}  // namespace
}  // namespace pcvr::interaction
