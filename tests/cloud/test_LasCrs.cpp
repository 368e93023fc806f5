// CRSs of LAS and LAZ files through PROJ: the shared files (their GeoTIFF keys and WKT, read
// independently with a short Python script; SOURCES.md says which are in feet) and files written
// here with each form a record can hold (GEOCCS, WKT2, PROJJSON, EPSG-only GeoTIFF keys), a
// malformed WKT, and the rule that a file's warning is said once per process.

#include "cloud/io/LasWriter.h"
#include "cloud/io/Reader.h"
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

const char* kGeoccs =
    "GEOCCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],"
    "PRIMEM[\"Greenwich\",0],UNIT[\"metre\",1]]";

/** A LAS 1.4 file of points with its CRS as a WKT record (or whatever text is given). */
std::filesystem::path lasWithWkt(const std::string& test, const std::string& wkt,
                                 const std::vector<glm::dvec3>& points = {{0.0, 0.0, 0.0}},
                                 double scale = 0.001) {
    const auto file = test::scratchDir("LasCrs_" + test) / "crs.las";
    LasWriteOptions o;
    o.pointFormat = 6;
    o.scale = glm::dvec3(scale);
    o.offset = points.front();
    o.wktCrs = true;
    o.crsWkt = wkt;
    auto w = LasWriter::create(file, o);
    EXPECT_TRUE(w) << (w ? "" : w.error().message());
    PointChunk c;
    c.reset(0);
    c.position = points;
    EXPECT_TRUE((*w)->write(c));
    EXPECT_TRUE((*w)->close());
    return file;
}

/** A LAS 1.2 file whose only CRS record is a GeoKeyDirectory with these keys. The writer writes
 *  WKT records only, so a WKT placeholder of the directory's length is turned into one. */
std::filesystem::path lasWithGeoKeys(const std::string& test,
                                     const std::vector<std::array<std::uint16_t, 4>>& keys) {
    std::vector<std::uint16_t> words = {1, 1, 0, static_cast<std::uint16_t>(keys.size())};
    for (const auto& k : keys) words.insert(words.end(), k.begin(), k.end());
    const auto file = test::scratchDir("LasCrs_" + test) / "keys.las";
    LasWriteOptions o;
    o.version = "1.2";
    o.pointFormat = 0;
    o.wktCrs = true;
    o.crsWkt = std::string(words.size() * 2 - 1, 'x');
    PointChunk c;
    c.reset(0);
    c.position = {{500000.0, 5000000.0, 100.0}};
    o.offset = c.position.front();
    auto w = LasWriter::create(file, o);
    EXPECT_TRUE((*w)->write(c));
    EXPECT_TRUE((*w)->close());
    std::string bytes = test::readFile(file);
    constexpr std::size_t kVlr = 227;  // the LAS 1.2 header's size, where the record starts
    const std::uint16_t keyDirectoryId = 34735;
    std::memcpy(bytes.data() + kVlr + 18, &keyDirectoryId, 2);
    std::memcpy(bytes.data() + kVlr + 54, words.data(), words.size() * 2);
    test::writeFile(file, bytes);
    return file;
}

CloudHeader headerOfFile(const std::filesystem::path& file) {
    auto reader = openReader(file);
    EXPECT_TRUE(reader) << (reader ? "" : reader.error().message());
    return reader ? (*reader)->header() : CloudHeader{};
}

TEST(LasCrs, TheCopcFilesCompoundCrsHasUsFootHeights) {
    // NAD83 / Oregon LCC (m) + NAVD88 height (ftUS): EPSG 2991 and 6360, read by PROJ.
    const CloudHeader h = headerOf("laz/1.2-with-color.copc.laz");
    ASSERT_TRUE(h.crsInfo);
    EXPECT_EQ(h.crsName, "NAD83 / Oregon LCC (m) + NAVD88 height (ftUS)");
    EXPECT_TRUE(h.crsInfo->compound);
    EXPECT_EQ(h.crsInfo->kind, geo::CrsKind::Projected);
    EXPECT_EQ(h.crsInfo->epsg, 2991);
    EXPECT_EQ(h.crsInfo->verticalEpsg, 6360);
    EXPECT_EQ(h.units->horizontalM, 1.0);
    EXPECT_NEAR(*h.units->verticalM, kUsFoot, 1e-15);
    EXPECT_EQ(h.units->verticalName, "US survey foot");
    EXPECT_FALSE(h.units->verticalAssumed);
    // The GeoTIFF-only and WKT-and-GeoTIFF LAZ twin of autzen_trim.las.
    const CloudHeader laz = headerOf("laz/autzen_trim.laz");
    EXPECT_EQ(laz.crsName, "NAD_1983_HARN_Lambert_Conformal_Conic");
    EXPECT_DOUBLE_EQ(*laz.units->horizontalM, 0.3048);
}

