// LAZ and COPC reader on the real files of ../shared/data/laz: every compressed file is compared
// with its uncompressed twin in ../shared/data/las (point for point, or as a set for COPC, whose
// points are in octree order), plus malformed copies made at test time; layered files of several
// scanner channels against LASzip's own decode (tests/cloud/data).

#include "cloud/io/Reader.h"
#include "cloud/io/detail/Readers.h"
#include "core/Log.h"
#include "tests/cloud/ReadSupport.h"
#include "tests/support/TestData.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <sstream>
#include <tuple>

namespace pcvr::cloud {
namespace {

using ::testing::HasSubstr;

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

std::string original(const char* name) {
    return test::readFile(test::sharedData(name));
}

/** Point i of a chunk as one comparable tuple of every attribute. */
auto pointOf(const PointChunk& c, std::size_t i) {
    return std::make_tuple(c.position[i].x, c.position[i].y, c.position[i].z, c.intensity[i],
                           c.returnNumber[i], c.numberOfReturns[i], c.classification[i],
                           c.has(kGpsTime) ? c.gpsTime[i] : 0.0, c.has(kRgb) ? c.rgb[i].r : 0,
                           c.has(kRgb) ? c.rgb[i].g : 0, c.has(kRgb) ? c.rgb[i].b : 0,
                           c.has(kNir) ? c.nir[i] : 0);
}

void expectSamePoints(const PointChunk& a, const PointChunk& b) {
    ASSERT_EQ(a.size(), b.size());
    ASSERT_EQ(a.attributes, b.attributes);
    std::size_t differing = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (pointOf(a, i) != pointOf(b, i) && differing++ < 5) ADD_FAILURE() << "point " << i;
    EXPECT_EQ(differing, 0u);
}

/** Reads a whole file through openLaz with a given thread count and read size. */
PointChunk readLaz(const std::string& file, unsigned threads, std::size_t perRead) {
    auto reader = detail::openLaz(test::sharedData(file), threads);
    EXPECT_TRUE(reader) << reader.error().message();
    PointChunk all, chunk;
    if (!reader) return all;
    all.reset((*reader)->header().attributes);
    for (;;) {
        auto n = (*reader)->read(chunk, perRead);
        EXPECT_TRUE(n) << n.error().message();
        if (!n || *n == 0) break;
        all.append(chunk);
    }
    return all;
}

TEST(LazReader, AutzenTrimEqualsItsLasTwinPointForPoint) {
    const PointChunk las = test::readOrFail(test::sharedData("las/autzen_trim.las"));
    const PointChunk laz = test::readOrFail(test::sharedData("laz/autzen_trim.laz"));
    ASSERT_EQ(laz.size(), 110000u);
    expectSamePoints(las, laz);
}

TEST(LazReader, EveryWriterOfTheColourFileGivesItsPoints) {
    const PointChunk las = test::readOrFail(test::sharedData("las/1.2-with-color.las"));
    // LASzip 3.4 and 2.0 (point-wise chunked, item version 2) and LASzip 1.2 (one unchunked
    // stream, item version 1).
    for (const char* f : {"laz/simple.laz", "laz/laszip-generated.laz", "laz/liblas-generated.laz",
                          "laz/simple-laszip-compressor-version-1.2r0.laz"}) {
        SCOPED_TRACE(f);
        const PointChunk laz = test::readOrFail(test::sharedData(f));
        expectSamePoints(las, laz);
    }
}

TEST(LazReader, CopcHoldsTheColourFilesPointsAsASet) {
    // The COPC file is LAS 1.4 format 7 (layered codec, variable chunks) with the points of the
    // 1.2 format 3 file in octree order, under other offsets: positions are compared on the
    // files' common 0.01 grid, every other attribute exactly.
    const PointChunk las = test::readOrFail(test::sharedData("las/1.2-with-color.las"));
    const PointChunk copc = test::readOrFail(test::sharedData("laz/1.2-with-color.copc.laz"));
    ASSERT_EQ(copc.size(), las.size());
    ASSERT_EQ(copc.attributes, las.attributes);
    auto sorted = [](const PointChunk& c) {
        std::vector<decltype(pointOf(c, 0))> v;
        for (std::size_t i = 0; i < c.size(); ++i) {
            auto t = pointOf(c, i);
            std::get<0>(t) = std::round(std::get<0>(t) * 100);
            std::get<1>(t) = std::round(std::get<1>(t) * 100);
            std::get<2>(t) = std::round(std::get<2>(t) * 100);
            v.push_back(t);
        }
        std::sort(v.begin(), v.end());
        return v;
    };
    EXPECT_TRUE(sorted(las) == sorted(copc));
}

/** A file's points as LASzip's own decoder gives them: tests/cloud/data/NAME.laszip.csv
 *  (x,y,z,intensity,return_number,number_of_returns,classification,scanner_channel,gps_time,
 *  red,green,blue; see tests/cloud/data/README.md for how it was made). */
struct LaszipPoint {
    double x, y, z, gpsTime;
    unsigned intensity, returnNumber, numberOfReturns, classification, channel, r, g, b;
};
std::vector<LaszipPoint> laszipDecode(const std::string& name) {
    std::istringstream in(test::readFile(test::sourcePath("tests/cloud/data/" + name)));
    std::vector<LaszipPoint> points;
    std::string line;
    std::getline(in, line);  // the column names
    while (std::getline(in, line)) {
        LaszipPoint p{};
        EXPECT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%u,%u,%u,%u,%u,%lf,%u,%u,%u", &p.x, &p.y,
                              &p.z, &p.intensity, &p.returnNumber, &p.numberOfReturns,
                              &p.classification, &p.channel, &p.gpsTime, &p.r, &p.g, &p.b),
                  12)
            << line;
        points.push_back(p);
    }
    return points;
}

