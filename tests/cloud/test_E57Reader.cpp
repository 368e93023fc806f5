// E57 reader on the files of ../shared/data/e57 (expected values from SOURCES.md and from decoding
// the files independently with a short Python script), on files written here by
// tests/cloud/E57TestFile.h (several scans, poses, spherical coordinates, invalid states, odd bit
// widths, packets split anywhere) and on damaged copies of both.

#include "cloud/io/Reader.h"
#include "cloud/io/detail/Readers.h"
#include "tests/cloud/E57TestFile.h"
#include "tests/cloud/ReadSupport.h"
#include "tests/support/TestData.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

namespace pcvr::cloud {
namespace {

using ::testing::HasSubstr;
namespace e57 = test::e57;

const char* kDouble = "e57/bunnyDouble.e57";
const char* kInt32 = "e57/bunnyInt32.e57";
const char* kFloatRgb = "e57/tinyCartesianFloatRgb.e57";

std::filesystem::path writeScratch(const std::string& test, const std::string& bytes) {
    const auto file = test::scratchDir("E57_" + test) / "file.e57";
    test::writeFile(file, bytes);
    return file;
}

PointChunk readBytes(const std::string& test, const std::string& bytes) {
    return test::readOrFail(writeScratch(test, bytes));
}

Error errorOfBytes(const std::string& test, const std::string& bytes) {
    return test::errorOf(writeScratch(test, bytes));
}

/** Replaces text of the same length inside the file (XML or not) and fixes the checksums. */
std::string patched(std::string bytes, const std::string& from, const std::string& to) {
    EXPECT_EQ(from.size(), to.size());
    const std::size_t at = bytes.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at == std::string::npos) return bytes;
    bytes.replace(at, from.size(), to);
    e57::rechecksum(bytes);
    return bytes;
}

std::string original(const char* name) {
    return test::readFile(test::sharedData(name));
}

e57::Field floats(const std::string& name, std::vector<double> values, bool single = false) {
    e57::Field f;
    f.name = name;
    f.single = single;
    f.values = std::move(values);
    return f;
}

e57::Field integers(const std::string& name, std::int64_t lo, std::int64_t hi,
                    std::vector<double> values) {
    e57::Field f;
    f.name = name;
    f.type = "Integer";
    f.minimum = lo;
    f.maximum = hi;
    f.values = std::move(values);
    return f;
}

e57::Field scaled(const std::string& name, std::int64_t lo, std::int64_t hi, double scale,
                  double offset, std::vector<double> values) {
    e57::Field f = integers(name, lo, hi, std::move(values));
    f.type = "ScaledInteger";
    f.scale = scale;
    f.offset = offset;
    return f;
}

e57::Scan xyzScan(const std::string& name, const std::vector<glm::dvec3>& points) {
    e57::Scan s;
    s.name = name;
    s.records = points.size();
    std::vector<double> x, y, z;
    for (const auto& p : points) {
        x.push_back(p.x);
        y.push_back(p.y);
        z.push_back(p.z);
    }
    s.fields = {floats("cartesianX", x), floats("cartesianY", y), floats("cartesianZ", z)};
    return s;
}

TEST(E57Reader, HeadersOfTheRealFiles) {
    struct Case {
        const char* file;
        std::uint64_t points;
        std::uint32_t attributes;
        const char* scan;
        std::size_t fields;
    };
    for (const Case& c : {Case{kDouble, 30571, 0, "bunny", 4}, Case{kInt32, 30571, 0, "bunny", 4},
                          Case{kFloatRgb, 2090, kRgb, "exp2.fls.subsampled", 6}}) {
        SCOPED_TRACE(c.file);
        auto reader = openReader(test::sharedData(c.file));
        ASSERT_TRUE(reader) << reader.error().message();
        const CloudHeader& h = (*reader)->header();
        EXPECT_EQ(h.format, "E57");
        EXPECT_EQ(h.version, "1.0");
        EXPECT_EQ(h.pointFormat, -1);
        EXPECT_EQ(h.declaredPoints, c.points);
        EXPECT_EQ(h.attributes, c.attributes);
        EXPECT_EQ(h.declaredColorDepth, c.attributes ? 8 : 0);
        EXPECT_FALSE(h.crs);
        EXPECT_TRUE(h.headerBounds.has_value());
        ASSERT_EQ(h.scans.size(), 1u);
        EXPECT_EQ(h.scans[0].name, c.scan);
        EXPECT_EQ(h.scans[0].declaredPoints, c.points);
        EXPECT_FALSE(h.scans[0].spherical);
        EXPECT_EQ(h.scans[0].fields.size(), c.fields);
        EXPECT_EQ(h.scans[0].fields[0], "cartesianX");
    }
}

// Expected values decoded independently (Python: struct and int.from_bytes over the pages).
TEST(E57Reader, BunnyCountsBoundsAndPoints) {
    for (const char* file : {kDouble, kInt32}) {
        SCOPED_TRACE(file);
        auto info = scanCloud(test::sharedData(file));
        ASSERT_TRUE(info) << info.error().message();
        EXPECT_EQ(info->points, 30571u);
        EXPECT_EQ(info->invalidPoints, 0u);
        EXPECT_EQ(info->pointsOutsideHeader, 0u);
        EXPECT_EQ(info->colorDepth, 0);
        EXPECT_DOUBLE_EQ(info->bounds.min.x, -0.094689);
        EXPECT_DOUBLE_EQ(info->bounds.min.y, 0.040011);
        EXPECT_DOUBLE_EQ(info->bounds.min.z, -0.061873);
        EXPECT_DOUBLE_EQ(info->bounds.max.x, 0.061009);
        EXPECT_DOUBLE_EQ(info->bounds.max.y, 0.187321);
        EXPECT_DOUBLE_EQ(info->bounds.max.z, 0.058799);

        const PointChunk all = test::readOrFail(test::sharedData(file));
        ASSERT_EQ(all.size(), 30571u);
        EXPECT_DOUBLE_EQ(all.position[0].x, -0.07063);
        EXPECT_DOUBLE_EQ(all.position[0].y, 0.04015);
        EXPECT_DOUBLE_EQ(all.position[0].z, 0.001226);
        EXPECT_DOUBLE_EQ(all.position[15285].x, -0.041579);
        EXPECT_DOUBLE_EQ(all.position[15285].y, 0.128056);
        EXPECT_DOUBLE_EQ(all.position[15285].z, 0.014912);
        EXPECT_DOUBLE_EQ(all.position[30570].x, -0.037829);
        EXPECT_DOUBLE_EQ(all.position[30570].z, 0.004474);
        double sx = 0, sz = 0;
        for (const auto& p : all.position) {
            sx += p.x;
            sz += p.z;
        }
        EXPECT_NEAR(sx, -841.093298, 1e-6);
        EXPECT_NEAR(sz, 264.243972, 1e-6);
    }
}

TEST(E57Reader, DoublesAndScaledIntegersHoldTheSamePoints) {
    const PointChunk d = test::readOrFail(test::sharedData(kDouble));
    const PointChunk i = test::readOrFail(test::sharedData(kInt32));
    ASSERT_EQ(d.size(), i.size());
    for (std::size_t k = 0; k < d.size(); ++k)
        ASSERT_LT(glm::length(d.position[k] - i.position[k]), 1e-9) << k;
}

TEST(E57Reader, FloatsWithColour) {
    auto info = scanCloud(test::sharedData(kFloatRgb));
    ASSERT_TRUE(info) << info.error().message();
    EXPECT_EQ(info->points, 2090u);
    EXPECT_EQ(info->colorDepth, 8);
    EXPECT_EQ(info->pointsOutsideHeader, 0u);
    // Single-precision values, exact in double.
    EXPECT_EQ(info->bounds.min.x, static_cast<double>(-9.779529571533203f));
    EXPECT_EQ(info->bounds.max.z, static_cast<double>(298.53216552734375f));
    EXPECT_EQ(info->bounds.min.z, static_cast<double>(295.5246887207031f));

    const PointChunk all = test::readOrFail(test::sharedData(kFloatRgb));
    ASSERT_EQ(all.size(), 2090u);
    EXPECT_EQ(all.position[0].x, static_cast<double>(-8.673629760742188f));
    EXPECT_EQ(all.position[1045].y, static_cast<double>(6.710813999176025f));
    EXPECT_EQ(all.rgb[0], glm::u16vec3(219, 218, 222));
    EXPECT_EQ(all.rgb[1045], glm::u16vec3(91, 59, 21));
    EXPECT_EQ(all.rgb[2089], glm::u16vec3(222, 222, 235));
    glm::dvec3 sum(0.0);
    for (const auto& c : all.rgb) sum += glm::dvec3(c);
    EXPECT_EQ(sum, glm::dvec3(273804, 253408, 236424));
}

TEST(E57Reader, SmallChunksStreamTheSamePoints) {
    auto reader = openReader(test::sharedData(kDouble));
    ASSERT_TRUE(reader);
    const PointChunk all = test::readOrFail(test::sharedData(kDouble));
    PointChunk chunk;
    std::size_t at = 0;
    for (;;) {
        auto n = (*reader)->read(chunk, 777);
        ASSERT_TRUE(n) << n.error().message();
        if (*n == 0) break;
        ASSERT_LE(*n, 777u);
        for (std::size_t k = 0; k < *n; ++k) ASSERT_EQ(chunk.position[k], all.position[at + k]);
        at += *n;
    }
    EXPECT_EQ(at, 30571u);
}

TEST(E57Reader, SeveralScansEachWithItsPoseInDouble) {
    // Scan a: identity pose; scan b: turned 90 degrees about z, then moved to georeferenced
    // coordinates, with ScaledInteger millimetres; scan c: a general rotation.
    e57::Scan a = xyzScan("a", {{1, 2, 3}, {-4, 5, -6}});
    e57::Scan b;
    b.name = "b";
    b.records = 3;
    b.fields = {scaled("cartesianX", -100000, 100000, 0.001, 0.0, {1.0, 0.0, 12.345}),
                scaled("cartesianY", -100000, 100000, 0.001, 0.0, {0.0, 2.0, -7.891}),
                scaled("cartesianZ", -100000, 100000, 0.001, 0.0, {0.0, 0.0, 0.5})};
    b.extraXml =
        "<pose type=\"Structure\"><rotation type=\"Structure\">"
        "<w type=\"Float\">0.70710678118654757</w><x type=\"Float\"/><y type=\"Float\"/>"
        "<z type=\"Float\">0.70710678118654757</z></rotation>"
        "<translation type=\"Structure\"><x type=\"Float\">637012.25</x>"
        "<y type=\"Float\">4849028.5</y><z type=\"Float\">431.75</z></translation></pose>";
    e57::Scan c = xyzScan("c", {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}});
    // Unnormalised on purpose (the reader renormalises): twice the quaternion of 120 degrees
    // about (1,1,1), which maps x -> y -> z -> x.
    c.extraXml =
        "<pose type=\"Structure\"><rotation type=\"Structure\">"
        "<w type=\"Float\">1</w><x type=\"Float\">1</x><y type=\"Float\">1</y>"
        "<z type=\"Float\">1</z></rotation></pose>";
    const std::string file = e57::writeFile({a, b, c});
    auto reader = openReader(writeScratch("Poses", file));
    ASSERT_TRUE(reader) << reader.error().message();
    const CloudHeader& hd = (*reader)->header();
    ASSERT_EQ(hd.scans.size(), 3u);
    EXPECT_EQ(hd.declaredPoints, 8u);
    EXPECT_EQ(hd.scans[1].name, "b");
    EXPECT_NEAR(hd.scans[1].pose.position.y, 4849028.5, 0.0);
    EXPECT_NEAR(hd.scans[2].pose.orientation.w, 0.5, 1e-15);

