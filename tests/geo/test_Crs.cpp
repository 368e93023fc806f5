// CRSs through PROJ: each form a file can carry (WKT1, its ESRI dialect, WKT2, PROJJSON, EPSG
// codes), the kinds and units pcvr reads of them, and definitions that do not parse.

#include "geo/Crs.h"

#include <gtest/gtest.h>

#include <string>

namespace pcvr::geo {
namespace {

constexpr double kUsFoot = 1200.0 / 3937.0;

const char* kGeoccs =
    "GEOCCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],"
    "PRIMEM[\"Greenwich\",0],UNIT[\"metre\",1]]";

TEST(Crs, GeoccsWithMetreIsGeocentric) {
    auto crs = parseCrs(kGeoccs);
    ASSERT_TRUE(crs) << crs.error().message();
    EXPECT_EQ(crs->kind, CrsKind::Geocentric);
    EXPECT_EQ(crs->name, "WGS 84");
    EXPECT_EQ(crs->horizontal.name, "metre");
    EXPECT_EQ(crs->horizontal.toSi, 1.0);
    EXPECT_EQ(crs->vertical.toSi, 1.0);
    EXPECT_FALSE(crs->verticalAssumed);
    ASSERT_TRUE(crs->ellipsoid);
    EXPECT_EQ(crs->ellipsoid->semiMajorM, 6378137.0);
    EXPECT_DOUBLE_EQ(crs->ellipsoid->inverseFlattening, 298.257223563);
    EXPECT_TRUE(crs->warnings.empty());
}

TEST(Crs, CompoundWithAFootVerticalUnit) {
    // WKT1 COMPD_CS: UTM metres with heights in international feet.
    auto crs = parseCrs(
        "COMPD_CS[\"WGS 84 / UTM 32N + height (ft)\",PROJCS[\"WGS 84 / UTM zone 32N\","
        "GEOGCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],"
        "PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.0174532925199433]],"
        "PROJECTION[\"Transverse_Mercator\"],PARAMETER[\"latitude_of_origin\",0],"
        "PARAMETER[\"central_meridian\",9],PARAMETER[\"scale_factor\",0.9996],"
        "PARAMETER[\"false_easting\",500000],PARAMETER[\"false_northing\",0],"
        "UNIT[\"metre\",1],AUTHORITY[\"EPSG\",\"32632\"]],"
        "VERT_CS[\"height (ft)\",VERT_DATUM[\"x\",2005],UNIT[\"foot\",0.3048]]]");
    ASSERT_TRUE(crs) << crs.error().message();
    EXPECT_TRUE(crs->compound);
    EXPECT_EQ(crs->kind, CrsKind::Projected);
    EXPECT_EQ(crs->epsg, 32632) << "a compound without an id has its horizontal part's";
    EXPECT_EQ(crs->verticalName, "height (ft)");
    EXPECT_EQ(crs->horizontal.toSi, 1.0);
    EXPECT_EQ(crs->vertical.name, "foot");
    EXPECT_DOUBLE_EQ(crs->vertical.toSi, 0.3048);
    EXPECT_FALSE(crs->verticalAssumed);
}

TEST(Crs, Wkt2ProjectedInUsFeet) {
    auto crs = parseCrs(
        "PROJCRS[\"NAD83 / Texas Central (ftUS)\",BASEGEOGCRS[\"NAD83\",DATUM[\"North American "
        "Datum 1983\",ELLIPSOID[\"GRS 1980\",6378137,298.257222101]],"
        "PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.0174532925199433]],"
        "CONVERSION[\"x\",METHOD[\"Lambert Conic Conformal (2SP)\",ID[\"EPSG\",9802]],"
        "PARAMETER[\"Latitude of false origin\",29.6666666666667,ANGLEUNIT[\"degree\","
        "0.0174532925199433]],PARAMETER[\"Longitude of false origin\",-100.333333333333,"
        "ANGLEUNIT[\"degree\",0.0174532925199433]],PARAMETER[\"Latitude of 1st standard "
        "parallel\",31.8833333333333,ANGLEUNIT[\"degree\",0.0174532925199433]],"
        "PARAMETER[\"Latitude of 2nd standard parallel\",30.1166666666667,ANGLEUNIT[\"degree\","
        "0.0174532925199433]],PARAMETER[\"Easting at false origin\",2296583.333,"
        "LENGTHUNIT[\"US survey foot\",0.304800609601219]],PARAMETER[\"Northing at false "
        "origin\",9842500,LENGTHUNIT[\"US survey foot\",0.304800609601219]]],CS[Cartesian,2],"
        "AXIS[\"easting (X)\",east,LENGTHUNIT[\"US survey foot\",0.304800609601219]],"
        "AXIS[\"northing (Y)\",north,LENGTHUNIT[\"US survey foot\",0.304800609601219]],"
        "ID[\"EPSG\",2277]]");
    ASSERT_TRUE(crs) << crs.error().message();
    EXPECT_EQ(crs->kind, CrsKind::Projected);
    EXPECT_EQ(crs->epsg, 2277);
    EXPECT_EQ(crs->horizontal.name, "US survey foot");
    EXPECT_NEAR(crs->horizontal.toSi, kUsFoot, 1e-15);
    EXPECT_NEAR(crs->vertical.toSi, kUsFoot, 1e-15);
    EXPECT_TRUE(crs->verticalAssumed);
    EXPECT_TRUE(crs->warnings.empty());
}

TEST(Crs, ProjJsonAndEpsgCodes) {
    auto geographic = crsFromEpsg(4326);
    ASSERT_TRUE(geographic) << geographic.error().message();
    EXPECT_EQ(geographic->kind, CrsKind::Geographic);
    EXPECT_EQ(geographic->name, "WGS 84");
    EXPECT_EQ(geographic->epsg, 4326);
    EXPECT_EQ(geographic->horizontal.name, "degree");
    EXPECT_NEAR(geographic->horizontal.toSi, 0.017453292519943295, 1e-18);
    EXPECT_EQ(geographic->vertical.name, "metre");
    EXPECT_TRUE(geographic->verticalAssumed);

    auto geocentric = parseCrs("EPSG:4978");
    ASSERT_TRUE(geocentric);
    EXPECT_EQ(geocentric->kind, CrsKind::Geocentric);

    // "EPSG:h+v" is a compound CRS: NAD83 / Oregon LCC (m) with NAVD88 heights in US feet.
    auto compound = parseCrs("EPSG:2991+6360");
    ASSERT_TRUE(compound) << compound.error().message();
    EXPECT_TRUE(compound->compound);
    EXPECT_EQ(compound->epsg, 2991);
    EXPECT_EQ(compound->verticalEpsg, 6360);
    EXPECT_EQ(compound->horizontal.toSi, 1.0);
    EXPECT_NEAR(compound->vertical.toSi, kUsFoot, 1e-15);

    const std::string json = R"({
      "type": "GeographicCRS", "name": "ETRS89",
      "datum": {"type": "GeodeticReferenceFrame", "name": "European Terrestrial Reference System 1989",
                "ellipsoid": {"name": "GRS 1980", "semi_major_axis": 6378137,
                              "inverse_flattening": 298.257222101}},
      "coordinate_system": {"subtype": "ellipsoidal", "axis": [
        {"name": "Geodetic latitude", "abbreviation": "Lat", "direction": "north", "unit": "degree"},
        {"name": "Geodetic longitude", "abbreviation": "Lon", "direction": "east", "unit": "degree"}]},
      "id": {"authority": "EPSG", "code": 4258}})";
    auto fromJson = parseCrs(json);
    ASSERT_TRUE(fromJson) << fromJson.error().message();
    EXPECT_EQ(fromJson->kind, CrsKind::Geographic);
    EXPECT_EQ(fromJson->name, "ETRS89");
    EXPECT_EQ(fromJson->epsg, 4258);
    EXPECT_DOUBLE_EQ(fromJson->ellipsoid->inverseFlattening, 298.257222101);
}