TEST(LazReader, LayeredFilesEqualLaszipsDecodeAcrossScannerChannels) {
    // Two COPC files of PDAL's tile-index tests (one chunk each, scanner channels 0 and 1
    // interleaved). Where a point switches the channel, LASzip's colour, NIR and extra-byte
    // layers switch context in a way of their own (cloud/io/detail/LazCodec.cpp, ItemContexts)
    // that its writer and laz-perf's follow too; a decoder that keeps one context per channel
    // decodes a third of these points' colours wrongly.
    for (const char* name : {"autzen_clip_native", "autzen_clip_4326"}) {
        SCOPED_TRACE(name);
        const PointChunk laz = test::readOrFail(
            test::sourcePath(std::string("tests/cloud/data/") + name + ".copc.laz"));
        const std::vector<LaszipPoint> ref = laszipDecode(std::string(name) + ".laszip.csv");
        ASSERT_EQ(laz.size(), ref.size());
        ASSERT_TRUE(laz.has(kRgb) && laz.has(kGpsTime));
        EXPECT_TRUE(std::any_of(ref.begin(), ref.end(), [](auto& p) { return p.channel == 1; }));
        std::size_t differing = 0;
        for (std::size_t i = 0; i < ref.size(); ++i) {
            const LaszipPoint& p = ref[i];
            const bool same =
                std::abs(laz.position[i].x - p.x) < 1e-9 &&
                std::abs(laz.position[i].y - p.y) < 1e-9 &&
                std::abs(laz.position[i].z - p.z) < 1e-9 && laz.intensity[i] == p.intensity &&
                laz.returnNumber[i] == p.returnNumber &&
                laz.numberOfReturns[i] == p.numberOfReturns &&
                laz.classification[i] == p.classification && laz.gpsTime[i] == p.gpsTime &&
                laz.rgb[i] == glm::u16vec3(p.r, p.g, p.b);
            if (!same && differing++ < 5) ADD_FAILURE() << "point " << i;
        }
        EXPECT_EQ(differing, 0u);
    }
}

TEST(LazReader, ThreadsAndReadSizesDoNotChangeThePoints) {
    const PointChunk one = readLaz("laz/autzen_trim.laz", 1, 1000);
    const PointChunk four = readLaz("laz/autzen_trim.laz", 4, 70000);
    ASSERT_EQ(one.size(), 110000u);
    expectSamePoints(one, four);
    expectSamePoints(readLaz("laz/1.2-with-color.copc.laz", 1, 7),
                     readLaz("laz/1.2-with-color.copc.laz", 3, 1u << 16));
}