    const PointChunk all = readBytes("Poses", file);
    ASSERT_EQ(all.size(), 8u);
    EXPECT_EQ(all.position[0], glm::dvec3(1, 2, 3));
    EXPECT_EQ(all.position[1], glm::dvec3(-4, 5, -6));
    // (x, y) -> (-y, x), then the translation; millimetres survive at 1e6 m.
    EXPECT_NEAR(all.position[2].x, 637012.25, 1e-9);
    EXPECT_NEAR(all.position[2].y, 4849028.5 + 1.0, 1e-9);
    EXPECT_NEAR(all.position[3].x, 637012.25 - 2.0, 1e-9);
    EXPECT_NEAR(all.position[3].y, 4849028.5, 1e-9);
    EXPECT_NEAR(all.position[4].x, 637012.25 + 7.891, 1e-9);
    EXPECT_NEAR(all.position[4].y, 4849028.5 + 12.345, 1e-9);
    EXPECT_NEAR(all.position[4].z, 431.75 + 0.5, 1e-9);
    EXPECT_LT(glm::length(all.position[5] - glm::dvec3(0, 1, 0)), 1e-15);
    EXPECT_LT(glm::length(all.position[6] - glm::dvec3(0, 0, 1)), 1e-15);
    EXPECT_LT(glm::length(all.position[7] - glm::dvec3(1, 0, 0)), 1e-15);
}