TEST(Crs, AVerticalCrsNestedInAProjectedOneIsACompound) {
    // As libLAS wrote it (the shared test1_4.las): VERT_CS inside PROJCS, its unit named
    // "US survey foot" with the factor 1.0. The name wins, with a warning.
    auto crs = parseCrs(
        "PROJCS[\"NAD83(HARN) / New Mexico Central (ftUS)\",GEOGCS[\"NAD83(HARN)\","
        "DATUM[\"NAD83_High_Accuracy_Reference_Network\",SPHEROID[\"GRS 1980\",6378137,"
        "298.257222101]],PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.0174532925199433]],"
        "PROJECTION[\"Transverse_Mercator\"],PARAMETER[\"latitude_of_origin\",31],"
        "PARAMETER[\"central_meridian\",-106.25],PARAMETER[\"scale_factor\",0.9999],"
        "PARAMETER[\"false_easting\",1640416.667],PARAMETER[\"false_northing\",0],"
        "UNIT[\"US survey foot\",0.3048006096012192],AXIS[\"X\",EAST],AXIS[\"Y\",NORTH],"
        "VERTCS[\"NAVD88\",VERT_DATUM[\"North American Vertical Datum 1988\",2005],"
        "UNIT[\"US survey foot\",1.0],AXIS[\"Gravity-related height\",UP]]]");
    ASSERT_TRUE(crs) << crs.error().message();
    EXPECT_EQ(crs->name, "NAD83(HARN) / New Mexico Central (ftUS)");
    EXPECT_TRUE(crs->compound);
    EXPECT_EQ(crs->verticalName, "NAVD88");
    EXPECT_NEAR(crs->vertical.toSi, kUsFoot, 1e-15);
    EXPECT_FALSE(crs->verticalAssumed);
    ASSERT_EQ(crs->warnings.size(), 1u) << crs->warnings.back();
    EXPECT_NE(crs->warnings[0].find("\"US survey foot\" has the factor 1"), std::string::npos)
        << crs->warnings[0];
}