TEST(LazReader, CrsNameAndUnitsAreTheLasTwins) {
    // Both Autzen files are in international feet; the LAZ header reports what the LAS one does.
    auto las = openReader(test::sharedData("las/autzen_trim.las"));
    auto laz = openReader(test::sharedData("laz/autzen_trim.laz"));
    ASSERT_TRUE(las && laz);
    const CloudHeader& a = (*las)->header();
    const CloudHeader& b = (*laz)->header();
    EXPECT_EQ(b.crs, a.crs);
    EXPECT_EQ(b.crsName, a.crsName);
    ASSERT_TRUE(a.units && b.units);
    EXPECT_EQ(b.units->horizontalM, a.units->horizontalM);
    EXPECT_EQ(b.units->verticalM, a.units->verticalM);
    EXPECT_EQ(b.units->horizontalName, a.units->horizontalName);
    EXPECT_DOUBLE_EQ(*b.units->horizontalM, 0.3048);
}

TEST(LazReader, HeadersSayHowTheFilesAreCompressed) {
    auto autzen = openReader(test::sharedData("laz/autzen_trim.laz"));
    ASSERT_TRUE(autzen) << autzen.error().message();
    const CloudHeader& a = (*autzen)->header();
    EXPECT_EQ(a.format, "LAZ");
    EXPECT_EQ(a.version, "1.2");
    EXPECT_EQ(a.pointFormat, 3);
    EXPECT_EQ(a.declaredPoints, 110000u);
    EXPECT_TRUE(a.crs);
    ASSERT_TRUE(a.laz.has_value());
    EXPECT_EQ(a.laz->compressor, "pointwise chunked");
    EXPECT_EQ(a.laz->chunkSize, 50000u);
    EXPECT_EQ(a.laz->chunks, 3u);
    EXPECT_EQ(a.laz->items, (std::vector<std::string>{"POINT10 v2", "GPSTIME11 v2", "RGB12 v2"}));
    EXPECT_FALSE(a.copc.has_value());

    auto old = openReader(test::sharedData("laz/simple-laszip-compressor-version-1.2r0.laz"));
    ASSERT_TRUE(old) << old.error().message();
    ASSERT_TRUE((*old)->header().laz.has_value());
    EXPECT_EQ((*old)->header().laz->compressor, "pointwise");
    EXPECT_EQ((*old)->header().laz->laszipVersion, "1.2r0");
    EXPECT_EQ((*old)->header().laz->chunks, 1u);

    auto copc = openReader(test::sharedData("laz/1.2-with-color.copc.laz"));
    ASSERT_TRUE(copc) << copc.error().message();
    const CloudHeader& c = (*copc)->header();
    EXPECT_EQ(c.version, "1.4");
    EXPECT_EQ(c.pointFormat, 7);
    EXPECT_EQ(c.attributes,
              kIntensity | kReturnNumber | kNumberOfReturns | kClassification | kGpsTime | kRgb);
    EXPECT_TRUE(c.crs);
    ASSERT_TRUE(c.laz.has_value());
    EXPECT_EQ(c.laz->compressor, "layered chunked");
    EXPECT_EQ(c.laz->chunkSize, 0u);  // variable
    EXPECT_EQ(c.laz->items, (std::vector<std::string>{"POINT14 v3", "RGB14 v3"}));
    ASSERT_TRUE(c.copc.has_value());
    EXPECT_EQ(c.copc->nodePoints, 1065u);
    EXPECT_EQ(c.copc->nodes, c.laz->chunks);  // one chunk per node with points
    EXPECT_GE(c.copc->maxLevel, 1);
    EXPECT_EQ(c.copc->hierarchyPages, 1u);
    EXPECT_GT(c.copc->halfSize, 0.0);
    EXPECT_GT(c.copc->spacing, 0.0);
    ASSERT_TRUE(c.headerBounds.has_value());
    // The root cube (centre +- half size) holds the data.
    for (int a = 0; a < 3; ++a) {
        EXPECT_LE(c.copc->center[a] - c.copc->halfSize, c.headerBounds->min[a] + 1e-6)
            << "axis " << a;
        EXPECT_GE(c.copc->center[a] + c.copc->halfSize, c.headerBounds->max[a] - 1e-6)
            << "axis " << a;
    }
}

