#include "cloud/io/Reader.h"
#include "tests/cloud/ReadSupport.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

namespace pcvr::cloud {
namespace {

using test::errorOf;
using test::readOrFail;
using test::scratchDir;
using test::sharedData;
using test::writeFile;

void expectLineError(const Error& e, const std::filesystem::path& file, int line,
                     const std::string& whatPart) {
    EXPECT_EQ(e.kind, ErrorKind::BadInput);
    EXPECT_EQ(e.message(), file.string() + ": line " + std::to_string(line) + ": " + e.what);
    EXPECT_NE(e.what.find(whatPart), std::string::npos) << e.message();
}

void expectNear(const glm::dvec3& a, const glm::dvec3& b, double eps) {
    EXPECT_NEAR(a.x, b.x, eps);
    EXPECT_NEAR(a.y, b.y, eps);
    EXPECT_NEAR(a.z, b.z, eps);
}

// ---- PTS ----

TEST(PtsReader, PdalTest) {
    const auto file = sharedData("ascii/pdal_test.pts");
    auto info = scanCloud(file);
    ASSERT_TRUE(info.ok()) << info.error().message();
    EXPECT_EQ(info->header.format, "PTS");
    EXPECT_EQ(info->header.declaredPoints, 19u);
    EXPECT_EQ(info->header.attributes, kIntensity | kRgb);
    EXPECT_EQ(info->points, 19u);
    expectNear(info->bounds.min, {-25.050461, -24.533554, -2.000961}, 1e-9);
    expectNear(info->bounds.max, {3.980972, -2.006119, -0.010086}, 1e-9);
    EXPECT_EQ(info->colorDepth, 8);
    const PointChunk p = readOrFail(file);
    ASSERT_EQ(p.size(), 19u);
    expectNear(p.position[0], {3.980972, -2.006119, -0.010086}, 1e-12);
    // -1035 on the -2048..2047 scale: round(1013 * 65535 / 4095) = 16212.
    EXPECT_EQ(p.intensity[0], 16212);
    EXPECT_EQ(p.rgb[0], glm::u16vec3(97, 59, 38));
}

TEST(PtsReader, PdalAutzen) {
    auto info = scanCloud(sharedData("ascii/pdal_autzen.pts"));
    ASSERT_TRUE(info.ok()) << info.error().message();
    EXPECT_EQ(info->points, 10u);
    EXPECT_EQ(info->header.declaredPoints, 10u);
    expectNear(info->bounds.min, {636102.840012, 848968.800003, 427.919998}, 1e-9);
    expectNear(info->bounds.max, {636126.400009, 849345.199997, 512.139999}, 1e-9);
}

TEST(PtsReader, LayoutsWithoutCountAndIntensityRange) {
    const auto dir = scratchDir("PtsReader.Layouts");
    writeFile(dir / "xyz.pts", "1 2 3\n4 5 6\n");
    writeFile(dir / "xyzi.pts", "1 2 3 -2048\n4 5 6 2047\n7 8 9 0\n10 11 12 5000\n");
    writeFile(dir / "xyzrgb.pts", "1 2 3 10 20 30\n");
    auto a = openReader(dir / "xyz.pts");
    ASSERT_TRUE(a.ok());
    EXPECT_FALSE((*a)->header().declaredPoints.has_value());
    EXPECT_EQ((*a)->header().attributes, 0u);
    EXPECT_EQ(readOrFail(dir / "xyz.pts").size(), 2u);
    const PointChunk i = readOrFail(dir / "xyzi.pts");
    ASSERT_EQ(i.attributes, kIntensity);
    EXPECT_EQ(i.intensity, (std::vector<std::uint16_t>{0, 65535, 32776, 65535}));
    const PointChunk c = readOrFail(dir / "xyzrgb.pts");
    ASSERT_EQ(c.attributes, kRgb);
    EXPECT_EQ(c.rgb[0], glm::u16vec3(10, 20, 30));
}

TEST(PtsReader, SeveralBlocks) {
    const auto dir = scratchDir("PtsReader.Blocks");
    writeFile(dir / "two.pts", "2\n1 2 3 0\n4 5 6 0\n\n1\n7 8 9 0\n");
    EXPECT_EQ(readOrFail(dir / "two.pts").size(), 3u);
}

TEST(PtsReaderMalformed, CountsAndFields) {
    const auto dir = scratchDir("PtsReaderMalformed");
    writeFile(dir / "short.pts", "3\n1 2 3 0 1 2 3\n4 5 6 0 1 2 3\n");
    expectLineError(errorOf(dir / "short.pts"), dir / "short.pts", 3, "only 2 of the 3 points");
    writeFile(dir / "long.pts", "1\n1 2 3\n4 5 6\n");
    expectLineError(errorOf(dir / "long.pts"), dir / "long.pts", 3, "more points than the 1");
    writeFile(dir / "few.pts", "1 2 3 4 5 6 7\n1 2 3 4 5\n");
    expectLineError(errorOf(dir / "few.pts"), dir / "few.pts", 2, "too few values (5, need 7)");
    writeFile(dir / "five.pts", "1 2 3 4 5\n");
    expectLineError(errorOf(dir / "five.pts"), dir / "five.pts", 1, "not 5");
    writeFile(dir / "nan.pts", "1 2 3\n4 NaN 6\n");
    expectLineError(errorOf(dir / "nan.pts"), dir / "nan.pts", 2, "NaN or infinite");
    writeFile(dir / "word.pts", "1 2 3 0 1 2 3\n4 5 6 0 1 green 3\n");
    expectLineError(errorOf(dir / "word.pts"), dir / "word.pts", 2,
                    "green: 'green' is not a number");
}

// ---- PTX ----

TEST(PtxReader, AutzenGrid) {
    const auto file = sharedData("ascii/1.2-with-color.ptx");
    auto reader = openReader(file);
    ASSERT_TRUE(reader.ok()) << reader.error().message();
    EXPECT_EQ((*reader)->header().format, "PTX");
    EXPECT_EQ((*reader)->header().attributes, kIntensity | kRgb);
    const PointChunk p = readOrFail(file);
    ASSERT_EQ(p.size(), 1065u);
    expectNear(p.position[0], {637012.24, 849028.31, 431.66}, 1e-9);
    EXPECT_EQ(p.rgb[0], glm::u16vec3(68, 77, 88));
    // Intensity 0.034912 of 0..1: round(0.034912 * 65535) = 2288.
    EXPECT_EQ(p.intensity[0], 2288);
}

TEST(PtxReader, RegistrationMatrixMissingReturnsAndTwoScans) {
    // Scan 1: 2 x 2 grid, a 90 degree turn about z (x -> y, y -> -x) and a translation of
    // (1000000, 2000000, 10) in the last row; one missing return. Scan 2: identity, 1 x 1.
    const std::string f =
        "2\n2\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
        "0 1 0 0\n-1 0 0 0\n0 0 1 0\n1000000 2000000 10 1\n"
        "1 0 0 0.5\n0 0 0 0.5\n0 2 0 1\n0.25 0.5 3 0\n"
        "1\n1\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n"
        "7 8 9 0.1\n";
    const auto dir = scratchDir("PtxReader.Matrix");
    writeFile(dir / "m.ptx", f);
    const PointChunk p = readOrFail(dir / "m.ptx");
    ASSERT_EQ(p.size(), 4u);
    ASSERT_EQ(p.attributes, kIntensity);
    expectNear(p.position[0], {1000000, 2000001, 10}, 1e-9);
    expectNear(p.position[1], {999998, 2000000, 10}, 1e-9);
    expectNear(p.position[2], {999999.5, 2000000.25, 13}, 1e-9);
    expectNear(p.position[3], {7, 8, 9}, 0);
    EXPECT_EQ(p.intensity[0], 32768);
    EXPECT_EQ(p.intensity[1], 65535);
}

TEST(PtxReaderMalformed, TruncatedGridAndBadHeader) {
    const auto dir = scratchDir("PtxReaderMalformed");
    const std::string head =
        "2\n2\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
    writeFile(dir / "cut.ptx", head +
                                   "1.000000 2.000000 3.000000 0.500000\n4.000000 5.000000 "
                                   "6.000000 0.500000\n7.000000 8.000000 9.000000 0.500000\n");
    expectLineError(errorOf(dir / "cut.ptx"), dir / "cut.ptx", 13,
                    "scan 1 ends after 3 of its 4 grid points (truncated)");
    writeFile(dir / "matrix.ptx", "2\n2\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0\n");
    expectLineError(errorOf(dir / "matrix.ptx"), dir / "matrix.ptx", 8, "expected 4 values");
    writeFile(dir / "huge.ptx", "100000\n100000\n" + head.substr(4) + "1 2 3 0.5\n");
    expectLineError(errorOf(dir / "huge.ptx"), dir / "huge.ptx", 10, "cannot fit");
    writeFile(dir / "cols.ptx", "two\n2\n");
    expectLineError(errorOf(dir / "cols.ptx"), dir / "cols.ptx", 1, "number of columns");
    writeFile(dir / "few.ptx", head + "1 2 3 0.5\n4 5 6\n7 8 9 0.5\n1 1 1 0.5\n");
    expectLineError(errorOf(dir / "few.ptx"), dir / "few.ptx", 12, "too few values (3, need 4)");
}

// ---- XYZ / CSV ----

TEST(XyzReader, AutzenCsvWithQuotedHeaderAnd16BitColour) {
    const auto file = sharedData("ascii/autzen-bmx-largersample.txt");
    auto info = scanCloud(file);
    ASSERT_TRUE(info.ok()) << info.error().message();
    EXPECT_EQ(info->header.format, "CSV");
    EXPECT_EQ(info->header.attributes, kIntensity | kRgb | kClassification);
    EXPECT_FALSE(info->header.declaredPoints.has_value());
    EXPECT_EQ(info->points, 103u);
    EXPECT_EQ(info->colorDepth, 16);
    expectNear(info->bounds.min, {194472.82, 259222.19, 423.2}, 1e-6);
    expectNear(info->bounds.max, {194506.86, 259263.94, 433.96}, 1e-6);
    const PointChunk p = readOrFail(file);
    ASSERT_EQ(p.size(), 103u);
    expectNear(p.position[0], {194506.86, 259235.01, 426.54}, 1e-9);
    EXPECT_EQ(p.intensity[0], 25856);
    EXPECT_EQ(p.classification[0], 2);
    EXPECT_EQ(p.rgb[0], glm::u16vec3(41728, 40960, 40704));
    EXPECT_EQ(p.rgb[1], glm::u16vec3(47616, 47360, 45056));
}

TEST(XyzReader, DelimitersHeadersAndColumnOrder) {
    const auto dir = scratchDir("XyzReader.Delimiters");
    writeFile(dir / "semi.csv", "Z;X;Y;Blue;G;red\n3;1;2;30;20;10\n6;4;5;60;50;40\n");
    writeFile(dir / "tab.txt", "x\ty\tz\tIntensity\n1\t2\t3\t7.6\n");
    writeFile(dir / "space.xyz", "  1   2 3\n4 5 6  \n\n7 8 9\n");
    writeFile(dir / "comma.xyz", "//X,Y,Z,Classification,nx,ny,nz\n1, 2, 3, 6, 0, 0, 1\n");
    writeFile(dir / "count7.txt", "1 2 3 100 255.5 41727.9999 0.4999\n");
    writeFile(dir / "count6.csv", "1,2,3,10,20,30\n");
    const PointChunk semi = readOrFail(dir / "semi.csv");
    ASSERT_EQ(semi.size(), 2u);
    EXPECT_EQ(semi.attributes, kRgb);
    EXPECT_EQ(semi.position[1], glm::dvec3(4, 5, 6));
    EXPECT_EQ(semi.rgb[1], glm::u16vec3(40, 50, 60));
    const PointChunk tab = readOrFail(dir / "tab.txt");
    ASSERT_EQ(tab.attributes, kIntensity);
    EXPECT_EQ(tab.intensity[0], 8);
    auto space = openReader(dir / "space.xyz");
    ASSERT_TRUE(space.ok());
    EXPECT_EQ((*space)->header().format, "XYZ");
    EXPECT_EQ(readOrFail(dir / "space.xyz").position[2], glm::dvec3(7, 8, 9));
    const PointChunk comma = readOrFail(dir / "comma.xyz");
    ASSERT_EQ(comma.attributes, kClassification | kNormal);
    EXPECT_EQ(comma.classification[0], 6);
    EXPECT_EQ(comma.normal[0], glm::vec3(0, 0, 1));
    const PointChunk c7 = readOrFail(dir / "count7.txt");
    ASSERT_EQ(c7.attributes, kIntensity | kRgb);
    EXPECT_EQ(c7.intensity[0], 100);
    EXPECT_EQ(c7.rgb[0], glm::u16vec3(256, 41728, 0));
    EXPECT_EQ(readOrFail(dir / "count6.csv").attributes, kRgb);
}

TEST(XyzReader, StreamsInChunks) {
    const auto file = sharedData("ascii/autzen-bmx-largersample.txt");
    auto reader = openReader(file);
    ASSERT_TRUE(reader.ok());
    PointChunk chunk;
    std::vector<std::size_t> sizes;
    for (;;) {
        auto n = (*reader)->read(chunk, 40);
        ASSERT_TRUE(n.ok()) << n.error().message();
        if (*n == 0) break;
        sizes.push_back(*n);
        EXPECT_EQ(chunk.rgb.size(), *n);
    }
    EXPECT_EQ(sizes, (std::vector<std::size_t>{40, 40, 23}));
}

TEST(XyzReaderMalformed, FieldsAndHeaders) {
    const auto dir = scratchDir("XyzReaderMalformed");
    writeFile(dir / "word.csv", "x,y,z,intensity\n1,2,3,4\n5,6,seven,8\n");
    expectLineError(errorOf(dir / "word.csv"), dir / "word.csv", 3, "z: 'seven' is not a number");
    writeFile(dir / "inten.csv", "x,y,z,intensity\n1,2,3,4\n5,6,7,\n");
    expectLineError(errorOf(dir / "inten.csv"), dir / "inten.csv", 3,
                    "intensity: '' is not a number");
    writeFile(dir / "few.csv", "x,y,z,intensity\n1,2,3,4\n5,6\n");
    expectLineError(errorOf(dir / "few.csv"), dir / "few.csv", 3, "too few values (2, need 4)");
    writeFile(dir / "inf.xyz", "1 2 3\n4 5 inf\n");
    expectLineError(errorOf(dir / "inf.xyz"), dir / "inf.xyz", 2, "NaN or infinite");
    writeFile(dir / "noz.csv", "x,y,height\n1,2,3\n");
    expectLineError(errorOf(dir / "noz.csv"), dir / "noz.csv", 1, "names no x, y and z");
    writeFile(dir / "garbage.xyz", "1 2 3x\n");
    expectLineError(errorOf(dir / "garbage.xyz"), dir / "garbage.xyz", 1, "'3x' is not a number");
    writeFile(dir / "two.xyz", "1 2\n");
    expectLineError(errorOf(dir / "two.xyz"), dir / "two.xyz", 1, "too few values (2, need 3)");
}

TEST(TextReaders, EmptyFilesHoldNoPoints) {
    const auto dir = scratchDir("TextReaders.Empty");
    for (const char* name : {"e.pts", "e.ptx", "e.xyz", "e.csv"}) {
        writeFile(dir / name, "\n\n");
        auto info = scanCloud(dir / name);
        ASSERT_TRUE(info.ok()) << info.error().message();
        EXPECT_EQ(info->points, 0u) << name;
    }
}

}  // namespace
}  // namespace pcvr::cloud