TEST(LasCrs, GeoccsWithMetreParsesAndIsGeocentric) {
    const CloudHeader h = headerOfFile(lasWithWkt("Geoccs", kGeoccs, {{4.2e6, 5.0e5, 4.8e6}}));
    EXPECT_TRUE(h.crs);
    ASSERT_TRUE(h.crsInfo);
    EXPECT_EQ(h.crsInfo->kind, geo::CrsKind::Geocentric);
    EXPECT_EQ(h.crsName, "WGS 84");
    ASSERT_TRUE(h.units);
    EXPECT_TRUE(h.units->geocentric);
    EXPECT_FALSE(h.units->geographic);
    EXPECT_EQ(h.units->horizontalM, 1.0);
    EXPECT_EQ(h.units->verticalM, 1.0);
}

TEST(LasCrs, Wkt2AndProjJsonInTheWktRecord) {
    // LAS defines the WKT record for OGC WKT (1 or 2); PROJJSON is no LAS form, but PROJ reads it
    // from the same record, so a writer that puts it there is understood.
    const CloudHeader wkt2 = headerOfFile(lasWithWkt(
        "Wkt2",
        "PROJCRS[\"WGS 84 / UTM zone 32N\",BASEGEOGCRS[\"WGS 84\",DATUM[\"World Geodetic "
        "System 1984\",ELLIPSOID[\"WGS 84\",6378137,298.257223563]]],CONVERSION[\"UTM "
        "zone 32N\",METHOD[\"Transverse Mercator\",ID[\"EPSG\",9807]]],CS[Cartesian,2],"
        "AXIS[\"E\",east,LENGTHUNIT[\"metre\",1]],AXIS[\"N\",north,LENGTHUNIT[\"metre\",1]],"
        "ID[\"EPSG\",32632]]"));
    ASSERT_TRUE(wkt2.crsInfo);
    EXPECT_EQ(wkt2.crsInfo->epsg, 32632);
    EXPECT_EQ(wkt2.units->horizontalM, 1.0);
    const CloudHeader json =
        headerOfFile(lasWithWkt("ProjJson", R"({"type": "GeographicCRS", "name": "WGS 84",
          "datum": {"type": "GeodeticReferenceFrame", "name": "World Geodetic System 1984",
                    "ellipsoid": {"name": "WGS 84", "semi_major_axis": 6378137,
                                  "inverse_flattening": 298.257223563}},
          "coordinate_system": {"subtype": "ellipsoidal", "axis": [
            {"name": "Latitude", "abbreviation": "lat", "direction": "north", "unit": "degree"},
            {"name": "Longitude", "abbreviation": "lon", "direction": "east", "unit": "degree"}]},
          "id": {"authority": "EPSG", "code": 4326}})",
                                {{7.0, 45.0, 0.0}}, 1e-7));
    ASSERT_TRUE(json.crsInfo);
    EXPECT_EQ(json.crsInfo->epsg, 4326);
    EXPECT_TRUE(json.units->geographic);
}