// ---------------------------------------------------------------------------------------------
// Malformed copies

/** Writes bytes to a scratch .laz file; the error of opening and reading it whole. */
Error lazError(const std::string& test, const std::string& bytes) {
    const auto file = test::scratchDir("LazMalformed_" + test) / "copy.laz";
    test::writeFile(file, bytes);
    return test::errorOf(file);
}

void expectBadInput(const Error& e, const std::string& where, const std::string& what) {
    EXPECT_EQ(e.kind, ErrorKind::BadInput) << e.message();
    if (!where.empty()) {
        EXPECT_EQ(e.where, where) << e.message();
    }
    EXPECT_THAT(e.message(), HasSubstr(what));
}

std::size_t laszipVlrBody(const std::string& bytes) {
    const std::size_t userId = bytes.find("laszip encoded");
    EXPECT_NE(userId, std::string::npos);
    return userId - 2 + 54;
}

TEST(LazMalformed, Truncated) {
    const std::string bytes = original("laz/autzen_trim.laz");
    const auto pointOffset = peek<std::uint32_t>(bytes, 96);
    for (std::size_t size : {std::size_t{300000}, std::size_t{pointOffset + 4}}) {
        SCOPED_TRACE(size);
        expectBadInput(lazError("Truncated", bytes.substr(0, size)),
                       "byte " + std::to_string(pointOffset), "chunk table");
    }
    expectBadInput(lazError("TruncatedHeader", bytes.substr(0, 100)), "byte 100",
                   "inside the LAS header");
}

TEST(LazMalformed, DamagedChunkTable) {
    const std::string bytes = original("laz/autzen_trim.laz");
    const auto table =
        static_cast<std::size_t>(peek<std::int64_t>(bytes, peek<std::uint32_t>(bytes, 96)));
    std::string version = bytes;
    patch<std::uint32_t>(version, table, 7);
    expectBadInput(lazError("TableVersion", version), "byte " + std::to_string(table),
                   "chunk table version 7");
    std::string count = bytes;
    patch<std::uint32_t>(count, table + 4, 5);
    expectBadInput(lazError("TableCount", count), "byte " + std::to_string(table + 4),
                   "lists 5 chunks");
    std::string entries = bytes;
    for (std::size_t i = table + 8; i < entries.size(); ++i) entries[i] = '\xff';
    expectBadInput(lazError("TableEntries", entries), "", "chunk");
}

TEST(LazMalformed, DamagedChunkNamesItsIndex) {
    // autzen_trim.laz has three chunks of about 200 KB after byte 2152: byte 300000 is in chunk 1.
    std::string bytes = original("laz/autzen_trim.laz");
    for (std::size_t i = 300000; i < 300016; ++i) bytes[i] = static_cast<char>(bytes[i] ^ 0x5A);
    expectBadInput(lazError("Chunk", bytes), "", "chunk 1 of 3 is damaged");

    // The COPC file's first chunk: raw point (36 bytes) after the 8-byte table offset, then the
    // chunk's own point count.
    std::string copc = original("laz/1.2-with-color.copc.laz");
    const auto pointOffset = peek<std::uint32_t>(copc, 96);
    patch<std::uint32_t>(copc, pointOffset + 8 + 36, 999999);
    expectBadInput(lazError("CopcChunk", copc), "byte " + std::to_string(pointOffset + 8),
                   "chunk 0 of ");
    EXPECT_THAT(lazError("CopcChunk", copc).what, HasSubstr("999999"));
}

