#include "cloud/io/Reader.h"
#include "tests/cloud/ReadSupport.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace pcvr::cloud {
namespace {

using test::errorOf;
using test::readFile;
using test::readOrFail;
using test::scratchDir;
using test::sharedData;
using test::writeFile;

constexpr std::uint32_t kDerivedAttributes = kRgb | kIntensity | kClassification;

template <typename T>
void putBig(std::string& out, T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if constexpr (std::endian::native == std::endian::little) std::reverse(b, b + sizeof(T));
    out.append(b, sizeof(T));
}

template <typename T>
void putLittle(std::string& out, T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
    out.append(b, sizeof(T));
}

// The properties of derived/1.2-with-color_binary_le.ply, in another encoding.
std::string derivedHeader(const std::string& format, std::size_t n) {
    return "ply\nformat " + format + " 1.0\ncomment written by test_PlyReader\nelement vertex " +
           std::to_string(n) +
           "\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\n"
           "property uchar green\nproperty uchar blue\nproperty ushort intensity\n"
           "property uchar classification\nend_header\n";
}

std::string writeBigEndian(const PointChunk& p) {
    std::string out = derivedHeader("binary_big_endian", p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
        for (int c = 0; c < 3; ++c) putBig(out, p.position[i][c]);
        for (int c = 0; c < 3; ++c) putBig(out, static_cast<std::uint8_t>(p.rgb[i][c]));
        putBig(out, p.intensity[i]);
        putBig(out, p.classification[i]);
    }
    return out;
}

std::string writeAscii(const PointChunk& p) {
    std::string out = derivedHeader("ascii", p.size());
    char line[256];
    for (std::size_t i = 0; i < p.size(); ++i) {
        std::snprintf(line, sizeof line, "%.17g %.17g %.17g %u %u %u %u %u\n", p.position[i].x,
                      p.position[i].y, p.position[i].z, p.rgb[i].x, p.rgb[i].y, p.rgb[i].z,
                      p.intensity[i], p.classification[i]);
        out += line;
    }
    return out;
}

void expectSamePoints(const PointChunk& a, const PointChunk& b) {
    ASSERT_EQ(a.size(), b.size());
    ASSERT_EQ(a.attributes, b.attributes);
    for (std::size_t i = 0; i < a.size(); ++i) {
        ASSERT_EQ(a.position[i], b.position[i]) << "point " << i;
        if (a.has(kRgb)) {
            ASSERT_EQ(a.rgb[i], b.rgb[i]) << "point " << i;
        }
        if (a.has(kIntensity)) {
            ASSERT_EQ(a.intensity[i], b.intensity[i]) << "point " << i;
        }
        if (a.has(kClassification)) {
            ASSERT_EQ(a.classification[i], b.classification[i]) << "point " << i;
        }
    }
}

void expectWhere(const Error& e, const std::filesystem::path& file, const std::string& where,
                 const std::string& whatPart) {
    EXPECT_EQ(e.kind, ErrorKind::BadInput);
    EXPECT_EQ(e.file, file.string());
    EXPECT_EQ(e.where, where) << e.message();
    EXPECT_NE(e.what.find(whatPart), std::string::npos) << e.message();
    EXPECT_EQ(e.message(), file.string() + ": " + where + ": " + e.what);
}

TEST(PlyReader, BunnyCountsAndBounds) {
    auto info = scanCloud(sharedData("ply/bun_zipper.ply"));
    ASSERT_TRUE(info.ok()) << info.error().message();
    EXPECT_EQ(info->header.format, "PLY");
    EXPECT_EQ(info->header.version, "ascii 1.0");
    EXPECT_EQ(info->header.declaredPoints, 35947u);
    EXPECT_FALSE(info->header.headerBounds.has_value());
    EXPECT_EQ(info->header.attributes, kIntensity);
    EXPECT_EQ(info->points, 35947u);
    EXPECT_NEAR(info->bounds.min.x, -0.0946899, 1e-7);
    EXPECT_NEAR(info->bounds.min.y, 0.0329874, 1e-7);
    EXPECT_NEAR(info->bounds.min.z, -0.0618736, 1e-7);
    EXPECT_NEAR(info->bounds.max.x, 0.0610091, 1e-7);
    EXPECT_NEAR(info->bounds.max.y, 0.187321, 1e-7);
    EXPECT_NEAR(info->bounds.max.z, 0.0587997, 1e-7);
    EXPECT_EQ(info->colorDepth, 0);
}

TEST(PlyReader, SmallBunnyWithTrailingSpacesAndFloatIntensity) {
    const PointChunk p = readOrFail(sharedData("ply/bun_zipper_res4.ply"));
    ASSERT_EQ(p.size(), 453u);
    // First data line: "-0.0312216 0.126304 0.00514924 0.850855 0.5 ".
    EXPECT_NEAR(p.position[0].x, -0.0312216, 1e-7);
    EXPECT_NEAR(p.position[0].y, 0.126304, 1e-7);
    EXPECT_NEAR(p.position[0].z, 0.00514924, 1e-8);
    // Float intensity is normalised 0..1: 0.5 * 65535 rounds to 32768.
    EXPECT_EQ(p.intensity[0], 32768);
    Box3d b;
    for (const auto& q : p.position) b.extend(q);
    EXPECT_NEAR(b.min.x, -0.0931466, 1e-7);
    EXPECT_NEAR(b.max.y, 0.181897, 1e-7);
    EXPECT_NEAR(b.max.z, 0.0578008, 1e-7);
}

TEST(PlyReader, DerivedBinaryLittleEndian) {
    const auto file = sharedData("derived/1.2-with-color_binary_le.ply");
    auto reader = openReader(file);
    ASSERT_TRUE(reader.ok()) << reader.error().message();
    const CloudHeader& h = (*reader)->header();
    EXPECT_EQ(h.format, "PLY");
    EXPECT_EQ(h.version, "binary_little_endian 1.0");
    EXPECT_EQ(h.declaredPoints, 1065u);
    EXPECT_EQ(h.attributes, kDerivedAttributes);
    EXPECT_EQ(h.declaredColorDepth, 8);
    const PointChunk p = readOrFail(file);
    ASSERT_EQ(p.size(), 1065u);
    EXPECT_NEAR(p.position[0].x, 637012.24, 1e-6);
    EXPECT_NEAR(p.position[0].y, 849028.31, 1e-6);
    EXPECT_NEAR(p.position[0].z, 431.66, 1e-6);
    EXPECT_EQ(p.rgb[0], glm::u16vec3(68, 77, 88));
    auto info = scanCloud(file);
    ASSERT_TRUE(info.ok());
    EXPECT_EQ(info->points, 1065u);
    EXPECT_EQ(info->colorDepth, 8);
}

TEST(PlyReader, ThreeEncodingsGiveTheSamePoints) {
    const PointChunk le = readOrFail(sharedData("derived/1.2-with-color_binary_le.ply"));
    ASSERT_EQ(le.size(), 1065u);
    const auto dir = scratchDir("PlyReader.ThreeEncodings");
    writeFile(dir / "be.ply", writeBigEndian(le));
    writeFile(dir / "ascii.ply", writeAscii(le));
    auto be = openReader(dir / "be.ply");
    ASSERT_TRUE(be.ok()) << be.error().message();
    EXPECT_EQ((*be)->header().version, "binary_big_endian 1.0");
    expectSamePoints(le, readOrFail(dir / "be.ply"));
    expectSamePoints(le, readOrFail(dir / "ascii.ply"));
}

TEST(PlyReader, StreamsInChunks) {
    const auto file = sharedData("ply/bun_zipper.ply");
    const PointChunk all = readOrFail(file);
    auto reader = openReader(file);
    ASSERT_TRUE(reader.ok());
    PointChunk chunk;
    PointChunk joined;
    joined.reset(kIntensity);
    std::vector<std::size_t> sizes;
    for (;;) {
        auto n = (*reader)->read(chunk, 10000);
        ASSERT_TRUE(n.ok()) << n.error().message();
        if (*n == 0) break;
        sizes.push_back(*n);
        joined.append(chunk);
    }
    EXPECT_EQ(sizes, (std::vector<std::size_t>{10000, 10000, 10000, 5947}));
    expectSamePoints(all, joined);
    auto again = (*reader)->read(chunk, 10);
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(*again, 0u);
}

TEST(PlyReader, SkipsListElementsBeforeVertexInBinary) {
    // A face element with lists of varying length comes first; vertex follows with every scalar
    // type (as extra properties in between), float colour 0..1 and float intensity.
    std::string f =
        "ply\nformat binary_little_endian 1.0\nobj_info test\n"
        "element face 2\nproperty list uchar int vertex_indices\nproperty float quality\n"
        "element vertex 2\nproperty int8 pa\nproperty float32 x\nproperty uint8 pb\n"
        "property float64 y\nproperty int16 pc\nproperty uint16 pd\nproperty int32 pe\n"
        "property uint32 pf\nproperty double z\nproperty float red\nproperty float green\n"
        "property float blue\nproperty float intensity\nproperty float nx\nproperty float ny\n"
        "property float nz\nelement range_grid 1\nproperty list uchar int vertex_indices\n"
        "end_header\n";
    putLittle<std::uint8_t>(f, 3);
    for (int i : {0, 1, 2}) putLittle<std::int32_t>(f, i);
    putLittle(f, 1.0f);
    putLittle<std::uint8_t>(f, 4);
    for (int i : {0, 1, 2, 3}) putLittle<std::int32_t>(f, i);
    putLittle(f, 2.0f);
    for (int v = 0; v < 2; ++v) {
        putLittle<std::int8_t>(f, -5);
        putLittle(f, 1.5f + v);
        putLittle<std::uint8_t>(f, 200);
        putLittle(f, -2.25 - v);
        putLittle<std::int16_t>(f, -300);
        putLittle<std::uint16_t>(f, 60000);
        putLittle<std::int32_t>(f, -70000);
        putLittle<std::uint32_t>(f, 4000000000u);
        putLittle(f, 1e7 + v);
        putLittle(f, 1.0f);
        putLittle(f, 0.5f);
        putLittle(f, v ? 2.0f : 0.0f);  // out of 0..1: clamped
        putLittle(f, 0.25f);
        putLittle(f, 0.0f);
        putLittle(f, 0.6f);
        putLittle(f, 0.8f);
    }
    putLittle<std::uint8_t>(f, 0);  // the range_grid record after vertex is never read
    const auto dir = scratchDir("PlyReader.SkipsLists");
    writeFile(dir / "lists.ply", f);
    auto reader = openReader(dir / "lists.ply");
    ASSERT_TRUE(reader.ok()) << reader.error().message();
    EXPECT_EQ((*reader)->header().attributes, kRgb | kIntensity | kNormal);
    EXPECT_EQ((*reader)->header().declaredColorDepth, 8);
    const PointChunk p = readOrFail(dir / "lists.ply");
    ASSERT_EQ(p.size(), 2u);
    EXPECT_EQ(p.position[0], glm::dvec3(1.5, -2.25, 1e7));
    EXPECT_EQ(p.position[1], glm::dvec3(2.5, -3.25, 1e7 + 1));
    EXPECT_EQ(p.rgb[0], glm::u16vec3(255, 128, 0));
    EXPECT_EQ(p.rgb[1], glm::u16vec3(255, 128, 255));
    EXPECT_EQ(p.intensity[0], 16384);  // 0.25 * 65535 = 16383.75
    EXPECT_EQ(p.normal[1], glm::vec3(0.0f, 0.6f, 0.8f));
}

TEST(PlyReader, BigEndianListInVertexAndUshortColour) {
    std::string f =
        "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty short x\n"
        "property list uint8 uint16 neighbours\nproperty uint y\nproperty char z\n"
        "property ushort r\nproperty ushort g\nproperty ushort b\nproperty uint intensity\n"
        "end_header\n";
    putBig<std::int16_t>(f, -12);
    putBig<std::uint8_t>(f, 2);
    putBig<std::uint16_t>(f, 7);
    putBig<std::uint16_t>(f, 8);
    putBig<std::uint32_t>(f, 100000);
    putBig<std::int8_t>(f, -1);
    putBig<std::uint16_t>(f, 65535);
    putBig<std::uint16_t>(f, 256);
    putBig<std::uint16_t>(f, 1);
    putBig<std::uint32_t>(f, 70000);  // integer intensity is clamped to 0..65535
    const auto dir = scratchDir("PlyReader.BigEndianList");
    writeFile(dir / "be.ply", f);
    auto reader = openReader(dir / "be.ply");
    ASSERT_TRUE(reader.ok()) << reader.error().message();
    EXPECT_EQ((*reader)->header().declaredColorDepth, 16);
    const PointChunk p = readOrFail(dir / "be.ply");
    ASSERT_EQ(p.size(), 1u);
    EXPECT_EQ(p.position[0], glm::dvec3(-12, 100000, -1));
    EXPECT_EQ(p.rgb[0], glm::u16vec3(65535, 256, 1));
    EXPECT_EQ(p.intensity[0], 65535);
}

TEST(PlyReader, AsciiSkipsFacesBeforeVertexAndCrLf) {
    const std::string f =
        "ply\r\nformat ascii 1.0\r\nelement face 1\r\nproperty list uchar int vertex_indices\r\n"
        "element vertex 2\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n"
        "property list uchar float extra\r\nproperty uchar red\r\nproperty uchar green\r\n"
        "property uchar blue\r\nend_header\r\n3 0 1 2\r\n1 2 3 2 9 9 10 20 30\r\n"
        "+4 5e1 -6 0 250 251 252\r\n";
    const auto dir = scratchDir("PlyReader.AsciiFaces");
    writeFile(dir / "a.ply", f);
    const PointChunk p = readOrFail(dir / "a.ply");
    ASSERT_EQ(p.size(), 2u);
    EXPECT_EQ(p.position[1], glm::dvec3(4, 50, -6));
    EXPECT_EQ(p.rgb[0], glm::u16vec3(10, 20, 30));
    EXPECT_EQ(p.rgb[1], glm::u16vec3(250, 251, 252));
}

// ---- malformed files ----

std::string derivedBytes() {
    return readFile(sharedData("derived/1.2-with-color_binary_le.ply"));
}

TEST(PlyReaderMalformed, TruncatedBinary) {
    const std::string bytes = derivedBytes();
    const std::size_t headerEnd = bytes.find("end_header\n") + 11;
    const auto dir = scratchDir("PlyReaderMalformed.Truncated");
    // Cut in the middle of vertex 500 (records are 3*8 + 3 + 2 + 1 = 30 bytes): fixed-size records
    // let the reader see at open that the data cannot hold the declared 1065 vertices.
    writeFile(dir / "cut.ply", bytes.substr(0, headerEnd + 500 * 30 + 7));
    expectWhere(errorOf(dir / "cut.ply"), dir / "cut.ply", "line 5",
                "declares 1065 records of at least 30 bytes, but only 15007 bytes");
    // With a list in the vertex record the size is known only while reading.
    std::string f =
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
        "property float y\nproperty float z\nproperty list uchar float extra\nend_header\n";
    const std::size_t body = f.size();
    for (int v = 0; v < 3; ++v) {
        for (float c : {1.0f, 2.0f, 3.0f}) putLittle(f, c);
        putLittle<std::uint8_t>(f, 4);
        for (int k = 0; k < 4; ++k) putLittle(f, 0.5f);
    }
    const std::size_t record = 3 * 4 + 1 + 4 * 4;
    writeFile(dir / "list.ply", f.substr(0, body + 2 * record + 14));
    auto reader = openReader(dir / "list.ply");
    ASSERT_TRUE(reader.ok()) << reader.error().message();
    const Error e = errorOf(dir / "list.ply");
    expectWhere(e, dir / "list.ply", "byte " + std::to_string(body + 2 * record),
                "the file ends inside vertex 2 of 3 (truncated)");
}

TEST(PlyReaderMalformed, UnterminatedHeader) {
    const auto dir = scratchDir("PlyReaderMalformed.Unterminated");
    writeFile(dir / "short.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n");
    expectWhere(errorOf(dir / "short.ply"), dir / "short.ply", "line 4", "ends before end_header");
    // Comments without end: reading stops at the bound instead of consuming the whole file.
    std::string big = "ply\nformat ascii 1.0\n";
    while (big.size() < (3u << 20)) big += "comment " + std::string(100, 'c') + "\n";
    writeFile(dir / "big.ply", big);
    const Error e = errorOf(dir / "big.ply");
    EXPECT_NE(e.what.find("no end_header within the first 1048576 bytes"), std::string::npos)
        << e.message();
    EXPECT_EQ(e.where.rfind("line ", 0), 0u) << e.message();
}

TEST(PlyReaderMalformed, VertexCountLargerThanFile) {
    std::string bytes = derivedBytes();
    const std::string from = "element vertex 1065\n";
    const std::size_t at = bytes.find(from);
    ASSERT_NE(at, std::string::npos);
    bytes.replace(at, from.size(), "element vertex 100000000000\n");
    const auto dir = scratchDir("PlyReaderMalformed.Count");
    writeFile(dir / "count.ply", bytes);
    // The vertex element is declared on line 5 (after ply, format and two comments).
    expectWhere(errorOf(dir / "count.ply"), dir / "count.ply", "line 5",
                "declares 100000000000 records of at least 30 bytes");
    // ASCII too: 10^12 vertices of 3 values cannot fit in a few bytes.
    writeFile(dir / "ascii.ply",
              "ply\nformat ascii 1.0\nelement vertex 1000000000000\nproperty float x\n"
              "property float y\nproperty float z\nend_header\n1 2 3\n");
    expectWhere(errorOf(dir / "ascii.ply"), dir / "ascii.ply", "line 3", "declares");
}

TEST(PlyReaderMalformed, BadPropertyTypeAndFormat) {
    const auto dir = scratchDir("PlyReaderMalformed.Type");
    writeFile(dir / "type.ply",
              "ply\nformat ascii 1.0\nelement vertex 1\nproperty flaot x\nend_header\n1\n");
    expectWhere(errorOf(dir / "type.ply"), dir / "type.ply", "line 4",
                "unknown property type 'flaot'");
    writeFile(dir / "list.ply",
              "ply\nformat ascii 1.0\nelement face 1\nproperty list float int idx\n"
              "element vertex 0\nproperty float x\nproperty float y\nproperty float z\n"
              "end_header\n");
    expectWhere(errorOf(dir / "list.ply"), dir / "list.ply", "line 4", "count type");
    writeFile(dir / "format.ply",
              "ply\nformat binary_middle_endian 1.0\nelement vertex 0\nend_header\n");
    expectWhere(errorOf(dir / "format.ply"), dir / "format.ply", "line 2",
                "unknown format 'binary_middle_endian'");
    writeFile(dir / "keyword.ply", "ply\nformat ascii 1.0\nelemnt vertex 0\nend_header\n");
    expectWhere(errorOf(dir / "keyword.ply"), dir / "keyword.ply", "line 3", "'elemnt'");
}

TEST(PlyReaderMalformed, MissingXAndMissingVertex) {
    const auto dir = scratchDir("PlyReaderMalformed.MissingX");
    writeFile(dir / "nox.ply",
              "ply\nformat ascii 1.0\nelement vertex 1\nproperty float y\nproperty float z\n"
              "end_header\n1 2\n");
    expectWhere(errorOf(dir / "nox.ply"), dir / "nox.ply", "line 3", "no x property");
    writeFile(dir / "novertex.ply",
              "ply\nformat ascii 1.0\nelement point 1\nproperty float x\nend_header\n1\n");
    expectWhere(errorOf(dir / "novertex.ply"), dir / "novertex.ply", "line 5", "no vertex element");
}

TEST(PlyReaderMalformed, AsciiNanTooFewAndTruncated) {
    const auto dir = scratchDir("PlyReaderMalformed.Ascii");
    const std::string head =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n";
    writeFile(dir / "nan.ply", head + "1 2 3\n4 nan 6\n7 8 9\n");
    expectWhere(errorOf(dir / "nan.ply"), dir / "nan.ply", "line 9", "NaN or infinite");
    writeFile(dir / "inf.ply", head + "1 2 3\n4 5 6\n7 8 -inf\n");
    expectWhere(errorOf(dir / "inf.ply"), dir / "inf.ply", "line 10", "NaN or infinite");
    writeFile(dir / "few.ply", head + "1 2 3\n4 5\n7 8 9\n");
    expectWhere(errorOf(dir / "few.ply"), dir / "few.ply", "line 9", "too few values");
    writeFile(dir / "word.ply", head + "1 2 3\n4 five 6\n7 8 9\n");
    expectWhere(errorOf(dir / "word.ply"), dir / "word.ply", "line 9",
                "'five' of y is not a number");
    writeFile(dir / "short.ply", head + "1 2 3\n4 5 6\n");
    expectWhere(errorOf(dir / "short.ply"), dir / "short.ply", "line 9",
                "ends after 2 of 3 vertices");
}

TEST(PlyReaderMalformed, BinaryNanCoordinate) {
    std::string f =
        "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
        "property float y\nproperty float z\nend_header\n";
    const std::size_t body = f.size();
    for (float v : {1.0f, 2.0f, 3.0f, 4.0f, std::nanf(""), 6.0f}) putLittle(f, v);
    const auto dir = scratchDir("PlyReaderMalformed.BinaryNan");
    writeFile(dir / "nan.ply", f);
    expectWhere(errorOf(dir / "nan.ply"), dir / "nan.ply", "byte " + std::to_string(body + 12),
                "NaN or infinite");
}

}  // namespace
}  // namespace pcvr::cloud
