// LAS writer: round trips through the LAS reader, header counts and bounds, crash safety and
// rejected input.

#include "cloud/io/LasWriter.h"
#include "cloud/io/Reader.h"
#include "tests/support/TestData.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

namespace pcvr::cloud {
namespace {

using ::testing::HasSubstr;

constexpr std::uint32_t kAll =
    kIntensity | kReturnNumber | kNumberOfReturns | kClassification | kGpsTime | kRgb | kNir;

/** n points scattered in a box of extent metres around origin, with every attribute set. */
PointChunk generate(std::size_t n, glm::dvec3 origin, double extent, std::uint32_t seed,
                    int maxReturn = 5, int maxClass = 31) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-extent / 2, extent / 2);
    PointChunk c;
    c.reset(kAll);
    for (std::size_t i = 0; i < n; ++i) {
        c.position.push_back(origin + glm::dvec3(u(rng), u(rng), u(rng) / 10));
        c.intensity.push_back(static_cast<std::uint16_t>(rng()));
        const int count = 1 + static_cast<int>(rng() % maxReturn);
        c.numberOfReturns.push_back(static_cast<std::uint8_t>(count));
        c.returnNumber.push_back(static_cast<std::uint8_t>(1 + rng() % count));
        c.classification.push_back(static_cast<std::uint8_t>(rng() % (maxClass + 1)));
        c.gpsTime.push_back(1.0e8 + i * 1e-5);
        c.rgb.push_back(glm::u16vec3(rng(), rng(), rng()));
        c.nir.push_back(static_cast<std::uint16_t>(rng()));
    }
    return c;
}

PointChunk slice(const PointChunk& c, std::size_t from, std::size_t to) {
    PointChunk out;
    out.reset(c.attributes);
    for (std::size_t i = from; i < to; ++i) out.appendFrom(c, i);
    return out;
}

template <typename T>
T peek(const std::string& bytes, std::size_t at) {
    T v{};
    std::memcpy(&v, bytes.data() + at, sizeof v);
    return v;
}

Status writeLas(const std::filesystem::path& file, const LasWriteOptions& options,
                const PointChunk& points, std::size_t chunk = 1000) {
    auto writer = LasWriter::create(file, options);
    if (!writer) return writer.error();
    for (std::size_t i = 0; i < points.size(); i += chunk)
        PCVR_TRY((*writer)->write(slice(points, i, std::min(points.size(), i + chunk))));
    return (*writer)->close();
}

/** Reads file back and compares with what was written, positions within scale/2. */
void expectRoundTrip(const std::filesystem::path& file, const LasWriteOptions& o,
                     const PointChunk& in) {
    auto info = scanCloud(file);
    ASSERT_TRUE(info) << info.error().message();
    const CloudHeader& h = info->header;
    EXPECT_EQ(h.format, o.compressed ? "LAZ" : "LAS");
    EXPECT_EQ(h.version, o.version);
    EXPECT_EQ(h.pointFormat, o.pointFormat);
    ASSERT_TRUE(h.declaredPoints);
    EXPECT_EQ(*h.declaredPoints, in.size());
    EXPECT_EQ(info->points, in.size());
    EXPECT_EQ(h.crs, o.wktCrs);
    // The header box is that of the stored points exactly.
    ASSERT_TRUE(h.headerBounds);
    EXPECT_EQ(h.headerBounds->min, info->bounds.min);
    EXPECT_EQ(h.headerBounds->max, info->bounds.max);
    EXPECT_EQ(info->pointsOutsideHeader, 0u);

    auto out = readAll(file, in.size() + 1);
    ASSERT_TRUE(out) << out.error().message();
    ASSERT_EQ(out->size(), in.size());
    for (std::size_t i = 0; i < in.size(); ++i) {
        for (int a = 0; a < 3; ++a) {
            // Half a step, plus the rounding of (p - offset) / scale in double.
            const double tolerance = o.scale[a] / 2 * (1 + 1e-9);
            ASSERT_LE(std::abs(out->position[i][a] - in.position[i][a]), tolerance)
                << "point " << i << " axis " << a;
        }
        ASSERT_EQ(out->intensity[i], in.intensity[i]) << i;
        ASSERT_EQ(out->returnNumber[i], in.returnNumber[i]) << i;
        ASSERT_EQ(out->numberOfReturns[i], in.numberOfReturns[i]) << i;
        ASSERT_EQ(out->classification[i], in.classification[i]) << i;
        if (out->has(kGpsTime)) {
            ASSERT_EQ(out->gpsTime[i], in.gpsTime[i]) << i;
        }
        if (out->has(kRgb)) {
            ASSERT_EQ(out->rgb[i], in.rgb[i]) << i;
        }
        if (out->has(kNir)) {
            ASSERT_EQ(out->nir[i], in.nir[i]) << i;
        }
    }
}

