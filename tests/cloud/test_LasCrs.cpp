// Linear units and CRS names of LAS files: the shared files (their GeoTIFF keys and WKT, read
// independently with a short Python script; SOURCES.md says which are in feet) and WKT/GeoTIFF
// written here, including malformed records.

#include "cloud/io/Reader.h"
#include "cloud/io/detail/LasCrs.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <vector>

namespace pcvr::cloud {
namespace {

constexpr double kUsFoot = 1200.0 / 3937.0;

CloudHeader headerOf(const char* file) {
    auto reader = openReader(test::sharedData(file));
    EXPECT_TRUE(reader) << (reader ? "" : reader.error().message());
    return reader ? (*reader)->header() : CloudHeader{};
}

TEST(LasCrs, UnitsOfTheSharedFiles) {
    struct Case {
        const char* file;
        const char* name;
        std::optional<double> horizontal;
        std::optional<double> vertical;
        bool assumed;
        bool geographic;
    };
    const Case cases[] = {
        // GeoTIFF keys and WKT (international feet, no vertical unit).
        {"las/autzen_trim.las", "NAD_1983_HARN_Lambert_Conformal_Conic", 0.3048, 0.3048, true,
         false},
        {"las/autzen_trim_7.las", "NAD_1983_HARN_Lambert_Conformal_Conic", 0.3048, 0.3048, true,
         false},
        // WKT with a vertical CRS nested in the projected one, its unit "US survey foot" given the
        // factor 1.0: the name wins.
        {"las/test1_4.las", "NAD83(HARN) / New Mexico Central (ftUS)", kUsFoot, kUsFoot, false,
         false},
        // GeoTIFF only: ProjLinearUnits and VerticalUnits 9003 (US survey foot).
        {"las/mvk-thin.las", "NAD_1983_StatePlane_Mississippi_West_FIPS_2302_Feet", kUsFoot,
         kUsFoot, false, false},
        // Geographic: degrees, heights assumed in metres.
        {"las/epsg_4326.las", "WGS 84", std::nullopt, 1.0, true, true},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.file);
        const CloudHeader h = headerOf(c.file);
        EXPECT_TRUE(h.crs);
        EXPECT_EQ(h.crsName, c.name);
        ASSERT_TRUE(h.units.has_value());
        EXPECT_EQ(h.units->horizontalM.has_value(), c.horizontal.has_value());
        if (c.horizontal && h.units->horizontalM) {
            EXPECT_DOUBLE_EQ(*h.units->horizontalM, *c.horizontal);
        }
        ASSERT_EQ(h.units->verticalM.has_value(), c.vertical.has_value());
        if (c.vertical) {
            EXPECT_DOUBLE_EQ(*h.units->verticalM, *c.vertical);
        }
        EXPECT_EQ(h.units->verticalAssumed, c.assumed);
        EXPECT_EQ(h.units->geographic, c.geographic);
    }
    EXPECT_EQ(headerOf("las/epsg_4326.las").units->horizontalName, "degree");
    EXPECT_EQ(headerOf("las/mvk-thin.las").units->horizontalName, "US survey foot");
    const CloudHeader none = headerOf("las/1.2-with-color.las");
    EXPECT_FALSE(none.crs);
    EXPECT_TRUE(none.crsName.empty());
    EXPECT_FALSE(none.units.has_value());
}

TEST(LasCrs, WktCompoundAndWkt2) {
    auto compound = detail::crsFromWkt(
        "COMPD_CS[\"ETRS89 / UTM 32N + DHHN2016\",PROJCS[\"ETRS89 / UTM zone 32N\","
        "GEOGCS[\"ETRS89\",UNIT[\"degree\",0.0174532925199433]],UNIT[\"metre\",1]],"
        "VERT_CS[\"DHHN2016 height\",VERT_DATUM[\"x\",2005],UNIT[\"metre\",1]]]");
    ASSERT_TRUE(compound);
    EXPECT_EQ(compound->name, "ETRS89 / UTM 32N + DHHN2016");
    EXPECT_EQ(compound->units.horizontalM, 1.0);
    EXPECT_EQ(compound->units.verticalM, 1.0);
    EXPECT_FALSE(compound->units.verticalAssumed);

    auto wkt2 = detail::crsFromWkt(
        "PROJCRS[\"NAD83 / Texas Central (ftUS)\",BASEGEOGCRS[\"NAD83\",ANGLEUNIT[\"degree\","
        "0.0174532925199433]],CONVERSION[\"x\",METHOD[\"LCC\"]],CS[Cartesian,2],"
        "AXIS[\"easting (X)\",east,LENGTHUNIT[\"US survey foot\",0.304800609601219]],"
        "AXIS[\"northing (Y)\",north,LENGTHUNIT[\"US survey foot\",0.304800609601219]]]");
    ASSERT_TRUE(wkt2);
    EXPECT_DOUBLE_EQ(*wkt2->units.horizontalM, kUsFoot);
    EXPECT_DOUBLE_EQ(*wkt2->units.verticalM, kUsFoot);
    EXPECT_TRUE(wkt2->units.verticalAssumed);
    EXPECT_TRUE(wkt2->warnings.empty());

    // An unknown unit name: its factor counts.
    auto chains = detail::crsFromWkt("PROJCS[\"x\",UNIT[\"Gunter chain\",20.1168]]");
    ASSERT_TRUE(chains);
    EXPECT_DOUBLE_EQ(*chains->units.horizontalM, 20.1168);

    auto geographic = detail::crsFromWkt("GEOGCRS[\"WGS 84\",ANGLEUNIT[\"degree\",0.01745]]");
    ASSERT_TRUE(geographic);
    EXPECT_TRUE(geographic->units.geographic);
    EXPECT_FALSE(geographic->units.horizontalM);
}

TEST(LasCrs, MalformedWktIsNoCrs) {
    for (const char* bad : {"", "PROJCS", "PROJCS[\"x\",UNIT[\"foot\",0.3048]",
                            "PROJCS[\"unterminated", "FOO[\"x\"]", "[[[["}) {
        SCOPED_TRACE(bad);
        EXPECT_FALSE(detail::crsFromWkt(bad));
    }
    std::string deep;
    for (int i = 0; i < 10000; ++i) deep += "A[";
    EXPECT_FALSE(detail::crsFromWkt(deep));  // nesting is bounded, no stack overflow
}

std::vector<unsigned char> keyDirectory(const std::vector<std::array<std::uint16_t, 4>>& keys) {
    std::vector<std::uint16_t> words = {1, 1, 0, static_cast<std::uint16_t>(keys.size())};
    for (const auto& k : keys) words.insert(words.end(), k.begin(), k.end());
    std::vector<unsigned char> bytes(words.size() * 2);
    std::memcpy(bytes.data(), words.data(), bytes.size());
    return bytes;
}

TEST(LasCrs, GeoTiffKeys) {
    // A UTM zone by EPSG code alone: metres.
    auto utm = detail::crsFromGeoTiff(keyDirectory({{1024, 0, 1, 1}, {3072, 0, 1, 32632}}), {}, "");
    ASSERT_TRUE(utm);
    EXPECT_EQ(utm->name, "EPSG:32632");
    EXPECT_EQ(utm->units.horizontalM, 1.0);
    EXPECT_TRUE(utm->units.verticalAssumed);
    // A user-defined unit through ProjLinearUnitSizeGeoKey.
    const double size = 0.201168;
    std::vector<unsigned char> doubles(8);
    std::memcpy(doubles.data(), &size, 8);
    auto user = detail::crsFromGeoTiff(
        keyDirectory({{1024, 0, 1, 1}, {3076, 0, 1, 32767}, {3077, 34736, 1, 0}}), doubles, "");
    ASSERT_TRUE(user);
    EXPECT_EQ(user->units.horizontalM, size);
    // An unknown projected code without units: unknown, not metres.
    auto unknown =
        detail::crsFromGeoTiff(keyDirectory({{1024, 0, 1, 1}, {3072, 0, 1, 2992}}), {}, "");
    ASSERT_TRUE(unknown);
    EXPECT_FALSE(unknown->units.horizontalM);
    EXPECT_FALSE(unknown->units.verticalM);
    // Truncated directories, offsets past the parameters: no crash, what can be read is used.
    std::vector<unsigned char> cut = keyDirectory({{1024, 0, 1, 1}, {3076, 0, 1, 9002}});
    cut.resize(cut.size() - 8);
    auto partial = detail::crsFromGeoTiff(cut, {}, "");
    ASSERT_TRUE(partial);
    EXPECT_FALSE(partial->units.horizontalM);
    auto offsets = detail::crsFromGeoTiff(
        keyDirectory({{1024, 0, 1, 1}, {3073, 34737, 40, 900}, {3077, 34736, 1, 77}}), doubles,
        "short|");
    ASSERT_TRUE(offsets);
    EXPECT_TRUE(offsets->name.empty());
    EXPECT_FALSE(detail::crsFromGeoTiff({}, {}, ""));
}

TEST(LasCrs, UnitNames) {
    EXPECT_EQ(detail::metresPerUnitNamed("metre"), 1.0);
    EXPECT_EQ(detail::metresPerUnitNamed("Meter"), 1.0);
    EXPECT_EQ(detail::metresPerUnitNamed("foot"), 0.3048);
    EXPECT_EQ(detail::metresPerUnitNamed("Foot_US"), kUsFoot);
    EXPECT_EQ(detail::metresPerUnitNamed("US survey foot"), kUsFoot);
    EXPECT_FALSE(detail::metresPerUnitNamed("furlong"));
}

}  // namespace
}  // namespace pcvr::cloud