TEST(Crs, EsriWktOfTheAutzenFiles) {
    auto crs = parseCrs(
        "PROJCS[\"NAD_1983_HARN_Lambert_Conformal_Conic\",GEOGCS[\"GCS_North_American_1983_HARN\","
        "DATUM[\"NAD83_High_Accuracy_Regional_Network\",SPHEROID[\"GRS_1980\",6378137,"
        "298.257222101]],PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.0174532925199433]],"
        "PROJECTION[\"Lambert_Conformal_Conic_2SP\"],PARAMETER[\"standard_parallel_1\",43],"
        "PARAMETER[\"standard_parallel_2\",45.5],PARAMETER[\"latitude_of_origin\",41.75],"
        "PARAMETER[\"central_meridian\",-120.5],PARAMETER[\"false_easting\",1312335.958005249],"
        "PARAMETER[\"false_northing\",0],UNIT[\"foot\",0.3048]]");
    ASSERT_TRUE(crs) << crs.error().message();
    EXPECT_EQ(crs->name, "NAD_1983_HARN_Lambert_Conformal_Conic");
    EXPECT_FALSE(crs->epsg);
    EXPECT_EQ(crs->horizontal.name, "foot");
    EXPECT_DOUBLE_EQ(crs->horizontal.toSi, 0.3048);
    EXPECT_TRUE(crs->verticalAssumed);
}

TEST(Crs, MalformedDefinitionsAreErrorsNotCrashes) {
    std::string deep;
    for (int i = 0; i < 10000; ++i) deep += "A[";
    for (const std::string& bad :
         {std::string(""), std::string("PROJCS"), std::string("PROJCS[\"x\",UNIT[\"foot\",0.3048]"),
          std::string("PROJCS[\"unterminated"), std::string("FOO[\"x\"]"), std::string("[[[["),
          std::string("EPSG:0"), std::string("EPSG:99999999"), std::string("{\"type\": 3}"),
          std::string("+proj=nonsense"), deep, std::string("\0\0", 2)}) {
        SCOPED_TRACE(bad.substr(0, 60));
        auto crs = parseCrs(bad);
        ASSERT_FALSE(crs);
        EXPECT_EQ(crs.error().kind, ErrorKind::BadInput);
        EXPECT_FALSE(crs.error().what.empty());
    }
    // A conversion or a datum is no CRS.
    EXPECT_FALSE(parseCrs("+proj=utm +zone=32"));
}

TEST(Crs, UnitsFromPrOjsDatabase) {
    EXPECT_EQ(linearUnitOfEpsg(9001)->name, "metre");
    EXPECT_DOUBLE_EQ(linearUnitOfEpsg(9002)->toSi, 0.3048);
    EXPECT_NEAR(linearUnitOfEpsg(9003)->toSi, kUsFoot, 1e-15);
    EXPECT_FALSE(linearUnitOfEpsg(9102)) << "degree is an angle";
    EXPECT_EQ(angularUnitOfEpsg(9102)->name, "degree");
    EXPECT_FALSE(linearUnitOfEpsg(1));
    EXPECT_EQ(linearUnitName(1.0), "metre");
    EXPECT_EQ(linearUnitName(0.3048), "foot");
    EXPECT_EQ(linearUnitName(kUsFoot), "US survey foot");
    EXPECT_EQ(linearUnitName(0.123), "");
}

}  // namespace
}  // namespace pcvr::geo