TEST(LasWriter, LazOfFormats678RoundTripsInChunks) {
    // 120,003 points: two full chunks of 50,000 and a last one of 20,003, in writes of 1000.
    const auto dir = test::scratchDir("LasWriter_Laz");
    const PointChunk in = generate(120003, glm::dvec3(5e5, 4e6, 100), 2000, 11, 15, 255);
    for (int format : {6, 7, 8}) {
        SCOPED_TRACE(format);
        LasWriteOptions o;
        o.pointFormat = format;
        o.compressed = true;
        o.offset = glm::dvec3(5e5, 4e6, 0);
        o.wktCrs = true;
        o.crsWkt = "PROJCS[\"test\"]";
        const auto file = dir / ("out" + std::to_string(format) + ".laz");
        ASSERT_TRUE(writeLas(file, o, in));
        expectRoundTrip(file, o, in);
        // The same points uncompressed read back the same.
        LasWriteOptions plain = o;
        plain.compressed = false;
        const auto las = dir / ("out" + std::to_string(format) + ".las");
        ASSERT_TRUE(writeLas(las, plain, in));
        auto a = readAll(file, in.size() + 1);
        auto b = readAll(las, in.size() + 1);
        ASSERT_TRUE(a && b);
        EXPECT_TRUE(a->position == b->position && a->intensity == b->intensity &&
                    a->gpsTime == b->gpsTime && a->rgb == b->rgb && a->nir == b->nir &&
                    a->classification == b->classification);
        auto info = scanCloud(file);
        ASSERT_TRUE(info && info->header.laz);
        EXPECT_EQ(info->header.laz->compressor, "layered chunked");
        EXPECT_EQ(info->header.laz->chunks, 3u);
        EXPECT_EQ(info->header.laz->chunkSize, 50000u);
        // Compressed: well under the uncompressed records (random attributes compress little).
        EXPECT_LT(std::filesystem::file_size(file), in.size() * (format == 6 ? 30u : 36u));
    }
}

TEST(LasWriter, LazIsFormats678OfLas14Only) {
    const auto dir = test::scratchDir("LasWriter_LazRejects");
    LasWriteOptions o;
    o.compressed = true;
    o.pointFormat = 3;
    auto w = LasWriter::create(dir / "a.laz", o);
    ASSERT_FALSE(w);
    EXPECT_EQ(w.error().kind, ErrorKind::BadInput);
    EXPECT_THAT(w.error().message(), HasSubstr("formats 6, 7 and 8"));
    o.pointFormat = 7;
    o.chunkPoints = 0;
    w = LasWriter::create(dir / "a.laz", o);
    ASSERT_FALSE(w);
    EXPECT_THAT(w.error().message(), HasSubstr("chunks of 0 points"));
    EXPECT_FALSE(std::filesystem::exists(dir / "a.laz"));
}

TEST(LasWriter, RoundTrip12Format3) {
    const auto file = test::scratchDir("LasWriter_RoundTrip12") / "out.las";
    LasWriteOptions o;
    o.version = "1.2";
    o.pointFormat = 3;
    o.scale = glm::dvec3(0.01);
    o.offset = glm::dvec3(636000.0, 849000.0, 400.0);
    const PointChunk points = generate(5000, o.offset + glm::dvec3(500.0), 1000.0, 7);
    ASSERT_TRUE(writeLas(file, o, points, 1700));
    expectRoundTrip(file, o, points);

    const std::string bytes = test::readFile(file);
    EXPECT_EQ(bytes.size(), 227u + 5000u * 34u);
    EXPECT_EQ(peek<std::uint32_t>(bytes, 107), 5000u);
    std::uint32_t byReturn[5] = {};
    for (std::uint8_t r : points.returnNumber) ++byReturn[r - 1];
    for (int r = 0; r < 5; ++r) EXPECT_EQ(peek<std::uint32_t>(bytes, 111 + 4 * r), byReturn[r]);
}