TEST(E57Reader, HeaderBoundsFollowThePose) {
    e57::Scan s = xyzScan("turned", {{1, 0, 0}, {2, 1, 0}, {1.5, 0.5, 1}});
    s.extraXml =
        "<pose type=\"Structure\"><rotation type=\"Structure\">"
        "<w type=\"Float\">0.70710678118654757</w><z type=\"Float\">0.70710678118654757</z>"
        "</rotation><translation type=\"Structure\"><x type=\"Float\">100</x></translation></pose>"
        "<cartesianBounds type=\"Structure\"><xMinimum type=\"Float\">1</xMinimum>"
        "<xMaximum type=\"Float\">2</xMaximum><yMinimum type=\"Float\">0</yMinimum>"
        "<yMaximum type=\"Float\">1</yMaximum><zMinimum type=\"Float\">0</zMinimum>"
        "<zMaximum type=\"Float\">1</zMaximum></cartesianBounds>";
    auto info = scanCloud(writeScratch("Bounds", e57::writeFile({s})));
    ASSERT_TRUE(info) << info.error().message();
    ASSERT_TRUE(info->header.headerBounds.has_value());
    EXPECT_NEAR(info->header.headerBounds->min.x, 99.0, 1e-9);
    EXPECT_NEAR(info->header.headerBounds->max.x, 100.0, 1e-9);
    EXPECT_NEAR(info->header.headerBounds->min.y, 1.0, 1e-9);
    EXPECT_NEAR(info->header.headerBounds->max.y, 2.0, 1e-9);
    EXPECT_EQ(info->pointsOutsideHeader, 0u);
}

TEST(E57Reader, SphericalCoordinates) {
    const double pi = std::numbers::pi;
    e57::Scan s;
    s.name = "polar";
    s.records = 4;
    s.fields = {floats("sphericalRange", {2.0, 3.0, 1.0, 10.0}),
                floats("sphericalAzimuth", {0.0, pi / 2, pi, pi / 6}),
                floats("sphericalElevation", {0.0, 0.0, pi / 2, pi / 4}),
                integers("sphericalInvalidState", 0, 2, {0, 0, 0, 0})};
    const PointChunk all = readBytes("Spherical", e57::writeFile({s}));
    ASSERT_EQ(all.size(), 4u);
    EXPECT_LT(glm::length(all.position[0] - glm::dvec3(2, 0, 0)), 1e-12);
    EXPECT_LT(glm::length(all.position[1] - glm::dvec3(0, 3, 0)), 1e-12);
    EXPECT_LT(glm::length(all.position[2] - glm::dvec3(0, 0, 1)), 1e-12);
    const double c45 = 10 * std::cos(pi / 4);
    EXPECT_LT(glm::length(all.position[3] -
                          glm::dvec3(c45 * std::cos(pi / 6), c45 * std::sin(pi / 6), c45)),
              1e-12);
}

