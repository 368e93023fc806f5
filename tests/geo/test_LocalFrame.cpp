// Local east-north-up frames through PROJ: Z up for geocentric and geographic data, lengths kept,
// the inverse back to the CRS's own coordinates, boxes that hold their points.

#include "geo/LocalFrame.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace pcvr::geo {
namespace {

// WGS 84 geodetic to ECEF, written out here to check PROJ's frame against.
glm::dvec3 ecef(double lonDeg, double latDeg, double h) {
    const double a = 6378137.0, f = 1.0 / 298.257223563, e2 = f * (2.0 - f);
    const double lon = lonDeg * std::numbers::pi / 180.0, lat = latDeg * std::numbers::pi / 180.0;
    const double n = a / std::sqrt(1.0 - e2 * std::sin(lat) * std::sin(lat));
    return {(n + h) * std::cos(lat) * std::cos(lon), (n + h) * std::cos(lat) * std::sin(lon),
            (n * (1.0 - e2) + h) * std::sin(lat)};
}

Crs geoccs() {
    auto crs = parseCrs(
        "GEOCCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],"
        "PRIMEM[\"Greenwich\",0],UNIT[\"metre\",1]]");
    EXPECT_TRUE(crs);
    return crs ? *crs : Crs{};
}

TEST(LocalFrame, GeocentricDataIsViewedWithZUp) {
    const glm::dvec3 centre = ecef(7.0, 45.0, 300.0);
    auto frame = LocalFrame::about(geoccs(), centre);
    ASSERT_TRUE(frame) << frame.error().message();
    EXPECT_NEAR(frame->originDeg().x, 7.0, 1e-12);
    EXPECT_NEAR(frame->originDeg().y, 45.0, 1e-12);
    // The origin is on the ellipsoid below the centre: the centre is 300 m up.
    const glm::dvec3 c = frame->toLocal(centre);
    EXPECT_NEAR(c.x, 0.0, 1e-6);
    EXPECT_NEAR(c.y, 0.0, 1e-6);
    EXPECT_NEAR(c.z, 300.0, 1e-6);
    // 10 m up the normal is +z; a step north is +y, a step east +x.
    const glm::dvec3 up = frame->toLocal(ecef(7.0, 45.0, 310.0)) - c;
    EXPECT_NEAR(up.z, 10.0, 1e-6);
    EXPECT_NEAR(glm::length(glm::dvec2(up)), 0.0, 1e-6);
    const glm::dvec3 north = frame->toLocal(ecef(7.0, 45.0001, 300.0)) - c;
    EXPECT_GT(north.y, 11.0);
    EXPECT_NEAR(north.x, 0.0, 1e-6);
    const glm::dvec3 east = frame->toLocal(ecef(7.0001, 45.0, 300.0)) - c;
    EXPECT_GT(east.x, 7.8);
    EXPECT_NEAR(east.y, 0.0, 1e-3);

    // A rigid motion: distances are the ECEF ones; the inverse gives the ECEF point back.
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> d(-500.0, 500.0);
    for (int i = 0; i < 100; ++i) {
        const glm::dvec3 a = centre + glm::dvec3(d(rng), d(rng), d(rng));
        const glm::dvec3 b = centre + glm::dvec3(d(rng), d(rng), d(rng));
        EXPECT_NEAR(glm::distance(frame->toLocal(a), frame->toLocal(b)), glm::distance(a, b), 1e-7);
        const glm::dvec3 back = frame->toCrs(frame->toLocal(a));
        EXPECT_LT(glm::distance(back, a), 1e-6) << i;
    }
}

TEST(LocalFrame, GeographicDegreesBecomeMetres) {
    auto wgs84 = crsFromEpsg(4326);
    ASSERT_TRUE(wgs84);
    auto frame = LocalFrame::about(*wgs84, {7.0, 45.0, 100.0});
    ASSERT_TRUE(frame) << frame.error().message();
    // One thousandth of a degree at 45 degrees: 111.132 m of latitude, 78.847 m of longitude
    // (the WGS 84 meridian and parallel there).
    const glm::dvec3 o = frame->toLocal({7.0, 45.0, 0.0});
    EXPECT_NEAR(glm::length(o), 0.0, 1e-6);
    EXPECT_NEAR(frame->toLocal({7.0, 45.0005, 0.0}).y - frame->toLocal({7.0, 44.9995, 0.0}).y,
                111.132, 0.001);
    EXPECT_NEAR(frame->toLocal({7.0005, 45.0, 0.0}).x - frame->toLocal({6.9995, 45.0, 0.0}).x,
                78.847, 0.001);
    EXPECT_NEAR(frame->toLocal({7.0, 45.0, 123.0}).z, 123.0, 1e-6) << "heights stay heights";
    const glm::dvec3 p{7.01, 45.02, 250.0};
    const glm::dvec3 back = frame->toCrs(frame->toLocal(p));
    EXPECT_NEAR(back.x, p.x, 1e-11);
    EXPECT_NEAR(back.y, p.y, 1e-11);
    EXPECT_NEAR(back.z, p.z, 1e-6);
    // Beyond the pole: no position, flagged as infinite.
    EXPECT_TRUE(std::isinf(frame->toLocal({7.0, 95.0, 0.0}).x));
}

TEST(LocalFrame, AVerticalUnitInFeetIsApplied) {
    auto crs = parseCrs("EPSG:4269+6360");  // NAD83 with NAVD88 heights in US survey feet
    ASSERT_TRUE(crs) << crs.error().message();
    auto frame = LocalFrame::about(*crs, {-120.0, 44.0, 0.0});
    ASSERT_TRUE(frame);
    EXPECT_NEAR(frame->toLocal({-120.0, 44.0, 1000.0}).z, 1000.0 * 1200.0 / 3937.0, 1e-6);
    EXPECT_NEAR(frame->toCrs({0.0, 0.0, 1200.0}).z, 3937.0, 1e-6);
}

TEST(LocalFrame, BoxesHoldTheirPoints) {
    auto wgs84 = crsFromEpsg(4326);
    ASSERT_TRUE(wgs84);
    const Box3d box{{6.5, 44.5, -50.0}, {7.5, 45.5, 3000.0}};  // about 80 km by 110 km
    auto frame = LocalFrame::about(*wgs84, box.center());
    ASSERT_TRUE(frame);
    const Box3d local = frame->toLocal(box);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 2000; ++i) {
        const glm::dvec3 p = box.min + glm::dvec3(u(rng), u(rng), u(rng)) * box.size();
        ASSERT_TRUE(local.contains(frame->toLocal(p))) << i;
    }
    // Not much larger than the data: the ground falls about 360 m at the corners, 68 km from
    // the origin (d^2 / 2R).
    EXPECT_LT(local.size().z, 3050.0 + 400.0);
    EXPECT_LT(local.size().x, 80.0e3);