TEST(LasWriter, RoundTrip14Format7WithWkt) {
    const auto file = test::scratchDir("LasWriter_RoundTrip14") / "out.las";
    LasWriteOptions o;
    o.pointFormat = 7;
    o.scale = glm::dvec3(0.001);
    o.offset = glm::dvec3(500000.0, 5000000.0, 0.0);  // UTM-like: 1e7-scale coordinates
    o.wktCrs = true;
    o.crsWkt = "PROJCS[\"WGS 84 / UTM zone 32N\"]";
    const PointChunk points =
        generate(20000, glm::dvec3(500100.0, 5000100.0, 50.0), 200.0, 11, 15, 255);
    ASSERT_TRUE(writeLas(file, o, points, 6000));
    expectRoundTrip(file, o, points);

    const std::string bytes = test::readFile(file);
    EXPECT_EQ(peek<std::uint16_t>(bytes, 94), 375u);
    EXPECT_EQ(peek<std::uint16_t>(bytes, 6) & 16u, 16u);  // WKT global-encoding bit
    EXPECT_EQ(peek<std::uint64_t>(bytes, 247), 20000u);
    EXPECT_EQ(peek<std::uint32_t>(bytes, 107), 0u);  // legacy count is 0 for formats 6-10
    std::uint64_t byReturn[15] = {};
    for (std::uint8_t r : points.returnNumber) ++byReturn[r - 1];
    for (int r = 0; r < 15; ++r) EXPECT_EQ(peek<std::uint64_t>(bytes, 255 + 8 * r), byReturn[r]);
    const std::size_t pointOffset = peek<std::uint32_t>(bytes, 96);
    EXPECT_EQ(pointOffset, 375u + 54u + o.crsWkt.size() + 1);
    EXPECT_EQ(bytes.size(), pointOffset + 20000u * 36u);
    EXPECT_EQ(bytes.substr(375 + 54, o.crsWkt.size()), o.crsWkt);
}

TEST(LasWriter, EveryFormatKeepsItsAttributes) {
    const auto dir = test::scratchDir("LasWriter_EveryFormat");
    const PointChunk points = generate(300, glm::dvec3(10.0, 20.0, 30.0), 50.0, 3, 7, 31);
    for (const char* version : {"1.2", "1.4"}) {
        const int maxFormat = std::string(version) == "1.2" ? 3 : 10;
        for (int format = 0; format <= maxFormat; ++format) {
            SCOPED_TRACE(std::string(version) + " format " + std::to_string(format));
            LasWriteOptions o;
            o.version = version;
            o.pointFormat = format;
            const auto file = dir / ("f" + std::to_string(format) + "_" + version + ".las");
            ASSERT_TRUE(writeLas(file, o, points));
            expectRoundTrip(file, o, points);
            auto reader = openReader(file);
            ASSERT_TRUE(reader);
            const std::uint32_t a = (*reader)->header().attributes;
            const bool gps = format == 1 || format >= 3;
            const bool rgb = format == 2 || format == 3 || format == 5 || format == 7 ||
                             format == 8 || format == 10;
            EXPECT_EQ((a & kGpsTime) != 0, gps);
            EXPECT_EQ((a & kRgb) != 0, rgb);
            EXPECT_EQ((a & kNir) != 0, format == 8 || format == 10);
        }
    }
}

TEST(LasWriter, MissingAttributesAreWrittenAsZero) {
    const auto file = test::scratchDir("LasWriter_Missing") / "out.las";
    PointChunk points;
    points.reset(kIntensity);
    points.position = {{1.0, 2.0, 3.0}, {4.0, 5.0, 6.0}};
    points.intensity = {100, 200};
    LasWriteOptions o;
    o.pointFormat = 8;
    ASSERT_TRUE(writeLas(file, o, points));
    auto out = readAll(file, 10);
    ASSERT_TRUE(out) << out.error().message();
    ASSERT_EQ(out->size(), 2u);
    EXPECT_EQ(out->intensity[1], 200);
    EXPECT_EQ(out->returnNumber[1], 0);
    EXPECT_EQ(out->classification[1], 0);
    EXPECT_EQ(out->gpsTime[1], 0.0);
    EXPECT_EQ(out->rgb[1], glm::u16vec3(0));
    EXPECT_EQ(out->nir[1], 0);
    EXPECT_NEAR(out->position[1].y, 5.0, 0.0005);
}