TEST(E57Reader, InvalidStatesAreHonoured) {
    e57::Scan s = xyzScan("states", {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}, {4, 4, 4}});
    // 0: valid; 1: a direction only; 2: no position at all.
    s.fields.push_back(integers("cartesianInvalidState", 0, 2, {0, 1, 2, 0, 0}));
    s.fields.push_back(integers("intensity", 0, 1000, {10, 20, 30, 1000, 500}));
    s.fields.push_back(integers("intensityInvalidState", 0, 1, {0, 0, 0, 1, 0}));
    s.fields.push_back(integers("colorRed", 0, 255, {1, 2, 3, 4, 5}));
    s.fields.push_back(integers("colorGreen", 0, 255, {6, 7, 8, 9, 10}));
    s.fields.push_back(integers("colorBlue", 0, 255, {11, 12, 13, 14, 15}));
    s.fields.push_back(integers("colorInvalidState", 0, 1, {0, 0, 0, 0, 1}));
    const std::string bytes = e57::writeFile({s});
    auto info = scanCloud(writeScratch("States", bytes));
    ASSERT_TRUE(info) << info.error().message();
    EXPECT_EQ(info->points, 3u);
    EXPECT_EQ(info->invalidPoints, 2u);
    EXPECT_EQ(*info->header.declaredPoints, 5u);

    const PointChunk all = readBytes("States", bytes);
    ASSERT_EQ(all.size(), 3u);
    EXPECT_EQ(all.position[0], glm::dvec3(0));
    EXPECT_EQ(all.position[1], glm::dvec3(3));
    EXPECT_EQ(all.position[2], glm::dvec3(4));
    // Intensity spans the field's 0..1000, stretched over 0..65535; invalid intensity is 0.
    EXPECT_EQ(all.intensity[0], std::lround(10 * 65.535));
    EXPECT_EQ(all.intensity[1], 0);
    EXPECT_EQ(all.intensity[2], std::lround(500 * 65.535));
    EXPECT_EQ(all.rgb[0], glm::u16vec3(1, 6, 11));
    EXPECT_EQ(all.rgb[1], glm::u16vec3(4, 9, 14));
    EXPECT_EQ(all.rgb[2], glm::u16vec3(0));  // colour marked invalid
}

TEST(E57Reader, BitPackedFieldsOfOddWidthsAcrossPackets) {
    // 5000 records split over 7 packets at byte boundaries that cut values apart: 13-bit colour,
    // 3-bit intensity, 42-bit and 64-bit integers and a 0-bit constant.
    const std::size_t n = 5000;
    std::vector<double> x, y, z, red, green, blue, intensity;
    for (std::size_t i = 0; i < n; ++i) {
        const double k = static_cast<double>(i);
        x.push_back((std::fmod(k * 219976999.0, 2e12) - 1e12) * 0.001);  // |raw| < 2^40
        y.push_back(static_cast<double>((static_cast<std::int64_t>(i) * 1000003) % 999983) -
                    499991.0);
        z.push_back(-12.5);
        red.push_back(static_cast<double>((i * 37) % 5001));
        green.push_back(static_cast<double>((i * 11) % 5001));
        blue.push_back(5000.0 - static_cast<double>(i % 5001));
        intensity.push_back(static_cast<double>(static_cast<int>(i % 8) - 3));
    }
    e57::Scan s;
    s.name = "packed";
    s.records = n;
    s.packets = 7;
    e57::Field fy = integers("cartesianY", 0, 0, y);
    fy.minimum = std::numeric_limits<std::int64_t>::min();
    fy.maximum = std::numeric_limits<std::int64_t>::max();
    fy.declareRange = false;  // the int64 range: 64 bits per value
    s.fields = {
        scaled("cartesianX", -(std::int64_t{1} << 40), std::int64_t{1} << 40, 0.001, 0.0, x),
        fy,
        scaled("cartesianZ", 7, 7, 0.5, -16.0, z),  // 7 * 0.5 - 16 = -12.5
        integers("intensity", -3, 4, intensity),
        integers("colorRed", 0, 5000, red),
        integers("colorGreen", 0, 5000, green),
        integers("colorBlue", 0, 5000, blue)};
    ASSERT_EQ(s.fields[0].bits(), 42u);
    ASSERT_EQ(s.fields[1].bits(), 64u);
    ASSERT_EQ(s.fields[2].bits(), 0u);
    ASSERT_EQ(s.fields[3].bits(), 3u);
    ASSERT_EQ(s.fields[4].bits(), 13u);
    const std::string bytes = e57::writeFile({s});
    auto reader = openReader(writeScratch("OddWidths", bytes));
    ASSERT_TRUE(reader) << reader.error().message();
    EXPECT_EQ((*reader)->header().declaredColorDepth, 16);
    EXPECT_EQ((*reader)->header().attributes, kIntensity | kRgb);

    const PointChunk all = readBytes("OddWidths", bytes);
    ASSERT_EQ(all.size(), n);
    for (std::size_t i = 0; i < n; ++i) {
        ASSERT_NEAR(all.position[i].x, std::llround(x[i] / 0.001) * 0.001, 1e-6) << i;
        ASSERT_EQ(all.position[i].y, y[i]) << i;
        ASSERT_EQ(all.position[i].z, -12.5) << i;
        ASSERT_EQ(all.intensity[i], std::lround((intensity[i] + 3) / 7 * 65535)) << i;
        ASSERT_EQ(all.rgb[i].x, std::lround(red[i] / 5000 * 65535)) << i;
        ASSERT_EQ(all.rgb[i].y, std::lround(green[i] / 5000 * 65535)) << i;
        ASSERT_EQ(all.rgb[i].z, std::lround(blue[i] / 5000 * 65535)) << i;
    }
}

