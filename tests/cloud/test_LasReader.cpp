// LAS reader on the real files of ../shared/data/las (expected values from SOURCES.md and from
// decoding the records independently), plus malformed copies made at test time.

#include "cloud/io/Reader.h"
#include "cloud/io/detail/Readers.h"
#include "cloud/scan/SyntheticScan.h"
#include "core/Log.h"
#include "tests/support/TestData.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <set>

namespace pcvr::cloud {
namespace {

using ::testing::HasSubstr;

struct LasCase {
    const char* file;
    const char* version;
    int pointFormat;
    std::uint64_t points;
    bool gps;
    bool rgb;
    bool crs;
};

const LasCase kCases[] = {
    {"las/1.2-with-color.las", "1.2", 3, 1065, true, true, false},
    {"las/autzen_trim.las", "1.2", 3, 110000, true, true, true},
    {"las/autzen_trim_7.las", "1.4", 7, 110000, true, true, true},
    {"las/test1_4.las", "1.4", 6, 1000, true, false, true},
    {"las/mvk-thin.las", "1.2", 1, 6280, true, false, true},
    {"las/epsg_4326.las", "1.2", 0, 5380, false, false, true},
};

template <typename T>
void patch(std::string& bytes, std::size_t at, T value) {
    ASSERT_LE(at + sizeof value, bytes.size());
    std::memcpy(bytes.data() + at, &value, sizeof value);
}

template <typename T>
T peek(const std::string& bytes, std::size_t at) {
    T v{};
    std::memcpy(&v, bytes.data() + at, sizeof v);
    return v;
}

/** Writes bytes to a scratch file and opens it; the error of a failed open. */
Error openError(const std::string& test, const std::string& bytes) {
    const auto file = test::scratchDir("LasMalformed_" + test) / "copy.las";
    test::writeFile(file, bytes);
    auto reader = openReader(file);
    if (reader) return Error{ErrorKind::Other, file.string(), "", "opened without error"};
    return reader.error();
}

void expectBadInputAt(const Error& e, unsigned long long byte, const std::string& what) {
    EXPECT_EQ(e.kind, ErrorKind::BadInput) << e.message();
    EXPECT_EQ(e.where, "byte " + std::to_string(byte)) << e.message();
    EXPECT_THAT(e.message(), HasSubstr(what));
}

std::string original(const char* name) {
    return test::readFile(test::sharedData(name));
}

TEST(LasReader, HeadersOfAllFiles) {
    for (const LasCase& c : kCases) {
        SCOPED_TRACE(c.file);
        auto reader = openReader(test::sharedData(c.file));
        ASSERT_TRUE(reader) << reader.error().message();
        const CloudHeader& h = (*reader)->header();
        EXPECT_EQ(h.format, "LAS");
        EXPECT_EQ(h.version, c.version);
        EXPECT_EQ(h.pointFormat, c.pointFormat);
        ASSERT_TRUE(h.declaredPoints.has_value());
        EXPECT_EQ(*h.declaredPoints, c.points);
        EXPECT_TRUE(h.headerBounds.has_value());
        std::uint32_t expected = kIntensity | kReturnNumber | kNumberOfReturns | kClassification;
        if (c.gps) expected |= kGpsTime;
        if (c.rgb) expected |= kRgb;
        EXPECT_EQ(h.attributes, expected);
        EXPECT_EQ(h.declaredColorDepth, 0);
        EXPECT_EQ(h.crs, c.crs);
    }
}

TEST(LasReader, CountsAndBoundsFromPointsMatchHeader) {
    for (const LasCase& c : kCases) {
        SCOPED_TRACE(c.file);
        auto info = scanCloud(test::sharedData(c.file));
        ASSERT_TRUE(info) << info.error().message();
        EXPECT_EQ(info->points, c.points);
        ASSERT_TRUE(info->header.headerBounds.has_value());
        const Box3d& hb = *info->header.headerBounds;
        // Writers round the header box in their own way; it agrees with the points to within
        // half a scale step (test1_4's scale is about 1.2e-6).
        const std::string bytes = original(c.file);
        for (int a = 0; a < 3; ++a) {
            const double halfStep = peek<double>(bytes, 131 + 8 * a) / 2;
            EXPECT_NEAR(info->bounds.min[a], hb.min[a], halfStep) << "axis " << a;
            EXPECT_NEAR(info->bounds.max[a], hb.max[a], halfStep) << "axis " << a;
        }
    }
}

TEST(LasReader, KnownBoundsAndFirstPoint) {
    auto all = readAll(test::sharedData("las/1.2-with-color.las"), 1u << 20);
    ASSERT_TRUE(all) << all.error().message();
    ASSERT_EQ(all->size(), 1065u);
    EXPECT_NEAR(all->position[0].x, 637012.24, 1e-9);
    EXPECT_NEAR(all->position[0].y, 849028.31, 1e-9);
    EXPECT_NEAR(all->position[0].z, 431.66, 1e-9);
    EXPECT_EQ(all->rgb[0], glm::u16vec3(68, 77, 88));
    EXPECT_EQ(all->intensity[0], 143);
    EXPECT_EQ(all->returnNumber[0], 1);
    EXPECT_EQ(all->numberOfReturns[0], 1);
    EXPECT_EQ(all->classification[0], 1);
    EXPECT_NEAR(all->gpsTime[0], 245380.78254962614, 1e-9);

    auto info = scanCloud(test::sharedData("las/1.2-with-color.las"));
    ASSERT_TRUE(info);
    EXPECT_NEAR(info->bounds.min.x, 635619.85, 1e-9);
    EXPECT_NEAR(info->bounds.max.x, 638982.55, 1e-9);
    EXPECT_NEAR(info->bounds.min.z, 406.59, 1e-9);
    EXPECT_NEAR(info->bounds.max.z, 586.38, 1e-9);
    EXPECT_EQ(info->pointsOutsideHeader, 0u);
}

TEST(LasReader, ReturnsAndClassesOfEachFile) {
    struct Expect {
        const char* file;
        std::set<int> returns;
        std::set<int> classes;
    };
    const Expect expects[] = {
        {"las/1.2-with-color.las", {1, 2, 3, 4}, {1, 2}},
        {"las/autzen_trim.las", {1, 2, 3, 4}, {1, 2}},
        {"las/autzen_trim_7.las", {1, 2, 3, 4}, {1, 2}},
        {"las/test1_4.las", {1, 2, 3, 4}, {2}},
        {"las/mvk-thin.las", {1, 2, 3, 4}, {1, 2, 4, 5, 9, 12}},
        {"las/epsg_4326.las", {0}, {0}},
    };
    for (const Expect& e : expects) {
        SCOPED_TRACE(e.file);
        auto all = readAll(test::sharedData(e.file), 1u << 20);
        ASSERT_TRUE(all) << all.error().message();
        std::set<int> returns, counts, classes;
        for (std::size_t i = 0; i < all->size(); ++i) {
            returns.insert(all->returnNumber[i]);
            counts.insert(all->numberOfReturns[i]);
            classes.insert(all->classification[i]);
        }
        EXPECT_EQ(returns, e.returns);
        EXPECT_EQ(counts, e.returns);
        EXPECT_EQ(classes, e.classes);
    }
}

TEST(LasReader, Epsg4326HasReturnNumberZeroAndDegrees) {
    auto all = readAll(test::sharedData("las/epsg_4326.las"), 1u << 20);
    ASSERT_TRUE(all);
    ASSERT_EQ(all->size(), 5380u);
    for (std::size_t i = 0; i < all->size(); ++i) {
        ASSERT_EQ(all->returnNumber[i], 0) << i;
        ASSERT_GT(all->position[i].x, -94.69);
        ASSERT_LT(all->position[i].x, -94.66);
        ASSERT_GT(all->position[i].y, 31.03);
        ASSERT_LT(all->position[i].y, 31.05);
    }
}

TEST(LasReader, Test14ReadsThe64BitCount) {
    std::string bytes = original("las/test1_4.las");
    ASSERT_EQ(peek<std::uint64_t>(bytes, 247), 1000u);
    // A stale legacy count must not win over the 64-bit one.
    patch<std::uint32_t>(bytes, 107, 17);
    const auto file = test::scratchDir("LasReader_Test14Count") / "stale_legacy.las";
    test::writeFile(file, bytes);
    auto info = scanCloud(file);
    ASSERT_TRUE(info) << info.error().message();
    EXPECT_EQ(*info->header.declaredPoints, 1000u);
    EXPECT_EQ(info->points, 1000u);

    // Early 1.4 writers filled only the legacy field: a zero 64-bit count falls back to it.
    patch<std::uint32_t>(bytes, 107, 600);
    patch<std::uint64_t>(bytes, 247, 0);
    test::writeFile(file, bytes);
    auto legacyOnly = scanCloud(file);
    ASSERT_TRUE(legacyOnly) << legacyOnly.error().message();
    EXPECT_EQ(*legacyOnly->header.declaredPoints, 600u);
    EXPECT_EQ(legacyOnly->points, 600u);
}

TEST(LasReader, LargeCoordinatesKeepDoublePrecision) {
    auto all = readAll(test::sharedData("las/test1_4.las"), 1u << 20);
    ASSERT_TRUE(all);
    ASSERT_EQ(all->size(), 1000u);
    // Raw integers near +-1.75e9 times a scale of 1.16e-6 plus offsets of 1.7e6: a float would
    // resolve only 0.125 m here; the reader must keep micrometres.
    EXPECT_NEAR(all->position[0].x, 1694510.3869346841, 1e-8);
    EXPECT_NEAR(all->position[0].y, 1816497.9662639771, 1e-8);
    EXPECT_NEAR(all->position[0].z, 5598.3596128150, 1e-8);
    EXPECT_NEAR(all->position[999].x, 1694291.6363326558, 1e-8);
    EXPECT_NEAR(all->position[999].y, 1816493.0662305846, 1e-8);
    EXPECT_NEAR(all->position[999].z, 5597.0896525379, 1e-8);
    EXPECT_NEAR(all->gpsTime[0], 83177420.53400505, 1e-6);
    EXPECT_NEAR(all->gpsTime[999], 83177420.60104504, 1e-6);
}

TEST(LasReader, AutzenTrim12And14AreTheSamePoints) {
    auto a = readAll(test::sharedData("las/autzen_trim.las"), 1u << 20);
    auto b = readAll(test::sharedData("las/autzen_trim_7.las"), 1u << 20);
    ASSERT_TRUE(a) << a.error().message();
    ASSERT_TRUE(b) << b.error().message();
    ASSERT_EQ(a->size(), 110000u);
    ASSERT_EQ(b->size(), a->size());
    for (std::size_t i = 0; i < a->size(); ++i) {
        ASSERT_EQ(a->position[i], b->position[i]) << i;
        ASSERT_EQ(a->intensity[i], b->intensity[i]) << i;
        ASSERT_EQ(a->returnNumber[i], b->returnNumber[i]) << i;
        ASSERT_EQ(a->numberOfReturns[i], b->numberOfReturns[i]) << i;
        ASSERT_EQ(a->classification[i], b->classification[i]) << i;
        ASSERT_EQ(a->gpsTime[i], b->gpsTime[i]) << i;
        ASSERT_EQ(a->rgb[i], b->rgb[i]) << i;
    }
}

TEST(LasReader, ColorDepthDetectedByScan) {
    auto info = scanCloud(test::sharedData("las/1.2-with-color.las"));
    ASSERT_TRUE(info);
    EXPECT_EQ(info->colorDepth, 8);
    auto all = readAll(test::sharedData("las/1.2-with-color.las"), 1u << 20);
    ASSERT_TRUE(all);
    std::uint16_t maxValue = 0;
    for (const glm::u16vec3& c : all->rgb) maxValue = std::max({maxValue, c.x, c.y, c.z});
    EXPECT_EQ(maxValue, 249);

    auto autzen = scanCloud(test::sharedData("las/autzen_trim_7.las"));
    ASSERT_TRUE(autzen);
    EXPECT_EQ(autzen->colorDepth, 8);
    auto noColor = scanCloud(test::sharedData("las/mvk-thin.las"));
    ASSERT_TRUE(noColor);
    EXPECT_EQ(noColor->colorDepth, 0);
}

TEST(LasReader, ChunkedReadsEqualOneRead) {
    auto whole = readAll(test::sharedData("las/autzen_trim.las"), 1u << 20);
    ASSERT_TRUE(whole);
    auto reader = openReader(test::sharedData("las/autzen_trim.las"));
    ASSERT_TRUE(reader);
    PointChunk all;
    all.reset((*reader)->header().attributes);
    PointChunk chunk;
    std::size_t calls = 0;
    for (;;) {
        auto n = (*reader)->read(chunk, 7777);
        ASSERT_TRUE(n) << n.error().message();
        if (*n == 0) break;
        EXPECT_LE(*n, 7777u);
        EXPECT_EQ(chunk.size(), *n);
        all.append(chunk);
        ++calls;
    }
    EXPECT_EQ(calls, (110000u + 7776u) / 7777u);
    auto again = (*reader)->read(chunk, 10);
    ASSERT_TRUE(again);
    EXPECT_EQ(*again, 0u);
    EXPECT_EQ(chunk.size(), 0u);
    ASSERT_EQ(all.size(), whole->size());
    EXPECT_EQ(all.position, whole->position);
    EXPECT_EQ(all.gpsTime, whole->gpsTime);
    EXPECT_EQ(all.rgb, whole->rgb);
}

// A read of many points is read and decoded in parts on several threads; the points, every
// attribute and the calls' counts are those of one thread, on real files and a generated one.
TEST(LasReader, PartsOnThreadsEqualOneThread) {
    const auto dir = test::scratchDir("LasReader_Parts");
    cloud::ScanOptions scan;
    scan.kind = cloud::ScanKind::Aerial;
    scan.points = 250'000;
    scan.seed = 5;
    ASSERT_TRUE(cloud::writeSyntheticScan(scan, dir / "aerial.las").ok());
    for (const auto& file : {test::sharedData("las/autzen_trim.las"),
                             test::sharedData("las/autzen_trim_7.las"), dir / "aerial.las"}) {
        SCOPED_TRACE(file.string());
        const auto readWith = [&](unsigned threads, std::size_t chunkPoints) {
            auto reader = detail::openLas(file, threads);
            EXPECT_TRUE(reader) << reader.error().message();
            PointChunk all, chunk;
            all.reset((*reader)->header().attributes);
            std::vector<std::size_t> counts;
            for (;;) {
                auto n = (*reader)->read(chunk, chunkPoints);
                EXPECT_TRUE(n) << n.error().message();
                if (!n || *n == 0) break;
                counts.push_back(*n);
                all.append(chunk);
            }
            return std::pair{all, counts};
        };
        const auto [one, oneCounts] = readWith(1, 1u << 16);
        EXPECT_GT(one.size(), 100'000u);
        for (const auto& [threads, chunkPoints] :
             {std::pair{4u, std::size_t{1} << 16}, std::pair{3u, std::size_t{100'003}},
              std::pair{2u, std::size_t{1} << 20}}) {
            const auto [many, counts] = readWith(threads, chunkPoints);
            ASSERT_EQ(many.size(), one.size());
            EXPECT_EQ(many.position, one.position);
            EXPECT_EQ(many.intensity, one.intensity);
            EXPECT_EQ(many.returnNumber, one.returnNumber);
            EXPECT_EQ(many.numberOfReturns, one.numberOfReturns);
            EXPECT_EQ(many.classification, one.classification);
            EXPECT_EQ(many.gpsTime, one.gpsTime);
            EXPECT_EQ(many.rgb, one.rgb);
            if (chunkPoints == (std::size_t{1} << 16)) EXPECT_EQ(counts, oneCounts);
        }
    }
}

// Over bytes that are not a file (what a URL gives): the points, attributes and header of the
// file itself, LAS and LAZ; another format is refused, naming the bytes.
TEST(LasReader, OverBytesReadsTheFilesPoints) {
    const auto load = [](const std::filesystem::path& file) {
        std::ifstream in(file, std::ios::binary);
        return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), {});
    };
    for (const char* name : {"las/autzen_trim.las", "las/test1_4.las", "laz/autzen_trim.laz"}) {
        SCOPED_TRACE(name);
        const std::filesystem::path file = test::sharedData(name);
        auto whole = readAll(file, 1u << 20);
        ASSERT_TRUE(whole) << whole.error().message();
        auto reader = openReader(memoryBytes("mem:" + std::string(name), load(file)));
        ASSERT_TRUE(reader) << reader.error().message();
        auto local = openReader(file);
        ASSERT_TRUE(local);
        EXPECT_EQ((*reader)->header().format, (*local)->header().format);
        EXPECT_EQ((*reader)->header().declaredPoints, (*local)->header().declaredPoints);
        EXPECT_EQ((*reader)->header().crsName, (*local)->header().crsName);
        PointChunk all, chunk;
        all.reset((*reader)->header().attributes);
        for (;;) {
            auto n = (*reader)->read(chunk, 30'000);
            ASSERT_TRUE(n) << n.error().message();
            if (*n == 0) break;
            all.append(chunk);
        }
        ASSERT_EQ(all.size(), whole->size());
        EXPECT_EQ(all.position, whole->position);
        EXPECT_EQ(all.intensity, whole->intensity);
        EXPECT_EQ(all.classification, whole->classification);
        EXPECT_EQ(all.gpsTime, whole->gpsTime);
        EXPECT_EQ(all.rgb, whole->rgb);
    }
    auto ply = openReader(memoryBytes("mem:cloud.ply", {'p', 'l', 'y', '\n'}));
    ASSERT_FALSE(ply);
    EXPECT_EQ(ply.error().kind, ErrorKind::BadInput);
    EXPECT_THAT(ply.error().message(), HasSubstr("mem:cloud.ply: byte 0: not a LAS or LAZ file"));
    auto empty = openReader(memoryBytes("mem:empty.las", {}));
    ASSERT_FALSE(empty);
    EXPECT_THAT(empty.error().message(), HasSubstr("the file is empty"));
}

TEST(LasReader, ExtraBytesPerRecordAreSkipped) {
    // 1.2-with-color with 6 extra bytes after every 34-byte record (record length 40).
    const std::string bytes = original("las/1.2-with-color.las");
    const std::size_t offset = peek<std::uint32_t>(bytes, 96);
    std::string padded = bytes.substr(0, offset);
    for (std::size_t i = 0; i < 1065; ++i)
        padded += bytes.substr(offset + i * 34, 34) + std::string("\xAA\xBB\xCC\xDD\xEE\xFF", 6);
    patch<std::uint16_t>(padded, 105, 40);
    const auto file = test::scratchDir("LasReader_ExtraBytes") / "padded.las";
    test::writeFile(file, padded);
    auto a = readAll(test::sharedData("las/1.2-with-color.las"), 1u << 20);
    auto b = readAll(file, 1u << 20);
    ASSERT_TRUE(a);
    ASSERT_TRUE(b) << b.error().message();
    EXPECT_EQ(a->position, b->position);
    EXPECT_EQ(a->intensity, b->intensity);
    EXPECT_EQ(a->classification, b->classification);
    EXPECT_EQ(a->gpsTime, b->gpsTime);
    EXPECT_EQ(a->rgb, b->rgb);
}

TEST(LasReader, BrokenVlrAndEvlrChainsDoNotFailTheFile) {
    std::string vlrs = original("las/autzen_trim.las");
    patch<std::uint32_t>(vlrs, 100, 0xFFFFFFFFu);  // far more VLRs than fit before the points
    const auto dir = test::scratchDir("LasReader_BrokenVlrs");
    test::writeFile(dir / "vlrs.las", vlrs);
    auto a = scanCloud(dir / "vlrs.las");
    ASSERT_TRUE(a) << a.error().message();
    EXPECT_EQ(a->points, 110000u);
    EXPECT_TRUE(a->header.crs);  // the GeoTIFF record comes first and is still found

    std::string evlrs = original("las/test1_4.las");
    patch<std::uint16_t>(evlrs, 6, 0);  // no WKT bit and no VLR: the EVLRs are walked
    patch<std::uint32_t>(evlrs, 100, 0);
    patch<std::uint64_t>(evlrs, 235, std::uint64_t{1} << 62);
    patch<std::uint32_t>(evlrs, 243, 1000);
    test::writeFile(dir / "evlrs.las", evlrs);
    auto b = scanCloud(dir / "evlrs.las");
    ASSERT_TRUE(b) << b.error().message();
    EXPECT_EQ(b->points, 1000u);
    EXPECT_FALSE(b->header.crs);
}

TEST(LasReader, CrsFromEvlrOrWktBitOnly) {
    // 1.2-with-color has no VLR; as a 1.4 file with an EVLR holding a WKT record it has a CRS.
    std::string bytes = original("las/1.2-with-color.las");
    std::string header14 = bytes.substr(0, 227) + std::string(375 - 227, '\0');
    patch<std::uint8_t>(header14, 25, 4);
    patch<std::uint16_t>(header14, 94, 375);
    patch<std::uint32_t>(header14, 96, 375);
    patch<std::uint64_t>(header14, 247, 1065);
    std::string points = bytes.substr(229);
    std::string evlr(60, '\0');
    std::memcpy(evlr.data() + 2, "LASF_Projection", 15);
    patch<std::uint16_t>(evlr, 18, 2112);
    patch<std::uint64_t>(evlr, 20, 4);
    patch<std::uint64_t>(header14, 235, 375 + points.size());
    patch<std::uint32_t>(header14, 243, 1);
    const auto dir = test::scratchDir("LasReader_CrsEvlr");
    test::writeFile(dir / "evlr.las", header14 + points + evlr + std::string("WKT\0", 4));
    auto withEvlr = openReader(dir / "evlr.las");
    ASSERT_TRUE(withEvlr) << withEvlr.error().message();
    EXPECT_TRUE((*withEvlr)->header().crs);
    EXPECT_EQ(*(*withEvlr)->header().declaredPoints, 1065u);

    patch<std::uint32_t>(header14, 243, 0);
    test::writeFile(dir / "none.las", header14 + points);
    auto none = openReader(dir / "none.las");
    ASSERT_TRUE(none);
    EXPECT_FALSE((*none)->header().crs);

    patch<std::uint16_t>(header14, 6, 16);
    test::writeFile(dir / "bit.las", header14 + points);
    auto bit = openReader(dir / "bit.las");
    ASSERT_TRUE(bit);
    EXPECT_TRUE((*bit)->header().crs);
}

TEST(LasMalformed, TruncatedHeader) {
    const std::string bytes = original("las/1.2-with-color.las");
    expectBadInputAt(openError("TruncatedHeader", bytes.substr(0, 100)), 100,
                     "inside the LAS header");
    expectBadInputAt(openError("TruncatedHeader14", original("las/test1_4.las").substr(0, 300)),
                     300, "inside the LAS header");
}

TEST(LasMalformed, TruncatedPointData) {
    const std::string bytes = original("las/1.2-with-color.las");
    expectBadInputAt(openError("TruncatedPointData", bytes.substr(0, 229 + 500 * 34 + 10)), 107,
                     "holds at most 500");
    expectBadInputAt(
        openError("TruncatedPointData14", original("las/test1_4.las").substr(0, 2305 + 30 * 10)),
        247, "holds at most 10");
}

TEST(LasMalformed, TruncatedWhileReading) {
    const auto file = test::scratchDir("LasMalformed_TruncatedWhileReading") / "shrinking.las";
    test::writeFile(file, original("las/autzen_trim.las"));
    auto reader = openReader(file);
    ASSERT_TRUE(reader);
    PointChunk chunk;
    auto first = (*reader)->read(chunk, 1000);
    ASSERT_TRUE(first);
    EXPECT_EQ(*first, 1000u);
    // The file loses its tail after the header was checked: record 50000 is cut in half.
    std::filesystem::resize_file(file, 2038 + 50000 * 34 + 17);
    Error error;
    for (;;) {
        auto n = (*reader)->read(chunk, 16384);
        if (!n) {
            error = n.error();
            break;
        }
        ASSERT_NE(*n, 0u) << "read to the end of a truncated file without error";
    }
    expectBadInputAt(error, 2038 + 50000 * 34, "record 50000 of 110000");
    auto after = (*reader)->read(chunk, 10);
    EXPECT_FALSE(after);
}

// Cut into parts on threads, a read of a file that shrank names the same first missing record
// as one thread does, whichever part hits the end.
TEST(LasMalformed, TruncatedWhileReadingInParts) {
    const auto dir = test::scratchDir("LasMalformed_TruncatedInParts");
    for (unsigned threads : {1u, 2u, 4u}) {
        SCOPED_TRACE(threads);
        const auto file = dir / ("shrinking-" + std::to_string(threads) + ".las");
        test::writeFile(file, original("las/autzen_trim.las"));
        auto reader = detail::openLas(file, threads);
        ASSERT_TRUE(reader);
        PointChunk chunk;
        ASSERT_TRUE((*reader)->read(chunk, 1000));
        // Record 40000 is cut in half: inside the first read's second part or later.
        std::filesystem::resize_file(file, 2038 + 40000 * 34 + 17);
        auto n = (*reader)->read(chunk, 1u << 16);
        ASSERT_FALSE(n) << "read a truncated file without error";
        expectBadInputAt(n.error(), 2038 + 40000 * 34, "record 40000 of 110000");
        EXPECT_FALSE((*reader)->read(chunk, 10));
    }
}

TEST(LasMalformed, BogusHeaderSize) {
    std::string bytes = original("las/1.2-with-color.las");
    patch<std::uint16_t>(bytes, 94, 100);
    expectBadInputAt(openError("HeaderSizeSmall", bytes), 94, "smaller than the 227 bytes");
    std::string v14 = original("las/test1_4.las");
    patch<std::uint16_t>(v14, 94, 227);
    expectBadInputAt(openError("HeaderSizeSmall14", v14), 94,
                     "smaller than the 375 bytes of LAS 1.4");
    patch<std::uint16_t>(bytes, 94, 60000);
    expectBadInputAt(openError("HeaderSizeLarge", bytes), bytes.size(), "inside the LAS header");
}

TEST(LasMalformed, OffsetToPointData) {
    std::string bytes = original("las/1.2-with-color.las");
    patch<std::uint32_t>(bytes, 96, static_cast<std::uint32_t>(bytes.size() + 1));
    expectBadInputAt(openError("OffsetPastEof", bytes), 96, "beyond the end of the file");
    patch<std::uint32_t>(bytes, 96, 200);
    expectBadInputAt(openError("OffsetInHeader", bytes), 96, "inside the 227-byte header");
}

TEST(LasMalformed, RecordLengthShorterThanFormat) {
    std::string bytes = original("las/1.2-with-color.las");
    patch<std::uint16_t>(bytes, 105, 30);
    expectBadInputAt(openError("RecordLength", bytes), 105,
                     "shorter than the 34 bytes of point format 3");
    std::string v14 = original("las/autzen_trim_7.las");
    patch<std::uint16_t>(v14, 105, 0);
    expectBadInputAt(openError("RecordLengthZero", v14), 105, "point format 7");
}

TEST(LasMalformed, BadScales) {
    const std::string bytes = original("las/1.2-with-color.las");
    const double bad[] = {0.0,
                          -0.01,
                          std::numeric_limits<double>::quiet_NaN(),
                          std::numeric_limits<double>::infinity(),
                          1e9,
                          1e-15};
    for (int axis = 0; axis < 3; ++axis) {
        for (double s : bad) {
            SCOPED_TRACE(std::to_string(axis) + " " + std::to_string(s));
            std::string copy = bytes;
            patch<double>(copy, 131 + 8 * axis, s);
            expectBadInputAt(openError("BadScales", copy), 131 + 8 * axis, "scale");
        }
    }
}

TEST(LasMalformed, BadOffsets) {
    const std::string bytes = original("las/1.2-with-color.las");
    const double bad[] = {std::numeric_limits<double>::quiet_NaN(),
                          -std::numeric_limits<double>::infinity(),
                          std::numeric_limits<double>::max()};
    for (int axis = 0; axis < 3; ++axis) {
        for (double o : bad) {
            std::string copy = bytes;
            patch<double>(copy, 155 + 8 * axis, o);
            expectBadInputAt(openError("BadOffsets", copy), 155 + 8 * axis, "offset");
        }
    }
}

TEST(LasMalformed, PointCountLargerThanFile) {
    std::string bytes = original("las/1.2-with-color.las");
    patch<std::uint32_t>(bytes, 107, 1000000000u);
    expectBadInputAt(openError("CountLegacy", bytes), 107, "file holds at most 1065");
    std::string v14 = original("las/test1_4.las");
    patch<std::uint64_t>(v14, 247, std::numeric_limits<std::uint64_t>::max());
    expectBadInputAt(openError("Count64", v14), 247, "file holds at most 1000");
}

TEST(LasMalformed, UnknownPointFormat) {
    std::string bytes = original("las/1.2-with-color.las");
    patch<std::uint8_t>(bytes, 104, 11);
    expectBadInputAt(openError("Format11", bytes), 104, "unknown point data format 11");
}

TEST(LasMalformed, LazFlag) {
    // The compression flag hands the file to the LAZ reader, which finds no LASzip VLR.
    for (std::uint8_t flag : {std::uint8_t{0x80}, std::uint8_t{0x40}}) {
        std::string bytes = original("las/autzen_trim_7.las");
        patch<std::uint8_t>(bytes, 104, static_cast<std::uint8_t>(7 | flag));
        const Error e = openError("Laz", bytes);
        expectBadInputAt(e, 375, "no LASzip VLR");
        EXPECT_THAT(e.what, HasSubstr("not a LAZ file"));
    }
}

TEST(LasReader, LazNamedLasIsReadAsLaz) {
    const auto file = test::scratchDir("LasReader_LazNamedLas") / "autzen_trim.las";
    test::writeFile(file, original("laz/autzen_trim.laz"));
    auto info = scanCloud(file);
    ASSERT_TRUE(info) << info.error().message();
    EXPECT_EQ(info->header.format, "LAZ");
    EXPECT_EQ(info->points, 110000u);
}

TEST(LasMalformed, SignatureAndVersion) {
    std::string bytes = original("las/1.2-with-color.las");
    std::string noMagic = bytes;
    noMagic[0] = 'X';
    const auto file = test::scratchDir("LasMalformed_Signature") / "nomagic.las";
    test::writeFile(file, noMagic);
    auto direct = detail::openLas(file);
    ASSERT_FALSE(direct);
    expectBadInputAt(direct.error(), 0, "LASF");
    patch<std::uint8_t>(bytes, 25, 9);
    expectBadInputAt(openError("Version", bytes), 24, "1.9 is not supported");
}

TEST(LasMalformed, RandomHeaderCorruptionNeverCrashes) {
    // Flips random bytes of the header and VLR area of every file: each copy either opens and
    // reads to the end or fails with BadInput, never crashes or allocates from a bogus count.
    const LogLevel level = logLevel();
    setLogLevel(LogLevel::Error);  // broken VLR chains are warned about, hundreds of times here
    std::mt19937 rng(1234);
    int opened = 0;
    int rejected = 0;
    for (const LasCase& c : kCases) {
        const std::string bytes = original(c.file);
        const std::size_t pointOffset = peek<std::uint32_t>(bytes, 96);
        const auto file = test::scratchDir("LasMalformed_Random") / "fuzz.las";
        for (int round = 0; round < 60; ++round) {
            std::string copy = bytes;
            std::uniform_int_distribution<std::size_t> where(0, pointOffset - 1);
            for (int k = 0; k < 4; ++k) copy[where(rng)] = static_cast<char>(rng());
            if (round % 3 == 0)
                copy.resize(std::uniform_int_distribution<std::size_t>(0, copy.size())(rng));
            test::writeFile(file, copy);
            auto reader = openReader(file);
            if (!reader) {
                EXPECT_EQ(reader.error().kind, ErrorKind::BadInput) << reader.error().message();
                ++rejected;
                continue;
            }
            PointChunk chunk;
            std::uint64_t total = 0;
            for (;;) {
                auto n = (*reader)->read(chunk, 4096);
                ASSERT_TRUE(n) << n.error().message();
                if (*n == 0) break;
                total += *n;
                for (const glm::dvec3& p : chunk.position)
                    ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
            }
            EXPECT_EQ(total, *(*reader)->header().declaredPoints);
            ++opened;
        }
    }
    setLogLevel(level);
    // Both paths were taken: some corruptions are harmless (VLR text), others are caught.
    EXPECT_GT(opened, 50);
    EXPECT_GT(rejected, 50);
}

}  // namespace
}  // namespace pcvr::cloud
