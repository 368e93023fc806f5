// The pick pass: an orthographic depth-only look down a ray finds a known plane of points from
// 1 m and from 500 m within the point spacing, at georeferenced coordinates; nothing hit is
// nothing.

#include "render/PointPick.h"

#include "cloud/io/LasWriter.h"
#include "cloud/store/StoreBuilder.h"
#include "render/StereoRenderer.h"
#include "render/StoreClouds.h"
#include "tests/render/GlTest.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>

namespace pcvr::render {
namespace {

using test::GlTest;

constexpr double kSpacingM = 0.05;

/** A 1 m x 1 m patch of points, kSpacingM apart, in the plane through centre spanned by u, v. */
std::vector<glm::dvec3> patch(const glm::dvec3& centre, const glm::dvec3& u, const glm::dvec3& v) {
    std::vector<glm::dvec3> pts;
    for (int i = -10; i <= 10; ++i)
        for (int j = -10; j <= 10; ++j)
            pts.push_back(centre + (i * kSpacingM) * u + (j * kSpacingM) * v);
    return pts;
}

class PointPickTest : public GlTest {
  protected:
    void SetUp() override {
        GlTest::SetUp();
        auto r = StereoRenderer::create(RenderSettings{});
        ASSERT_TRUE(r.ok()) << r.error().message();
        renderer = std::move(r).value();
        auto p = PointPick::create();
        ASSERT_TRUE(p.ok()) << p.error().message();
        pick = std::move(p).value();
    }
    void TearDown() override {
        pick.reset();
        renderer.reset();
        GlTest::TearDown();
    }
    std::optional<glm::dvec3> pickAlong(const glm::dvec3& from, const glm::dvec3& to,
                                        double maxDistanceM = 1000.0) {
        PickQuery q{Ray{from, glm::normalize(to - from)}, 0.02, maxDistanceM};
        return pick->pick(q, renderer->gpuClouds());
    }

    std::unique_ptr<StereoRenderer> renderer;
    std::unique_ptr<PointPick> pick;
};

const glm::dvec3 kCentre(5e6 + 0.3, 5e6 - 0.7, 210.0);

TEST_F(PointPickTest, FindsALevelPlaneFromOneAndFiveHundredMetres) {
    renderer->addCloud(test::solidCloud(patch(kCentre, {1, 0, 0}, {0, 1, 0}), {255, 255, 255}), 8);
    const glm::dvec3 target = kCentre + glm::dvec3(0.12, -0.21, 0.0);
    for (double distance : {1.0, 500.0}) {
        for (const glm::dvec3& from : {target + glm::dvec3(0, 0, distance),
                                       target + distance * glm::normalize(glm::dvec3(1, 1, 1))}) {
            const auto hit = pickAlong(from, target);
            ASSERT_TRUE(hit) << distance;
            EXPECT_LT(std::abs(hit->z - kCentre.z), kSpacingM) << distance;
            EXPECT_LT(glm::length(*hit - target), kSpacingM) << distance;
            // Straight down every splat is at the plane's depth: only float depth is left.
            if (from.x == target.x) {
                EXPECT_LT(glm::length(*hit - target), 1e-3) << distance;
            }
        }
    }
    EXPECT_GT(pick->lastMs(), 0.0);
}

TEST_F(PointPickTest, FindsATiltedPlaneAndTheNearerOfTwo) {
    const glm::dvec3 u = glm::normalize(glm::dvec3(1, 0, 1));
    renderer->addCloud(test::solidCloud(patch(kCentre, u, {0, 1, 0}), {255, 255, 255}), 8);
    // A second patch 2 m behind the first along the ray: hidden.
    renderer->addCloud(
        test::solidCloud(patch(kCentre - glm::dvec3(0, 0, 2), {1, 0, 0}, {0, 1, 0}), {9, 9, 9}), 8);
    const glm::dvec3 normal = glm::cross(u, glm::dvec3(0, 1, 0));
    for (double distance : {1.0, 500.0}) {
        const auto hit = pickAlong(kCentre + glm::dvec3(0.05, 0.1, distance),
                                   kCentre + glm::dvec3(0.05, 0.1, 0));
        ASSERT_TRUE(hit) << distance;
        EXPECT_LT(std::abs(glm::dot(*hit - kCentre, normal)), kSpacingM) << distance;
        EXPECT_GT(hit->z, kCentre.z - 0.5);
    }
}

TEST_F(PointPickTest, NothingHitIsNothing) {
    renderer->addCloud(test::solidCloud(patch(kCentre, {1, 0, 0}, {0, 1, 0}), {255, 255, 255}), 8);
    // Away from the points, past the patch's side, and short of it.
    EXPECT_FALSE(pickAlong(kCentre + glm::dvec3(0, 0, 1), kCentre + glm::dvec3(0, 0, 2)));
    EXPECT_FALSE(pickAlong(kCentre + glm::dvec3(3, 0, 10), kCentre + glm::dvec3(3, 0, 0)));
    EXPECT_FALSE(pickAlong(kCentre + glm::dvec3(0, 0, 10), kCentre, 9.0));
    EXPECT_TRUE(pickAlong(kCentre + glm::dvec3(0, 0, 10), kCentre, 11.0));
    // No clouds at all.
    PickQuery q{Ray{kCentre + glm::dvec3(0, 0, 1), {0, 0, -1}}, 0.02, 100.0};
    EXPECT_FALSE(pick->pick(q, {}));
}

}  // namespace
}  // namespace pcvr::render