TEST(E57Reader, AttributesAreThoseEveryScanHas) {
    e57::Scan a = xyzScan("with intensity", {{0, 0, 0}});
    a.fields.push_back(floats("intensity", {0.5}, true));
    a.extraXml =
        "<intensityLimits type=\"Structure\"><intensityMinimum type=\"Float\">0</intensityMinimum>"
        "<intensityMaximum type=\"Float\">1</intensityMaximum></intensityLimits>";
    e57::Scan b = xyzScan("without", {{1, 1, 1}, {2, 2, 2}});
    e57::Scan empty = xyzScan("no points", {});
    const std::string both = e57::writeFile({a, b, empty});
    auto reader = openReader(writeScratch("Attributes", both));
    ASSERT_TRUE(reader) << reader.error().message();
    EXPECT_EQ((*reader)->header().attributes, 0u);
    EXPECT_EQ((*reader)->header().scans.size(), 3u);
    EXPECT_EQ(readBytes("Attributes", both).size(), 3u);

    const PointChunk one = readBytes("Intensity", e57::writeFile({a}));
    ASSERT_EQ(one.size(), 1u);
    EXPECT_EQ(one.intensity[0], 32768);  // 0.5 of 0..1
}

TEST(E57Reader, IndexAndEmptyPacketsAreSteppedOver) {
    e57::Scan s = xyzScan("indexed", {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}});
    s.leadingEmptyAndIndex = true;
    s.packets = 2;
    const PointChunk all = readBytes("Index", e57::writeFile({s}));
    ASSERT_EQ(all.size(), 3u);
    EXPECT_EQ(all.position[2], glm::dvec3(7, 8, 9));
}

TEST(E57Reader, CoordinateMetadataCountsAsCrs) {
    const std::string bytes = e57::writeFile(
        {xyzScan("a", {{0, 0, 0}})},
        "<coordinateMetadata type=\"String\"><![CDATA[EPSG:25832]]></coordinateMetadata>");
    auto reader = openReader(writeScratch("Crs", bytes));
    ASSERT_TRUE(reader) << reader.error().message();
    EXPECT_TRUE((*reader)->header().crs);
    // Read through PROJ: its name, EPSG code and metres.
    const CloudHeader& h = (*reader)->header();
    EXPECT_EQ(h.crsName, "ETRS89 / UTM zone 32N");
    ASSERT_TRUE(h.crsInfo);
    EXPECT_EQ(h.crsInfo->epsg, 25832);
    ASSERT_TRUE(h.units);
    EXPECT_EQ(h.units->horizontalM, 1.0);
}

TEST(E57Reader, CoordinateMetadataOfEveryForm) {
    // A geocentric CRS as WKT1: ECEF metres, to be viewed in a local frame.
    auto geocentric = openReader(writeScratch(
        "CrsGeoccs",
        e57::writeFile({xyzScan("a", {{4.2e6, 5.0e5, 4.8e6}})},
                       "<coordinateMetadata type=\"String\"><![CDATA[GEOCCS[\"WGS 84\","
                       "DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],"
                       "PRIMEM[\"Greenwich\",0],UNIT[\"metre\",1]]]]></coordinateMetadata>")));
    ASSERT_TRUE(geocentric) << geocentric.error().message();
    ASSERT_TRUE((*geocentric)->header().units);
    EXPECT_TRUE((*geocentric)->header().units->geocentric);
    // A CRS in feet: E57 coordinates are metres by the standard, so metres they stay (warned).
    testing::internal::CaptureStderr();
    auto feet = openReader(writeScratch(
        "CrsFeet",
        e57::writeFile({xyzScan("a", {{0, 0, 0}})},
                       "<coordinateMetadata type=\"String\">EPSG:2992</coordinateMetadata>")));
    ASSERT_TRUE(feet);
    EXPECT_EQ((*feet)->header().units->horizontalM, 1.0);
    EXPECT_EQ((*feet)->header().crsInfo->horizontal.name, "foot");
    EXPECT_THAT(testing::internal::GetCapturedStderr(), HasSubstr("are Cartesian metres"));
    // Text PROJ cannot read: one warning, the file still opens, no units claimed.
    testing::internal::CaptureStderr();
    auto bad = openReader(writeScratch(
        "CrsBad",
        e57::writeFile({xyzScan("a", {{0, 0, 0}})},
                       "<coordinateMetadata type=\"String\">local grid 7</coordinateMetadata>")));
    ASSERT_TRUE(bad) << bad.error().message();
    EXPECT_TRUE((*bad)->header().crs);
    EXPECT_FALSE((*bad)->header().units);
    EXPECT_THAT(testing::internal::GetCapturedStderr(), HasSubstr("coordinateMetadata: "));
}

// --- malformed files: `file: where: what`, BadInput, a damaged page named by its index ----------

void expectBadInput(const Error& e, const std::string& where, const std::string& what) {
    EXPECT_EQ(e.kind, ErrorKind::BadInput) << e.message();
    EXPECT_EQ(e.where, where) << e.message();
    EXPECT_THAT(e.message(), HasSubstr(what));
}

TEST(E57Malformed, DamagedPagesAreNamed) {
    std::string bytes = original(kDouble);
    bytes[17 * 1024 + 100] ^= 0x10;  // inside the points
    const Error e = errorOfBytes("DamagedData", bytes);
    expectBadInput(e, "page 17", "checksum mismatch (CRC-32C stored 0x");
    EXPECT_THAT(e.message(), HasSubstr("bytes 17408-18431"));

    std::string page0 = original(kFloatRgb);
    page0[200] ^= 0xFF;  // inside the first packet, on page 0
    expectBadInput(errorOfBytes("DamagedPage0", page0), "page 0", "checksum mismatch");

    std::string xmlPage = original(kFloatRgb);
    xmlPage[xmlPage.size() - 1024 + 10] ^= 0x01;  // the last page holds XML
    expectBadInput(errorOfBytes("DamagedXml", xmlPage), "page 33", "checksum mismatch");
}