TEST(LazMalformed, BadLaszipVlr) {
    const std::string bytes = original("laz/simple.laz");
    const std::size_t body = laszipVlrBody(bytes);
    std::string items = bytes;
    patch<std::uint16_t>(items, body + 32, 40);
    expectBadInput(lazError("VlrItems", items), "byte " + std::to_string(body), "lists 40 items");
    std::string version = bytes;
    patch<std::uint16_t>(version, body + 34 + 4, 7);  // first item's version
    expectBadInput(lazError("ItemVersion", version), "byte " + std::to_string(body),
                   "POINT10 version 7");
    std::string compressor = bytes;
    patch<std::uint16_t>(compressor, body, 9);
    expectBadInput(lazError("Compressor", compressor), "", "compressor 9 is unknown");
    // Items of another point format, or one kind twice: GPSTIME11 where RGB12 belongs.
    std::string mismatch = bytes;
    patch<std::uint16_t>(mismatch, body + 34 + 12, 7);
    patch<std::uint16_t>(mismatch, body + 34 + 14, 8);
    patch<std::uint16_t>(mismatch, 105, 36);
    expectBadInput(lazError("ItemsOfFormat", mismatch), "byte " + std::to_string(body),
                   "(POINT10, GPSTIME11, GPSTIME11) are not those of point format 3");
    std::string noVlr = bytes;
    noVlr[body - 54 + 2] = 'X';
    expectBadInput(lazError("NoVlr", noVlr), "", "no LASzip VLR");
    expectBadInput(lazError("Uncompressed", original("las/1.2-with-color.las")), "byte 104",
                   "lacks the LAZ compression bit");
}

TEST(LazMalformed, UnsupportedItemsSaySo) {
    // Waveform packets (point formats 4, 5, 9, 10) are not decoded.
    std::string bytes = original("laz/simple.laz");
    patch<std::uint16_t>(bytes, laszipVlrBody(bytes) + 34 + 6, 9);  // second item: WAVEPACKET13
    const Error e = lazError("Wavepacket", bytes);
    expectBadInput(e, "", "WAVEPACKET13 version 2 at position 1 is not supported");
    EXPECT_THAT(e.what, HasSubstr("(yet)"));
}

TEST(LazMalformed, DamagedCopcHierarchy) {
    std::string copc = original("laz/1.2-with-color.copc.laz");
    const std::size_t info = copc.find("copc") - 2 + 54;
    patch<std::uint64_t>(copc, info + 40, 1u << 30);  // root hierarchy page offset
    expectBadInput(lazError("CopcHierarchy", copc), "byte " + std::to_string(1u << 30),
                   "COPC hierarchy page");
}

TEST(LazMalformed, RandomCorruptionNeverCrashes) {
    // Random bytes anywhere (header, VLRs, chunk bytes, chunk table) of a point-wise, a layered
    // and a LASzip 1.x file: each copy reads to the end or fails with BadInput, never crashes.
    const LogLevel level = logLevel();
    setLogLevel(LogLevel::Error);
    std::mt19937 rng(4321);
    int failed = 0;
    for (const char* f : {"laz/simple.laz", "laz/1.2-with-color.copc.laz",
                          "laz/simple-laszip-compressor-version-1.2r0.laz"}) {
        const std::string bytes = original(f);
        const auto file = test::scratchDir("LazMalformed_Random") / "fuzz.laz";
        for (int round = 0; round < 30; ++round) {
            std::string copy = bytes;
            std::uniform_int_distribution<std::size_t> where(0, copy.size() - 1);
            for (int k = 0; k < 1 + round % 4; ++k) copy[where(rng)] = static_cast<char>(rng());
            if (round % 5 == 0) copy.resize(where(rng));
            test::writeFile(file, copy);
            auto reader = openReader(file);
            if (!reader) {
                EXPECT_EQ(reader.error().kind, ErrorKind::BadInput) << reader.error().message();
                ++failed;
                continue;
            }
            PointChunk chunk;
            for (;;) {
                auto n = (*reader)->read(chunk, 500);
                if (!n) {
                    EXPECT_EQ(n.error().kind, ErrorKind::BadInput) << n.error().message();
                    ++failed;
                    break;
                }
                if (*n == 0) break;
            }
        }
    }
    setLogLevel(level);
    EXPECT_GT(failed, 25);  // most corruptions are noticed
}

}  // namespace
}  // namespace pcvr::cloud