TEST(LasCrs, EpsgOnlyGeoTiffKeys) {
    // ProjectedCSTypeGeoKey 32632 and VerticalCSTypeGeoKey 5703 (NAVD88 height), nothing else.
    const CloudHeader h = headerOfFile(
        lasWithGeoKeys("EpsgKeys", {{1024, 0, 1, 1}, {3072, 0, 1, 32632}, {4096, 0, 1, 5703}}));
    ASSERT_TRUE(h.crsInfo);
    EXPECT_EQ(h.crsName, "WGS 84 / UTM zone 32N");
    EXPECT_EQ(h.crsInfo->epsg, 32632);
    EXPECT_EQ(h.crsInfo->verticalEpsg, 5703);
    EXPECT_EQ(h.units->horizontalM, 1.0);
    EXPECT_EQ(h.units->verticalM, 1.0);
    EXPECT_FALSE(h.units->verticalAssumed);
}

TEST(LasCrs, AMalformedWktGivesOneWarningAndNoUnits) {
    const auto file = lasWithWkt("Malformed", "PROJCS[\"x\",UNIT[\"foot\",0.3048]");
    testing::internal::CaptureStderr();
    for (int i = 0; i < 4; ++i) {
        const CloudHeader h = headerOfFile(file);
        EXPECT_TRUE(h.crs);
        EXPECT_FALSE(h.units) << "metres are assumed by the session, not claimed by the reader";
        EXPECT_FALSE(h.crsInfo);
    }
    const std::string err = testing::internal::GetCapturedStderr();
    const auto count = [&](const std::string& s) {
        std::size_t n = 0;
        for (std::size_t at = err.find(s); at != std::string::npos; at = err.find(s, at + 1)) ++n;
        return n;
    };
    EXPECT_EQ(count("the WKT does not parse"), 1u) << err;
    EXPECT_EQ(count(file.string()), 1u) << err;
    EXPECT_EQ(count("metres assumed"), 1u) << err;
}

TEST(LasCrs, AWarningAppearsOncePerFileHoweverOftenItIsOpened) {
    // test1_4.las's CRS (a vertical unit "US survey foot" with the factor 1.0) in a file of its
    // own: opened for its header, a pass and a read, as a session does, it warns once.
    const std::string wkt =
        "PROJCS[\"NAD83(HARN) / New Mexico Central (ftUS)\",GEOGCS[\"NAD83(HARN)\","
        "DATUM[\"NAD83_High_Accuracy_Reference_Network\",SPHEROID[\"GRS 1980\",6378137,"
        "298.257222101]],PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.0174532925199433]],"
        "PROJECTION[\"Transverse_Mercator\"],PARAMETER[\"latitude_of_origin\",31],"
        "PARAMETER[\"central_meridian\",-106.25],PARAMETER[\"scale_factor\",0.9999],"
        "PARAMETER[\"false_easting\",1640416.667],PARAMETER[\"false_northing\",0],"
        "UNIT[\"US survey foot\",0.3048006096012192],AXIS[\"X\",EAST],AXIS[\"Y\",NORTH],"
        "VERTCS[\"NAVD88\",VERT_DATUM[\"North American Vertical Datum 1988\",2005],"
        "UNIT[\"US survey foot\",1.0],AXIS[\"Gravity-related height\",UP]]]";
    const auto file = lasWithWkt("Once", wkt);
    testing::internal::CaptureStderr();
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(*headerOfFile(file).units->verticalM, kUsFoot, 1e-15);
    EXPECT_TRUE(scanCloud(file));
    EXPECT_TRUE(readAll(file, 10));
    const std::string err = testing::internal::GetCapturedStderr();
    const std::string warning =
        file.string() + ": CRS: the unit \"US survey foot\" has the factor 1";
    const std::size_t first = err.find(warning);
    ASSERT_NE(first, std::string::npos) << err;
    EXPECT_EQ(err.find(warning, first + 1), std::string::npos) << err;
    // Another file with the same CRS says it for itself.
    const auto other = lasWithWkt("OnceOther", wkt);
    testing::internal::CaptureStderr();
    headerOfFile(other);
    headerOfFile(other);
    const std::string otherErr = testing::internal::GetCapturedStderr();
    const std::size_t at = otherErr.find(other.string() + ": CRS:");
    ASSERT_NE(at, std::string::npos) << otherErr;
    EXPECT_EQ(otherErr.find(other.string() + ": CRS:", at + 1), std::string::npos) << otherErr;
}

}  // namespace
}  // namespace pcvr::cloud