TEST(E57Malformed, TruncatedFiles) {
    const std::string bytes = original(kDouble);
    expectBadInput(errorOfBytes("Truncated", bytes.substr(0, 20000)), "byte 16",
                   "header declares 743424 bytes, the file has 20000 (truncated?)");
    expectBadInput(errorOfBytes("TruncatedHeader", bytes.substr(0, 30)), "byte 30",
                   "file ends inside the E57 header");
    // The length patched to match: the XML section now lies beyond the end.
    std::string cut = bytes.substr(0, 20 * 1024);
    e57::put<std::uint64_t>(cut, 16, cut.size());
    e57::rechecksum(cut);
    expectBadInput(errorOfBytes("TruncatedConsistent", cut), "byte 24",
                   "XML section offset 740736 lies in a page checksum or past the end");
    std::string ragged = bytes;
    e57::put<std::uint64_t>(ragged, 16, 743000);
    e57::rechecksum(ragged);
    expectBadInput(errorOfBytes("Ragged", ragged), "byte 16",
                   "is not a whole number of 1024-byte pages");
}

TEST(E57Malformed, BadXml) {
    const std::string bytes = original(kFloatRgb);
    expectBadInput(errorOfBytes("BadXml", patched(bytes, "</prototype>", "</prototypX>")),
                   "XML line 43", "XML section does not parse");
    expectBadInput(errorOfBytes("BadType", patched(bytes, "<colorRed type=\"Integer\"",
                                                   "<colorRed type=\"Intxger\"")),
                   "XML line 40", "colorRed: unknown element type 'Intxger'");
    expectBadInput(errorOfBytes("MinAboveMax", patched(bytes, "minimum=\"0\" maximum=\"255\"/>",
                                                       "minimum=\"9\" maximum=\"5\"  />")),
                   "XML line 40", "colorRed: minimum 9 is greater than maximum 5");
    expectBadInput(
        errorOfBytes("BadNumber", patched(bytes, "recordCount=\"2090\"", "recordCount=\"20x0\"")),
        "XML line 35", "recordCount '20x0' is not a 64-bit integer");
    // Only the bunny's prototype fields are empty elements, renamed without a closing tag.
    expectBadInput(errorOfBytes("NoCoordinates",
                                patched(original(kDouble), "<cartesianY type", "<cartesianQ type")),
                   "XML line 27", "neither cartesianX/Y/Z nor sphericalRange/Azimuth/Elevation");
}

TEST(E57Malformed, DeepPrototypesAreRefused) {
    e57::Scan s = xyzScan("deep", {{0, 0, 0}});
    for (int i = 0; i < 40; ++i) s.prototypeXml += "<s type=\"Structure\">";
    for (int i = 0; i < 40; ++i) s.prototypeXml += "</s>";
    const Error e = errorOfBytes("Deep", e57::writeFile({s}));
    EXPECT_EQ(e.kind, ErrorKind::BadInput);
    EXPECT_THAT(e.message(), HasSubstr("the prototype nests deeper than 32 levels"));
}

TEST(E57Malformed, BadOffsets) {
    const std::string bytes = original(kDouble);
    // fileOffset 96 lands inside the packets: no section header there.
    expectBadInput(
        errorOfBytes("NotASection", patched(bytes, "fileOffset=\"48\"", "fileOffset=\"96\"")),
        "byte 96", "scan 0 (bunny): no compressed vector section at its fileOffset");
    e57::Scan s = xyzScan("far", {{0, 0, 0}});
    s.fileOffsetText = "1022";  // in page 0's checksum
    expectBadInput(errorOfBytes("InChecksum", e57::writeFile({s})), "XML line 11",
                   "scan 0 (far): fileOffset 1022 lies in a page checksum or past the end");
    s.fileOffsetText = "99999999999";
    expectBadInput(errorOfBytes("PastEnd", e57::writeFile({s})), "XML line 11",
                   "scan 0 (far): fileOffset 99999999999 lies in a page checksum or past the end");

    std::string data = bytes;
    e57::put<std::uint64_t>(data, 48 + 16, 20);  // the data offset before the section's start
    e57::rechecksum(data);
    expectBadInput(errorOfBytes("DataOffset", data), "byte 64",
                   "scan 0 (bunny): data offset 20 lies outside its section (bytes 48-740735)");
    std::string length = bytes;
    e57::put<std::uint64_t>(length, 48 + 8, 1u << 30);
    e57::rechecksum(length);
    expectBadInput(errorOfBytes("SectionLength", length), "byte 56",
                   "section length 1073741824 runs past the end of the file");
    std::string xml = bytes;
    e57::put<std::uint64_t>(xml, 32, 1u << 20);
    e57::rechecksum(xml);
    expectBadInput(errorOfBytes("XmlLength", xml), "byte 32", "runs past the end of the file");
}

