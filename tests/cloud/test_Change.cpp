// Change between epochs (cloud/store/Change.h): exact against brute force, a moved box between
// two generated epochs, and the degenerate cases.

#include "cloud/scan/SyntheticScan.h"
#include "cloud/store/Change.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

using namespace pcvr;
using namespace pcvr::cloud;

namespace {

std::vector<std::uint8_t> bruteForce(const std::vector<glm::dvec3>& points,
                                     const std::vector<glm::dvec3>& other, double d) {
    std::vector<std::uint8_t> out(points.size(), 1);
    for (std::size_t i = 0; i < points.size(); ++i)
        for (const glm::dvec3& q : other) {
            const glm::dvec3 v = q - points[i];
            if (glm::dot(v, v) <= d * d) {
                out[i] = 0;
                break;
            }
        }
    return out;
}

std::vector<glm::dvec3> randomCloud(std::mt19937_64& rng, std::size_t n, const glm::dvec3& at,
                                    double size) {
    std::uniform_real_distribution<double> u(0.0, size);
    std::vector<glm::dvec3> out(n);
    for (glm::dvec3& p : out) p = at + glm::dvec3(u(rng), u(rng), u(rng));
    return out;
}

TEST(Change, ExactlyThePairsWithinTheDistanceAtAnyCoordinates) {
    std::mt19937_64 rng(7);
    // Far from the origin too (1e7 m): cells and distances are formed in double.
    for (const glm::dvec3 at :
         {glm::dvec3(0.0), glm::dvec3(-3.5, 2.0, -1.0), glm::dvec3(5e6, 1e7, 120.0)}) {
        for (const double d : {0.05, 0.1, 0.37, 2.0}) {
            const auto a = randomCloud(rng, 3000, at, 4.0);
            const auto b = randomCloud(rng, 2500, at, 4.0);
            auto got = changedAgainst(a, b, d);
            ASSERT_TRUE(got.ok()) << got.error().message();
            EXPECT_EQ(*got, bruteForce(a, b, d)) << at.x << " " << d;
            const std::size_t changed = std::count(got->begin(), got->end(), 1);
            if (d == 0.1) EXPECT_GT(changed, 100u);  // neither all nor none: a real test
            if (d == 0.1) EXPECT_LT(changed, a.size() - 100u);
        }
    }
    // The distance is closed: a neighbour exactly at it (exact in binary) keeps a point.
    const std::vector<glm::dvec3> p{{1000.25, 7.0, 3.0}};
    const std::vector<glm::dvec3> q{{1000.75, 7.0, 3.0}, {1000.25, 7.0, 4.25}};
    EXPECT_EQ(*changedAgainst(p, q, 0.5), (std::vector<std::uint8_t>{0}));
    EXPECT_EQ(*changedAgainst(p, q, std::nextafter(0.5, 0.0)), (std::vector<std::uint8_t>{1}));
    // Across a cell boundary in every axis: cells are a little over the distance wide.
    const std::vector<glm::dvec3> r{{1.0, 1.0, 1.0}};
    const std::vector<glm::dvec3> s{
        {1.0 + 0.3 / std::sqrt(3.0) - 1e-12, 1.0 + 0.3 / std::sqrt(3.0) - 1e-12,
         1.0 + 0.3 / std::sqrt(3.0) - 1e-12},
        {0.0, 0.0, 0.0}};
    EXPECT_EQ(*changedAgainst(r, s, 0.3), (std::vector<std::uint8_t>{0}));
}

/** The points of the five faces (not the floor) of the box [lo, lo + size] on a grid of step. */
std::vector<glm::dvec3> boxSurface(const glm::dvec3& lo, const glm::dvec3& size, double step) {
    std::vector<glm::dvec3> out;
    const auto face = [&](const glm::dvec3& origin, const glm::dvec3& u, const glm::dvec3& v) {
        const int nu = static_cast<int>(std::round(glm::length(u) / step));
        const int nv = static_cast<int>(std::round(glm::length(v) / step));
        for (int i = 0; i <= nu; ++i)
            for (int j = 0; j <= nv; ++j)
                out.push_back(origin + u * (double(i) / nu) + v * (double(j) / nv));
    };
    const glm::dvec3 x(size.x, 0, 0), y(0, size.y, 0), z(0, 0, size.z);
    face(lo + z, x, y);  // roof
    face(lo, x, z);
    face(lo + y, x, z);
    face(lo, y, z);
    face(lo + x, y, z);
    return out;
}

TEST(Change, AMovedBoxBetweenTwoGeneratedEpochsIsTaggedInBothAndNothingElse) {
    // One generated aerial scan (seed 3, fixed) scanned twice: its even pulses' points are the
    // first epoch, its odd ones the second, so each epoch samples the same surfaces at other
    // places. A box (6 x 6 x 4 m, 0.25 m grid) stands 2.5 m above everything in its footprint in
    // the first epoch, and 10 m east in the second (further than its width and the distance:
    // its two places are 4 m apart).
    ScanOptions o;
    o.kind = ScanKind::Aerial;
    o.points = 60000;
    o.seed = 3;
    o.threads = 1;
    auto scanner = SyntheticScanner::create(o);
    ASSERT_TRUE(scanner.ok());
    PointChunk all;
    all.reset(kScanAttributes);
    for (PointChunk part;;) {
        auto got = (*scanner)->next(part, 50000);
        ASSERT_TRUE(got.ok());
        if (*got == 0) break;
        all.append(part);
    }
    std::vector<glm::dvec3> a, b;
    for (std::size_t i = 0; i < all.size(); ++i) (i % 2 == 0 ? a : b).push_back(all.position[i]);
    const std::size_t scanA = a.size(), scanB = b.size();
    const Box3d bounds = (*scanner)->layout().bounds;
    const glm::dvec3 size(6.0, 6.0, 4.0);
    const auto standOn = [&](double x, double y) {
        // 2.5 m above the highest scan point within 3 m of the footprint.
        double top = -std::numeric_limits<double>::infinity();
        for (const glm::dvec3& p : all.position)
            if (p.x > x - 3 && p.x < x + size.x + 3 && p.y > y - 3 && p.y < y + size.y + 3)
                top = std::max(top, p.z);
        return glm::dvec3(x, y, top + 2.5);
    };
    const glm::dvec3 c = bounds.center();
    const auto boxA = boxSurface(standOn(c.x - 8, c.y), size, 0.25);
    const auto boxB = boxSurface(standOn(c.x + 2, c.y), size, 0.25);
    a.insert(a.end(), boxA.begin(), boxA.end());
    b.insert(b.end(), boxB.begin(), boxB.end());

    // 2 m: more than the gaps between the two samplings (16 points per m2 of ground; at 1 m,
    // 32 of the 60,000 scan points, lone echoes of canopy and walls, have no neighbour in the
    // other half), less than the box's lift and the gap between its two places.
    const double d = 2.0;
    auto inA = changedAgainst(a, b, d);
    auto inB = changedAgainst(b, a, d);
    ASSERT_TRUE(inA.ok() && inB.ok());
    const auto count = [](const std::vector<std::uint8_t>& f, std::size_t from, std::size_t to) {
        return static_cast<std::size_t>(std::count(f.begin() + from, f.begin() + to, 1));
    };
    EXPECT_EQ(count(*inA, 0, scanA), 0u) << "of " << scanA << " scan points";
    EXPECT_EQ(count(*inB, 0, scanB), 0u) << "of " << scanB << " scan points";
    EXPECT_EQ(count(*inA, scanA, a.size()), boxA.size());
    EXPECT_EQ(count(*inB, scanB, b.size()), boxB.size());
    // And exactly what brute force says (a subset: brute force is quadratic).
    const std::vector<glm::dvec3> some(a.begin() + scanA - 2000, a.end());
    EXPECT_EQ(*changedAgainst(some, b, d), bruteForce(some, b, d));

    // A lower threshold than the gaps between the samplings tags scan points too: the test
    // above is not one that nothing could fail.
    EXPECT_GT(count(*changedAgainst(a, b, 0.05), 0, scanA), scanA / 2);
}

TEST(Change, DegenerateEpochs) {
    std::mt19937_64 rng(11);
    const auto a = randomCloud(rng, 500, glm::dvec3(100.0), 3.0);
    const std::vector<glm::dvec3> none;
    // An empty other epoch: nothing is near, every point changed; no points: no flags.
    EXPECT_EQ(*changedAgainst(a, none, 0.1), std::vector<std::uint8_t>(a.size(), 1));
    EXPECT_TRUE(changedAgainst(none, a, 0.1)->empty());
    // Identical epochs: nothing changed, at any distance, 0 included.
    for (const double d : {0.0, 1e-6, 0.1, 10.0})
        EXPECT_EQ(*changedAgainst(a, a, d), std::vector<std::uint8_t>(a.size(), 0)) << d;
    // Distance 0: only the very same point; a point a rounding away is changed.
    std::vector<glm::dvec3> moved = a;
    moved[3].x = std::nextafter(moved[3].x, 1e9);
    std::vector<std::uint8_t> only3(a.size(), 0);
    only3[3] = 1;
    EXPECT_EQ(*changedAgainst(a, moved, 0.0), only3);
    // Non-finite points: changed themselves, nobody's neighbour.
    std::vector<glm::dvec3> odd = a;
    odd[0] = glm::dvec3(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0);
    std::vector<std::uint8_t> only0(a.size(), 0);
    only0[0] = 1;
    EXPECT_EQ(*changedAgainst(odd, a, 0.1), only0);
    EXPECT_EQ(*changedAgainst(a, odd, 0.0), only0);
    // Distances that cannot be used.
    for (const double d : {-0.1, std::numeric_limits<double>::infinity(),
                           std::numeric_limits<double>::quiet_NaN()}) {
        auto bad = changedAgainst(a, a, d);
        ASSERT_FALSE(bad.ok());
        EXPECT_EQ(bad.error().kind, ErrorKind::BadInput);
    }
    // Too fine for the extent (more than 2^30 cells across) or for coordinates this large.
    const std::vector<glm::dvec3> far{{0.0, 0.0, 0.0}, {1e7, 0.0, 0.0}};
    EXPECT_FALSE(changedAgainst(far, far, 1e-4).ok());
    EXPECT_TRUE(changedAgainst(far, far, 0.1).ok());
}

}  // namespace