    auto geocentric = LocalFrame::about(geoccs(), ecef(7.0, 45.0, 0.0));
    ASSERT_TRUE(geocentric);
    const Box3d cube{ecef(7.0, 45.0, 0.0) - glm::dvec3(100.0),
                     ecef(7.0, 45.0, 0.0) + glm::dvec3(100.0)};
    const Box3d turned = geocentric->toLocal(cube);
    for (int i = 0; i < 200; ++i) {
        const glm::dvec3 p = cube.min + glm::dvec3(u(rng), u(rng), u(rng)) * cube.size();
        ASSERT_TRUE(turned.contains(geocentric->toLocal(p))) << i;
    }
    EXPECT_TRUE(frame->toLocal(Box3d{}).empty());
}

TEST(LocalFrame, CopiesAreIndependentAndEqual) {
    auto wgs84 = crsFromEpsg(4326);
    ASSERT_TRUE(wgs84);
    auto frame = LocalFrame::about(*wgs84, {7.0, 45.0, 0.0});
    ASSERT_TRUE(frame);
    const LocalFrame copy = *frame;
    EXPECT_EQ(copy.key(), frame->key());
    EXPECT_EQ(copy.toLocal({7.001, 45.001, 3.0}), frame->toLocal({7.001, 45.001, 3.0}));
    auto other = LocalFrame::about(*wgs84, {7.0, 45.5, 0.0});
    ASSERT_TRUE(other);
    EXPECT_NE(other->key(), frame->key());
}

TEST(LocalFrame, OnlyForGeographicAndGeocentricCrss) {
    auto utm = crsFromEpsg(32632);
    ASSERT_TRUE(utm);
    auto frame = LocalFrame::about(*utm, {500000.0, 5000000.0, 0.0});
    ASSERT_FALSE(frame);
    EXPECT_EQ(frame.error().kind, ErrorKind::BadInput);
}

}  // namespace
}  // namespace pcvr::geo