TEST(E57Malformed, BadPackets) {
    const std::string bytes = original(kDouble);
    // More records than the section can hold, and more than its packets hold.
    expectBadInput(errorOfBytes("TooManyRecords",
                                patched(bytes, "recordCount=\"30571\"", "recordCount=\"30600\"")),
                   "XML line 27",
                   "scan 0 (bunny): recordCount 30600 needs 193 bits per record, its section of "
                   "737796 bytes holds at most 30582 records");
    e57::Scan short3 = xyzScan("short", {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}});
    short3.records = 4;
    expectBadInput(errorOfBytes("TooFewRecords", e57::writeFile({short3})), "byte 164",
                   "scan 0 (short): the compressed vector ends after 3 of 4 records (1 packets)");
    std::string type = bytes;
    type[80] = 7;  // the first packet's type
    e57::rechecksum(type);
    expectBadInput(errorOfBytes("PacketType", type), "byte 80",
                   "scan 0 (bunny): packet 0: unknown packet type 7");
    std::string streams = bytes;
    streams[84] = 3;  // bytestream count 4 -> 3
    e57::rechecksum(streams);
    expectBadInput(errorOfBytes("StreamCount", streams), "byte 80",
                   "packet 0: holds 3 bytestreams, the prototype has 4 fields");
    std::string lengths = bytes;
    e57::put<std::uint16_t>(lengths, 86, 60000);  // first bytestream longer than its packet
    e57::rechecksum(lengths);
    expectBadInput(errorOfBytes("StreamLengths", lengths), "byte 80",
                   "packet 0: its bytestreams add up to");
}

TEST(E57Malformed, NonFiniteValues) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    e57::Scan s = xyzScan("nan", {{0, 0, 0}, {1, nan, 1}});
    expectBadInput(errorOfBytes("NanCoordinate", e57::writeFile({s})), "scan 0 (nan)",
                   "record 1 of 2: a coordinate is NaN or infinite");
    // A scaled integer whose scale overflows double.
    e57::Scan big = xyzScan("big", {{0, 0, 0}});
    big.fields[0] = scaled("cartesianX", 0, 1000, 1e308, 0.0, {0.0});
    std::string bytes = e57::writeFile({big});
    bytes = patched(bytes, "minimum=\"0\" maximum=\"1000\"", "minimum=\"9\" maximum=\"1000\"");
    expectBadInput(errorOfBytes("Overflow", bytes), "scan 0 (big)",
                   "record 0 of 1: a coordinate is NaN or infinite");
    // NaN intensity is no coordinate: the point stays, its intensity is 0.
    e57::Scan i = xyzScan("i", {{0, 0, 0}});
    i.fields.push_back(floats("intensity", {nan}));
    const PointChunk all = readBytes("NanIntensity", e57::writeFile({i}));
    ASSERT_EQ(all.size(), 1u);
    EXPECT_EQ(all.intensity[0], 0);
}

TEST(E57Malformed, ExtensionWithoutSignature) {
    const auto file = test::scratchDir("E57_NoSignature") / "text.e57";
    test::writeFile(file, std::string(2048, 'x'));
    expectBadInput(test::errorOf(file), "byte 0", "not an E57 file (no ASTM-E57 signature)");
}

// Several threads: a file of three scans, the first of 100,000 records over 40 packets (several
// decode jobs, odd bit widths, invalid states, colour and intensity), a spherical one with a pose
// and a tiny one, read on 1, 2, 3 and 8 threads in reads of different sizes.
std::string threadedFile(double nanAt = -1) {
    const std::size_t n = 100000;
    std::vector<double> x, y, z, state, intensity, red, green, blue;
    for (std::size_t i = 0; i < n; ++i) {
        const auto k = static_cast<double>(i);
        x.push_back(std::fmod(k * 7919.0, 2000001.0) * 0.001 - 1000.0);
        y.push_back(std::fmod(k * 104729.0, 2000001.0) * 0.001 - 1000.0);
        z.push_back(i == static_cast<std::size_t>(nanAt) ? std::numeric_limits<double>::quiet_NaN()
                                                         : std::fmod(k * 31.0, 2000001.0) * 0.001);
        state.push_back(i % 13 == 0 ? 2.0 : i % 17 == 0 ? 1.0 : 0.0);
        intensity.push_back(static_cast<double>(i % 2000));
        red.push_back(static_cast<double>(i % 256));
        green.push_back(static_cast<double>(i / 3 % 256));
        blue.push_back(static_cast<double>(i / 7 % 256));
    }
    e57::Scan a;
    a.name = "big";
    a.records = n;
    a.packets = 40;
    a.fields = {
        scaled("cartesianX", -1000000, 1000001, 0.001, 0.0, x),
        scaled("cartesianY", -1000000, 1000001, 0.001, 0.0, y),
        nanAt >= 0 ? floats("cartesianZ", z) : scaled("cartesianZ", 0, 2000001, 0.001, 0.0, z),
        integers("cartesianInvalidState", 0, 2, state),
        integers("intensity", 0, 1999, intensity),
        integers("colorRed", 0, 255, red),
        integers("colorGreen", 0, 255, green),
        integers("colorBlue", 0, 255, blue)};
    e57::Scan b;
    b.name = "sphere";
    b.records = 40000;
    b.packets = 30;
    std::vector<double> range, azimuth, elevation;
    for (std::size_t i = 0; i < b.records; ++i) {
        range.push_back(1.0 + static_cast<double>(i % 100));
        azimuth.push_back(static_cast<double>(i) * 0.001);
        elevation.push_back(static_cast<double>(i % 300) * 0.005 - 0.75);
    }
    b.fields = {floats("sphericalRange", range), floats("sphericalAzimuth", azimuth, true),
                floats("sphericalElevation", elevation)};
    auto constant = [](double v, std::size_t count) { return std::vector<double>(count, v); };
    b.fields.push_back(integers("intensity", 0, 7, constant(3, b.records)));
    b.fields.push_back(integers("colorRed", 0, 255, constant(9, b.records)));
    b.fields.push_back(integers("colorGreen", 0, 255, constant(8, b.records)));
    b.fields.push_back(integers("colorBlue", 0, 255, constant(7, b.records)));
    b.extraXml =
        "<pose type=\"Structure\"><rotation type=\"Structure\">"
        "<w type=\"Float\">0.8</w><x type=\"Float\">0.6</x><y type=\"Float\"/>"
        "<z type=\"Float\"/></rotation>"
        "<translation type=\"Structure\"><x type=\"Float\">500000.5</x>"
        "<y type=\"Float\">4000000.25</y><z type=\"Float\">100</z></translation></pose>";
    e57::Scan c = xyzScan("tiny", {{1, 2, 3}, {4, 5, 6}});
    c.fields.push_back(integers("intensity", 0, 1, {0, 1}));
    c.fields.push_back(integers("colorRed", 0, 255, {1, 2}));
    c.fields.push_back(integers("colorGreen", 0, 255, {3, 4}));
    c.fields.push_back(integers("colorBlue", 0, 255, {5, 6}));
    return e57::writeFile({a, b, c});
}