// Scan-point picks (PointPick::pickPoint, nearestScanPoint): the held-out shape of issue 24, a
// 12 x 12 m plane of points on a 4 cm grid, picked at grazing angles (10 to 30 degrees) from 2 to
// 20 m, at 5e6 m and at the origin, with the windows of rig scales 0.01, 1 and 100. Each pick is
// one of the plane's points, exactly, within a spacing of where the ray meets the plane, and a
// distance between two picks is within a spacing of the true one.

namespace pcvr::render {
namespace {

constexpr double kGridM = 0.04;
constexpr int kHalfCells = 150;  // 301 x 301 points: 12 m across

std::vector<glm::dvec3> gridPlane(const glm::dvec3& centre) {
    std::vector<glm::dvec3> pts;
    for (int i = -kHalfCells; i <= kHalfCells; ++i)
        for (int j = -kHalfCells; j <= kHalfCells; ++j)
            pts.push_back(centre + glm::dvec3(i * kGridM, j * kGridM, 0.0));
    return pts;
}

/** A pick: the ray from `distance` away meeting the plane at target, `grazingDeg` above it,
 *  heading `azimuthDeg` from +x; the window of a rig at `scale` (the tools' 1 cm and 1000 m). */
PickQuery grazing(const glm::dvec3& target, double distance, double grazingDeg, double azimuthDeg,
                  double scale) {
    const double g = grazingDeg * std::numbers::pi / 180.0;
    const double a = azimuthDeg * std::numbers::pi / 180.0;
    const glm::dvec3 dir(std::cos(g) * std::cos(a), std::cos(g) * std::sin(a), -std::sin(g));
    return PickQuery{Ray{target - distance * dir, dir}, 0.01 * scale, 1000.0 * scale};
}

/** The cases: per scale, distances within its reach, three angles, azimuths across the grid's
 *  axes and diagonal, targets on and between grid points. */
struct Case {
    PickQuery query;
    glm::dvec3 target;
    glm::dvec3 pairTarget;  ///< 3 m from target: the other end of a distance
    PickQuery pairQuery;
    std::string name;
    /** Both targets are grid points: the distance between them is one the plane holds, so a
     *  pick's within a spacing; between grid points even the nearest points to the targets may
     *  be up to a spacing's diagonal off the distance. */
    bool onGrid = false;
    double distanceTolerance() const { return onGrid ? kGridM : std::sqrt(2.0) * kGridM; }
};

std::vector<Case> cases(const glm::dvec3& centre) {
    std::vector<Case> out;
    std::uint32_t seed = 12345u;
    const auto uniform = [&] {
        seed = seed * 1664525u + 1013904223u;
        return (seed >> 8) / 16777216.0;
    };
    for (const double scale : {0.01, 1.0, 100.0})
        for (const double distance : {2.0, 5.0, 20.0}) {
            if (distance > 1000.0 * scale) continue;
            for (const double angle : {10.0, 20.0, 30.0})
                for (const double azimuth : {0.0, 17.0, 45.0, 200.0}) {
                    // Both ends on grid points 3 m apart (half the cases), or anywhere.
                    const bool onGrid = out.size() % 2 == 0;
                    const auto cell = [&] {
                        return std::round((uniform() * 6.0 - 3.0) / kGridM) * kGridM;
                    };
                    glm::dvec3 t = centre + glm::dvec3(cell(), cell(), 0.0);
                    glm::dvec3 other = t + glm::dvec3(0.0, 3.0, 0.0);
                    if (out.size() % 4 == 2) other = t + glm::dvec3(1.8, 2.4, 0.0);
                    if (!onGrid) {
                        const double turn = uniform() * 2.0 * std::numbers::pi;
                        t += glm::dvec3(uniform() * kGridM, uniform() * kGridM, 0.0);
                        other = t + 3.0 * glm::dvec3(std::cos(turn), std::sin(turn), 0.0);
                    }
                    Case c{grazing(t, distance, angle, azimuth, scale),
                           t,
                           other,
                           grazing(other, std::min(1000.0 * scale, distance * 1.3), angle + 3.0,
                                   azimuth + 30.0, scale),
                           "scale " + std::to_string(scale) + ", " + std::to_string(distance) +
                               " m, " + std::to_string(angle) + " deg, azimuth " +
                               std::to_string(azimuth),
                           onGrid};
                    out.push_back(c);
                }
        }
    return out;
}

std::vector<PickPoint> asCandidates(const std::vector<glm::dvec3>& pts, double spacing) {
    std::vector<PickPoint> out;
    for (const glm::dvec3& p : pts) out.push_back({p, spacing});
    return out;
}

/** Whether p is exactly one of pts (bit for bit). */
bool isOneOf(const glm::dvec3& p, const std::vector<glm::dvec3>& pts) {
    return std::any_of(pts.begin(), pts.end(), [&](const glm::dvec3& q) { return q == p; });
}

/** The rule over every point of the plane, checked case by case; the worst errors reported. */
void expectScanPointPicks(const glm::dvec3& centre) {
    const std::vector<glm::dvec3> plane = gridPlane(centre);
    const std::vector<PickPoint> all = asCandidates(plane, kGridM);
    double worstPoint = 0.0, worstDistance = 0.0;
    for (const Case& c : cases(centre)) {
        const auto a = nearestScanPoint(c.query, all);
        const auto b = nearestScanPoint(c.pairQuery, all);
        ASSERT_TRUE(a && b) << c.name;
        EXPECT_TRUE(isOneOf(a->position, plane)) << c.name;
        EXPECT_TRUE(isOneOf(b->position, plane)) << c.name;
        const double errA = glm::length(a->position - c.target);
        const double errB = glm::length(b->position - c.pairTarget);
        EXPECT_LE(errA, kGridM) << c.name;
        EXPECT_LE(errB, kGridM) << c.name;
        const double distanceError =
            std::abs(glm::length(a->position - b->position) - glm::length(c.pairTarget - c.target));
        EXPECT_LE(distanceError, c.distanceTolerance()) << c.name;
        // Aimed at a grid point, the pick is that point.
        if (isOneOf(c.target, plane)) EXPECT_EQ(a->position, c.target) << c.name;
        worstPoint = std::max({worstPoint, errA, errB});
        if (c.onGrid) worstDistance = std::max(worstDistance, distanceError);
    }
    std::cout << "scan-point picks at " << centre.x << ": worst point " << worstPoint
              << " m, worst distance between grid points " << worstDistance << " m (spacing "
              << kGridM << ")\n";
}

TEST(NearestScanPoint, PicksPlanePointsAtGrazingAnglesAtEveryScale) {
    expectScanPointPicks(glm::dvec3(5e6, 5e6, 100.0));
    expectScanPointPicks(glm::dvec3(0.0));
}

TEST(NearestScanPoint, TakesTheFrontSurfaceAndTiesAlike) {
    const glm::dvec3 c(5e6, 5e6, 100.0);
    std::vector<PickPoint> pts;
    // A sheet of points 1 m above a plane: the sheet answers, whatever is nearer the axis below.
    for (int i = -5; i <= 5; ++i)
        for (int j = -5; j <= 5; ++j) {
            pts.push_back({c + glm::dvec3(i * 0.05 + 0.021, j * 0.05, 1.0), 0.05});
            pts.push_back({c + glm::dvec3(i * 0.05, j * 0.05, 0.0), 0.05});
        }
    const PickQuery down{Ray{c + glm::dvec3(0, 0, 5), {0, 0, -1}}, 0.01, 100.0};
    const auto hit = nearestScanPoint(down, pts);
    ASSERT_TRUE(hit);
    EXPECT_EQ(hit->position, c + glm::dvec3(0.021, 0.0, 1.0));
    // Two points equally near the axis and along the ray: the smaller x, in either order.
    const std::vector<PickPoint> tie{{c + glm::dvec3(0.01, 0, 0), 0.05},
                                     {c + glm::dvec3(-0.01, 0, 0), 0.05}};
    const std::vector<PickPoint> reversed{tie[1], tie[0]};
    EXPECT_EQ(nearestScanPoint(down, tie)->position, c + glm::dvec3(-0.01, 0, 0));
    EXPECT_EQ(nearestScanPoint(down, reversed)->position, c + glm::dvec3(-0.01, 0, 0));
    // Nothing in the window (beyond a spacing of the axis, behind the origin, past the reach).
    const std::vector<PickPoint> far{{c + glm::dvec3(0.06, 0, 0), 0.05},
                                     {c + glm::dvec3(0, 0, 6), 0.05}};
    EXPECT_FALSE(nearestScanPoint(down, far));
    EXPECT_FALSE(nearestScanPoint(PickQuery{down.rayWorld, 0.01, 3.9}, pts));
    EXPECT_FALSE(nearestScanPoint(down, {}));
}

using ScanPickTest = PointPickTest;

TEST_F(ScanPickTest, PlainCloudsAnswerWithTheirLoadedCoordinates) {
    for (const glm::dvec3 centre : {glm::dvec3(5e6, 5e6, 100.0), glm::dvec3(0.0)}) {
        renderer = StereoRenderer::create(RenderSettings{}).value();
        const std::vector<glm::dvec3> plane = gridPlane(centre);
        renderer->addCloud(test::solidCloud(plane, {200, 200, 200}), 8);
        const std::vector<const GpuCloud*> clouds = renderer->gpuClouds();
        const std::span<const glm::dvec3> positions[1] = {plane};
        const std::vector<PickPoint> all = asCandidates(plane, clouds[0]->spacingM);
        for (const Case& c : cases(centre)) {
            const auto gpu = pick->pickPoint(c.query, clouds, positions);
            ASSERT_TRUE(gpu) << c.name;
            // The index pass lists every point the rule's window holds: the same answer as
            // the rule over every point of the plane.
            const auto cpu = nearestScanPoint(c.query, all);
            ASSERT_TRUE(cpu) << c.name;
            EXPECT_EQ(gpu->position, cpu->position) << c.name;
            EXPECT_LE(glm::length(gpu->position - c.target), kGridM) << c.name;
        }
        EXPECT_GT(pick->lastMs(), 0.0);
        // Past the plane's edge, nothing.
        EXPECT_FALSE(pick->pickPoint(
            grazing(centre + glm::dvec3(7.0, 0.0, 0.0), 5.0, 20.0, 0.0, 1.0), clouds, positions));
    }
}

TEST_F(ScanPickTest, StoresAnswerWithTheirStoredCoordinates) {
    for (const glm::dvec3 centre : {glm::dvec3(5e6, 5e6, 100.0), glm::dvec3(0.0)}) {
        // The plane through a LAS file (0.1 mm steps about its centre) into a store of small
        // nodes, so that picks meet several levels.
        const auto dir = pcvr::test::scratchDir("scan_pick_store");
        const auto las = dir / (centre.x > 0.0 ? "plane_far.las" : "plane_origin.las");
        const auto storeFile = dir / (centre.x > 0.0 ? "plane_far.pcvr" : "plane_origin.pcvr");
        {
            cloud::LasWriteOptions o;
            o.scale = glm::dvec3(1e-4);
            o.offset = centre;
            auto writer = cloud::LasWriter::create(las, o);
            ASSERT_TRUE(writer.ok()) << writer.error().message();
            ASSERT_TRUE((*writer)->write(test::solidCloud(gridPlane(centre), {9, 9, 9})).ok());
            ASSERT_TRUE((*writer)->close().ok());
        }
        cloud::BuildOptions build;
        build.nodePoints = 4096;
        const std::filesystem::path inputs[1] = {las};
        ASSERT_TRUE(cloud::buildStore(inputs, storeFile, build).ok());
        auto store = cloud::Store::open(storeFile);
        ASSERT_TRUE(store.ok()) << store.error().message();
        // Every stored point, as the store gives it.
        std::vector<glm::dvec3> stored;
        for (std::uint32_t n = 0; n < (*store)->nodes().size(); ++n) {
            auto node = (*store)->readNode(n);
            ASSERT_TRUE(node.ok());
            for (std::size_t i = 0; i < node->size(); ++i) stored.push_back(node->position(i));
        }
        ASSERT_EQ(stored.size(), gridPlane(centre).size());
        std::vector<std::unique_ptr<cloud::LodSource>> stores;
        stores.push_back(std::move(store).value());
        StoreCloudsSettings settings;
        settings.synchronous = true;
        settings.budgetPoints = 20'000;
        auto clouds = StoreClouds::create(std::move(stores), settings);
        ASSERT_TRUE(clouds.ok()) << clouds.error().message();
        double worst = 0.0;
        for (const Case& c : cases(centre)) {
            std::optional<PickPoint> hits[2];
            for (int k = 0; k < 2; ++k) {
                const PickQuery& q = k == 0 ? c.query : c.pairQuery;
                auto points = (*clouds)->pickPoints(q);
                ASSERT_TRUE(points.ok()) << points.error().message();
                hits[k] = pick->pickPoint(q, {}, {}, *points);
                ASSERT_TRUE(hits[k]) << c.name;
                EXPECT_TRUE(isOneOf(hits[k]->position, stored)) << c.name;
            }
            EXPECT_LE(glm::length(hits[0]->position - c.target), kGridM) << c.name;
            const double distanceError =
                std::abs(glm::length(hits[0]->position - hits[1]->position) -
                         glm::length(c.pairTarget - c.target));
            EXPECT_LE(distanceError, c.distanceTolerance()) << c.name;
            if (c.onGrid) worst = std::max(worst, distanceError);
        }
        std::cout << "store scan-point picks at " << centre.x
                  << ": worst distance between grid points " << worst << " m\n";
    }
}

}  // namespace
}  // namespace pcvr::render