TEST(LasWriter, RewritingAutzenTrimAs14Format7GivesAutzenTrim7) {
    auto original = readAll(test::sharedData("las/autzen_trim.las"), 1u << 20);
    ASSERT_TRUE(original);
    LasWriteOptions o;
    o.pointFormat = 7;
    o.scale = glm::dvec3(0.01);
    const auto file = test::scratchDir("LasWriter_Autzen") / "autzen_7.las";
    ASSERT_TRUE(writeLas(file, o, *original, 65536));
    auto mine = readAll(file, 1u << 20);
    auto theirs = readAll(test::sharedData("las/autzen_trim_7.las"), 1u << 20);
    ASSERT_TRUE(mine);
    ASSERT_TRUE(theirs);
    EXPECT_EQ(mine->position, theirs->position);
    EXPECT_EQ(mine->intensity, theirs->intensity);
    EXPECT_EQ(mine->returnNumber, theirs->returnNumber);
    EXPECT_EQ(mine->numberOfReturns, theirs->numberOfReturns);
    EXPECT_EQ(mine->classification, theirs->classification);
    EXPECT_EQ(mine->gpsTime, theirs->gpsTime);
    EXPECT_EQ(mine->rgb, theirs->rgb);
    const std::string a = test::readFile(file);
    const std::string b = test::readFile(test::sharedData("las/autzen_trim_7.las"));
    for (int k = 0; k < 15; ++k)  // same points per return as the 1.4 file's writer counted
        EXPECT_EQ(peek<std::uint64_t>(a, 255 + 8 * k), peek<std::uint64_t>(b, 255 + 8 * k)) << k;
}

TEST(LasWriter, RoundsToNearestHalvesAwayFromZero) {
    const auto file = test::scratchDir("LasWriter_Rounding") / "out.las";
    PointChunk points;
    points.reset(0);
    points.position = {
        {2.5, -2.5, 2.4999}, {-2.4999, 0.5, -0.5}, {2147483647.4, -2147483648.4, 0.0}};
    LasWriteOptions o;
    o.scale = glm::dvec3(1.0);
    ASSERT_TRUE(writeLas(file, o, points));
    auto out = readAll(file, 10);
    ASSERT_TRUE(out) << out.error().message();
    ASSERT_EQ(out->size(), 3u);
    EXPECT_EQ(out->position[0], glm::dvec3(3.0, -3.0, 2.0));
    EXPECT_EQ(out->position[1], glm::dvec3(-2.0, 1.0, -1.0));
    EXPECT_EQ(out->position[2], glm::dvec3(2147483647.0, -2147483648.0, 0.0));
    points.position = {{2147483647.5, 0.0, 0.0}};
    auto writer = LasWriter::create(file, o);
    ASSERT_TRUE(writer);
    EXPECT_FALSE((*writer)->write(points));
}

TEST(LasWriter, DestroyedWithoutCloseLeavesNoFile) {
    const auto dir = test::scratchDir("LasWriter_NoClose");
    const auto file = dir / "out.las";
    {
        auto writer = LasWriter::create(file, LasWriteOptions{});
        ASSERT_TRUE(writer);
        ASSERT_TRUE((*writer)->write(generate(100, glm::dvec3(0.0), 10.0, 1)));
        EXPECT_FALSE(std::filesystem::exists(file));  // only the temporary exists while writing
        EXPECT_FALSE(std::filesystem::is_empty(dir));
    }
    EXPECT_TRUE(std::filesystem::is_empty(dir));
}

TEST(LasWriter, CloseReplacesAnExistingFile) {
    const auto dir = test::scratchDir("LasWriter_Replace");
    const auto file = dir / "out.las";
    test::writeFile(file, "an older file");
    auto writer = LasWriter::create(file, LasWriteOptions{});
    ASSERT_TRUE(writer);
    ASSERT_TRUE((*writer)->write(generate(10, glm::dvec3(0.0), 10.0, 1)));
    EXPECT_EQ(test::readFile(file), "an older file");
    ASSERT_TRUE((*writer)->close());
    auto info = scanCloud(file);
    ASSERT_TRUE(info) << info.error().message();
    EXPECT_EQ(info->points, 10u);
    EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), {}), 1);
    EXPECT_FALSE((*writer)->close());  // once only
    EXPECT_FALSE((*writer)->write(generate(1, glm::dvec3(0.0), 1.0, 1)));
}