struct ThreadedRead {
    PointChunk points;
    std::uint64_t invalid = 0;
    std::string error;  // empty when the file read to its end
};

ThreadedRead readThreaded(const std::filesystem::path& file, unsigned threads, std::size_t step) {
    ThreadedRead r;
    auto reader = detail::openE57(file, threads);
    if (!reader) {
        r.error = reader.error().message();
        return r;
    }
    PointChunk chunk;
    bool first = true;
    for (;;) {
        auto n = (*reader)->read(chunk, step);
        if (!n) {
            r.error = n.error().message();
            break;
        }
        if (*n == 0) break;
        EXPECT_LE(*n, step);
        if (first) r.points.reset(chunk.attributes);
        first = false;
        r.points.append(chunk);
    }
    r.invalid = (*reader)->invalidPoints();
    return r;
}

void expectSamePoints(const ThreadedRead& a, const ThreadedRead& b, const std::string& what) {
    EXPECT_EQ(a.error, b.error) << what;
    EXPECT_EQ(a.invalid, b.invalid) << what;
    ASSERT_EQ(a.points.size(), b.points.size()) << what;
    EXPECT_TRUE(a.points.position == b.points.position) << what;
    EXPECT_TRUE(a.points.intensity == b.points.intensity) << what;
    EXPECT_TRUE(a.points.rgb == b.points.rgb) << what;
}

TEST(E57Threads, OneAndSeveralThreadsGiveTheSamePoints) {
    const auto file = writeScratch("Threads", threadedFile());
    const ThreadedRead one = readThreaded(file, 1, kDefaultChunkPoints);
    ASSERT_EQ(one.error, "");
    // 100,000 records less every 13th (state 2) and every 17th not 13th (state 1).
    std::uint64_t invalid = 0;
    for (std::size_t i = 0; i < 100000; ++i) invalid += (i % 13 == 0 || i % 17 == 0) ? 1 : 0;
    EXPECT_EQ(one.invalid, invalid);
    ASSERT_EQ(one.points.size(), 100000 - invalid + 40000 + 2);
    // Record 0 has state 2; record 1 is the first point.
    EXPECT_LT(glm::length(one.points.position[0] - glm::dvec3(-992.081, -895.271, 0.031)), 1e-9);
    EXPECT_EQ(one.points.position.back(), glm::dvec3(4, 5, 6));
    EXPECT_EQ(one.points.rgb.back(), glm::u16vec3(2, 4, 6));
    for (unsigned threads : {2u, 3u, 8u})
        for (std::size_t step : {std::size_t{777}, std::size_t{40000}, kDefaultChunkPoints})
            expectSamePoints(
                one, readThreaded(file, threads, step),
                std::to_string(threads) + " threads, reads of " + std::to_string(step));
    for (const char* shared : {kDouble, kInt32, kFloatRgb})
        expectSamePoints(readThreaded(test::sharedData(shared), 1, 5000),
                         readThreaded(test::sharedData(shared), 4, 5000), shared);
}

TEST(E57Threads, DamageLaterInTheFileComesAfterThePointsBeforeIt) {
    // A NaN in the third decode job, and a file cut inside the second scan's packets: every
    // thread count hands out the same points before the same error.
    const auto nanFile = writeScratch("ThreadsNan", threadedFile(70000));
    const ThreadedRead one = readThreaded(nanFile, 1, 1000);
    EXPECT_THAT(one.error, HasSubstr("scan 0 (big): record 70000 of 100000: a coordinate is NaN"));
    EXPECT_GE(one.points.size(), 50000u);
    for (unsigned threads : {2u, 8u})
        expectSamePoints(one, readThreaded(nanFile, threads, 1000), std::to_string(threads));

    std::string cut = threadedFile();
    // A few records more than the packets hold, but no more than the section's bits allow.
    cut = patched(cut, "recordCount=\"40000\"", "recordCount=\"40005\"");
    const auto cutFile = writeScratch("ThreadsCut", cut);
    const ThreadedRead cutOne = readThreaded(cutFile, 1, 1000);
    EXPECT_THAT(cutOne.error, HasSubstr("scan 1 (sphere): the compressed vector ends after "
                                        "40000 of 40005 records (30 packets)"));
    for (unsigned threads : {2u, 8u})
        expectSamePoints(cutOne, readThreaded(cutFile, threads, 1000), std::to_string(threads));
}

}  // namespace
}  // namespace pcvr::cloud
