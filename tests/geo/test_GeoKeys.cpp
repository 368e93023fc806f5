// GeoTIFF keys decoded into CRSs that PROJ builds: EPSG codes alone, user-defined projections and
// units, vertical keys, and malformed directories.

#include "geo/GeoKeys.h"

#include "geo/Crs.h"

#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <vector>

namespace pcvr::geo {
namespace {

constexpr double kUsFoot = 1200.0 / 3937.0;

std::vector<unsigned char> keyDirectory(const std::vector<std::array<std::uint16_t, 4>>& keys) {
    std::vector<std::uint16_t> words = {1, 1, 0, static_cast<std::uint16_t>(keys.size())};
    for (const auto& k : keys) words.insert(words.end(), k.begin(), k.end());
    std::vector<unsigned char> bytes(words.size() * 2);
    std::memcpy(bytes.data(), words.data(), bytes.size());
    return bytes;
}

std::vector<unsigned char> doubleParams(const std::vector<double>& values) {
    std::vector<unsigned char> bytes(values.size() * 8);
    std::memcpy(bytes.data(), values.data(), bytes.size());
    return bytes;
}

/** The keys' CRS as its WKT says it: parsed again, of the same kind and units. */
void expectWktSays(const Crs& crs, double horizontal, double vertical, bool compound) {
    ASSERT_FALSE(crs.wkt.empty()) << crs.name;
    auto again = parseCrs(crs.wkt);
    ASSERT_TRUE(again) << again.error().message() << "\n" << crs.wkt;
    EXPECT_EQ(again->kind, crs.kind) << crs.wkt;
    EXPECT_NEAR(again->horizontal.toSi, horizontal, 1e-15) << crs.wkt;
    EXPECT_NEAR(again->vertical.toSi, vertical, 1e-15) << crs.wkt;
    EXPECT_EQ(again->compound, compound) << crs.wkt;
    if (!crs.name.empty()) EXPECT_EQ(again->name, crs.name);
}

TEST(GeoKeys, EpsgCodesAlone) {
    auto utm = crsFromGeoKeys(keyDirectory({{1024, 0, 1, 1}, {3072, 0, 1, 32632}}), {}, "");
    ASSERT_TRUE(utm) << utm.error().message();
    EXPECT_EQ(utm->name, "WGS 84 / UTM zone 32N");
    EXPECT_EQ(utm->epsg, 32632);
    EXPECT_EQ(utm->kind, CrsKind::Projected);
    EXPECT_EQ(utm->horizontal.toSi, 1.0);
    EXPECT_TRUE(utm->verticalAssumed);
    expectWktSays(*utm, 1.0, 1.0, false);

    // A State Plane CRS PROJ knows in feet, by its code alone (no unit keys).
    auto oregon = crsFromGeoKeys(keyDirectory({{1024, 0, 1, 1}, {3072, 0, 1, 2992}}), {}, "");
    ASSERT_TRUE(oregon);
    EXPECT_EQ(oregon->horizontal.name, "foot");

    auto geographic = crsFromGeoKeys(keyDirectory({{1024, 0, 1, 2}, {2048, 0, 1, 4326}}), {}, "");
    ASSERT_TRUE(geographic);
    EXPECT_EQ(geographic->kind, CrsKind::Geographic);
    EXPECT_EQ(geographic->horizontal.name, "degree");
    EXPECT_EQ(geographic->vertical.toSi, 1.0);
    expectWktSays(*geographic, geographic->horizontal.toSi, 1.0, false);

    auto geocentric = crsFromGeoKeys(keyDirectory({{1024, 0, 1, 3}, {2048, 0, 1, 4978}}), {}, "");
    ASSERT_TRUE(geocentric) << geocentric.error().message();
    EXPECT_EQ(geocentric->kind, CrsKind::Geocentric);
    // A geocentric model with no code: WGS 84's ellipsoid in metres.
    auto bare = crsFromGeoKeys(keyDirectory({{1024, 0, 1, 3}}), {}, "");
    ASSERT_TRUE(bare) << bare.error().message();
    EXPECT_EQ(bare->kind, CrsKind::Geocentric);
    EXPECT_EQ(bare->ellipsoid->semiMajorM, 6378137.0);
}

TEST(GeoKeys, VerticalKeys) {
    // A vertical CRS code: a compound CRS (UTM metres + NAVD88 height in metres).
    auto compound = crsFromGeoKeys(
        keyDirectory({{1024, 0, 1, 1}, {3072, 0, 1, 32610}, {4096, 0, 1, 5703}}), {}, "");
    ASSERT_TRUE(compound) << compound.error().message();
    EXPECT_TRUE(compound->compound);
    EXPECT_EQ(compound->verticalEpsg, 5703);
    EXPECT_EQ(compound->vertical.toSi, 1.0);
    EXPECT_FALSE(compound->verticalAssumed);
    expectWktSays(*compound, 1.0, 1.0, true);
    // A vertical unit key alone: heights in feet over metres.
    auto feet = crsFromGeoKeys(
        keyDirectory({{1024, 0, 1, 1}, {3072, 0, 1, 32610}, {4099, 0, 1, 9002}}), {}, "");
    ASSERT_TRUE(feet);
    EXPECT_EQ(feet->horizontal.toSi, 1.0);
    EXPECT_EQ(feet->vertical.name, "foot");
    EXPECT_DOUBLE_EQ(feet->vertical.toSi, 0.3048);
    EXPECT_FALSE(feet->verticalAssumed);
    // WKT states heights in feet only through a vertical CRS (of an unknown datum).
    expectWktSays(*feet, 1.0, 0.3048, true);
}

TEST(GeoKeys, UnitKeysOverTheCodesUnits) {
    // mvk-thin.las: EPSG:26995 (metres) with ProjLinearUnits US survey foot, as GeoTIFF allows.
    auto crs = crsFromGeoKeys(keyDirectory({{1024, 0, 1, 1},
                                            {3072, 0, 1, 26995},
                                            {3073, 34737, 12, 0},
                                            {3076, 0, 1, 9003},
                                            {4099, 0, 1, 9003}}),
                              {}, "Mississippi|");
    ASSERT_TRUE(crs);
    EXPECT_EQ(crs->name, "Mississippi");
    EXPECT_EQ(crs->epsg, 26995);
    EXPECT_EQ(crs->horizontal.name, "US survey foot");
    EXPECT_NEAR(crs->horizontal.toSi, kUsFoot, 1e-15);
    EXPECT_NEAR(crs->vertical.toSi, kUsFoot, 1e-15);
    // Its WKT is in the keys' feet, not EPSG:26995's metres: the file's coordinates are feet.
    expectWktSays(*crs, kUsFoot, kUsFoot, true);
    // A user-defined unit through ProjLinearUnitSizeGeoKey.
    auto user =
        crsFromGeoKeys(keyDirectory({{1024, 0, 1, 1}, {3076, 0, 1, 32767}, {3077, 34736, 1, 0}}),
                       doubleParams({0.201168}), "");
    ASSERT_TRUE(user);
    EXPECT_EQ(user->horizontal.toSi, 0.201168);
}

TEST(GeoKeys, AUserDefinedProjectionIsBuiltByProj) {
    // The autzen files' keys: Lambert conformal conic (2SP) on GRS 1980, in international feet.
    const std::vector<double> doubles = {41.75, -120.5,        43.0,      45.5, 1312335.958005249,
                                         0.0,   298.257222101, 6378137.0, 0.0};
    auto crs = crsFromGeoKeys(keyDirectory({{1024, 0, 1, 1},
                                            {2048, 0, 1, 32767},
                                            {2054, 0, 1, 9102},
                                            {2057, 34736, 1, 7},
                                            {2059, 34736, 1, 6},
                                            {3072, 0, 1, 32767},
                                            {3075, 0, 1, 8},
                                            {3076, 0, 1, 9002},
                                            {3078, 34736, 1, 2},
                                            {3079, 34736, 1, 3},
                                            {3084, 34736, 1, 1},
                                            {3085, 34736, 1, 0},
                                            {3086, 34736, 1, 4},
                                            {3087, 34736, 1, 5}}),
                              doubleParams(doubles), "");
    ASSERT_TRUE(crs) << crs.error().message();
    EXPECT_EQ(crs->kind, CrsKind::Projected);
    EXPECT_EQ(crs->horizontal.name, "foot");
    ASSERT_TRUE(crs->ellipsoid);
    EXPECT_DOUBLE_EQ(crs->ellipsoid->inverseFlattening, 298.257222101);
    expectWktSays(*crs, 0.3048, 0.3048, false);
    // A method not decoded (polyconic, 21): its units only.
    auto other = crsFromGeoKeys(
        keyDirectory({{1024, 0, 1, 1}, {3072, 0, 1, 32767}, {3075, 0, 1, 21}, {3076, 0, 1, 9002}}),
        {}, "");
    ASSERT_TRUE(other);
    EXPECT_DOUBLE_EQ(other->horizontal.toSi, 0.3048);
    EXPECT_TRUE(other->wkt.empty()) << "no WKT can state a projection of unknown parameters";
}

TEST(GeoKeys, MalformedDirectories) {
    EXPECT_FALSE(crsFromGeoKeys({}, {}, ""));
    EXPECT_FALSE(crsFromGeoKeys(keyDirectory({{1025, 0, 1, 1}}), {}, "")) << "names no CRS";
    EXPECT_FALSE(crsFromGeoKeys(keyDirectory({{1024, 0, 1, 7}}), {}, "")) << "model type 7";
    auto unknown = crsFromGeoKeys(keyDirectory({{1024, 0, 1, 1}, {3072, 0, 1, 1}}), {}, "");
    ASSERT_FALSE(unknown) << "EPSG:1 is no CRS";
    EXPECT_EQ(unknown.error().kind, ErrorKind::BadInput);
    // Truncated directories, offsets past the parameters: no crash, what can be read is used.
    std::vector<unsigned char> cut = keyDirectory({{1024, 0, 1, 1}, {3076, 0, 1, 9002}});
    cut.resize(cut.size() - 8);
    auto partial = crsFromGeoKeys(cut, {}, "");
    ASSERT_TRUE(partial);
    EXPECT_EQ(partial->horizontal.toSi, 0.0);
    auto offsets = crsFromGeoKeys(
        keyDirectory(
            {{1024, 0, 1, 1}, {3073, 34737, 40, 900}, {3076, 0, 1, 32767}, {3077, 34736, 1, 77}}),
        doubleParams({1.0}), "short|");
    ASSERT_TRUE(offsets);
    EXPECT_TRUE(offsets->name.empty());
    EXPECT_EQ(offsets->horizontal.toSi, 0.0);
}

}  // namespace
}  // namespace pcvr::geo