TEST(LasWriter, EmptyFileIsValid) {
    const auto file = test::scratchDir("LasWriter_Empty") / "empty.las";
    auto writer = LasWriter::create(file, LasWriteOptions{});
    ASSERT_TRUE(writer);
    ASSERT_TRUE((*writer)->close());
    auto info = scanCloud(file);
    ASSERT_TRUE(info) << info.error().message();
    EXPECT_EQ(info->points, 0u);
    EXPECT_EQ(*info->header.declaredPoints, 0u);
}

TEST(LasWriter, CoordinateOutsideInt32NamesThePoint) {
    const auto file = test::scratchDir("LasWriter_Range") / "out.las";
    LasWriteOptions o;
    o.scale = glm::dvec3(0.001);
    o.offset = glm::dvec3(0.0);
    auto writer = LasWriter::create(file, o);
    ASSERT_TRUE(writer);
    ASSERT_TRUE((*writer)->write(generate(10, glm::dvec3(0.0), 10.0, 1)));
    PointChunk bad = generate(5, glm::dvec3(0.0), 10.0, 2);
    bad.position[3].y = 3.0e6;  // 3e9 steps of a millimetre
    const Status s = (*writer)->write(bad);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().kind, ErrorKind::BadInput);
    EXPECT_EQ(s.error().where, "point 13");
    EXPECT_THAT(s.error().what, HasSubstr("y = 3000000"));
    PointChunk nan = generate(2, glm::dvec3(0.0), 10.0, 3);
    nan.position[0].x = std::numeric_limits<double>::quiet_NaN();
    const Status n = (*writer)->write(nan);
    ASSERT_FALSE(n);
    EXPECT_EQ(n.error().where, "point 10");
    // A rejected chunk writes nothing; the writer goes on.
    ASSERT_TRUE((*writer)->write(generate(4, glm::dvec3(0.0), 10.0, 4)));
    ASSERT_TRUE((*writer)->close());
    auto info = scanCloud(file);
    ASSERT_TRUE(info) << info.error().message();
    EXPECT_EQ(info->points, 14u);
    EXPECT_EQ(test::readFile(file).size(), 375u + 14u * 36u);
}

TEST(LasWriter, ValuesTheFormatCannotHold) {
    const auto dir = test::scratchDir("LasWriter_Fields");
    LasWriteOptions legacy;
    legacy.version = "1.2";
    legacy.pointFormat = 3;
    auto writer = LasWriter::create(dir / "legacy.las", legacy);
    ASSERT_TRUE(writer);
    PointChunk c = generate(3, glm::dvec3(0.0), 10.0, 5, 5, 31);
    c.classification[2] = 40;
    Status s = (*writer)->write(c);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().where, "point 2");
    EXPECT_THAT(s.error().what, HasSubstr("class 40"));
    c.classification[2] = 4;
    c.returnNumber[1] = 9;
    s = (*writer)->write(c);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().where, "point 1");

    LasWriteOptions extended;  // 1.4 format 7: 4-bit returns, 8-bit classes
    auto wide = LasWriter::create(dir / "extended.las", extended);
    ASSERT_TRUE(wide);
    EXPECT_TRUE((*wide)->write(c));
    c.numberOfReturns[0] = 16;
    EXPECT_FALSE((*wide)->write(c));
}

TEST(LasWriter, RejectsOptionsItCannotHonour) {
    const auto file = test::scratchDir("LasWriter_Options") / "out.las";
    auto expectBad = [&](LasWriteOptions o, const std::string& what) {
        auto w = LasWriter::create(file, o);
        ASSERT_FALSE(w) << what;
        EXPECT_EQ(w.error().kind, ErrorKind::BadInput);
        EXPECT_THAT(w.error().what, HasSubstr(what));
    };
    LasWriteOptions o;
    o.version = "1.3";
    expectBad(o, "version '1.3'");
    o = {};
    o.version = "1.2";
    o.pointFormat = 7;
    expectBad(o, "point format 7");
    o = {};
    o.pointFormat = 11;
    expectBad(o, "point format 11");
    o = {};
    o.scale.y = 0.0;
    expectBad(o, "scale");
    o = {};
    o.scale.z = -0.01;
    expectBad(o, "scale");
    o = {};
    o.offset.x = std::numeric_limits<double>::quiet_NaN();
    expectBad(o, "offset");
    o = {};
    o.wktCrs = true;
    expectBad(o, "WKT");
    EXPECT_TRUE(std::filesystem::is_empty(file.parent_path()));
}

}  // namespace
}  // namespace pcvr::cloud
