// LAZ encoder (layered, point formats 6-8): records encoded into chunks come back bit-exact from
// pcvr's decoder, for generated records that exercise every field and context switch and for
// the records of the real LAS/LAZ files in ../shared/data (legacy formats carried over into 6-8),
// in one chunk, in many chunks and in one-point chunks.

#include "cloud/io/LasWriter.h"
#include "cloud/io/detail/LasFormat.h"
#include "cloud/io/detail/LazCodec.h"
#include "cloud/io/detail/LazFile.h"
#include "core/ByteSource.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace pcvr::cloud {
namespace {

namespace laz = detail::laz;
namespace las = detail::las;
using las::load;
using las::store;

struct Records {
    int format = 6;
    std::size_t length = 30;
    std::vector<unsigned char> bytes;
    std::size_t count() const { return bytes.size() / length; }
};

/** Encodes records in chunks of `chunk` points, decodes every chunk, expects every byte back. */
void expectRoundTrip(const Records& r, std::size_t chunk) {
    const laz::Laszip z = laz::layeredFor(r.format, r.length, laz::kVariableChunkSize);
    ASSERT_EQ(laz::checkSupported(z, r.format, r.length), "");
    std::size_t differing = 0;
    for (std::size_t first = 0; first < r.count(); first += chunk) {
        const std::size_t n = std::min(chunk, r.count() - first);
        std::vector<unsigned char> encoded;
        laz::encodeChunk(z, r.length, r.bytes.data() + first * r.length, n, encoded);
        std::vector<unsigned char> decoded(n * r.length);
        ASSERT_EQ(laz::decodeChunk(z, r.length, encoded.data(), encoded.size(), n, decoded.data()),
                  "")
            << "chunk at point " << first;
        for (std::size_t i = 0; i < n; ++i)
            if (std::memcmp(decoded.data() + i * r.length, r.bytes.data() + (first + i) * r.length,
                            r.length) != 0 &&
                differing++ < 5)
                ADD_FAILURE() << "point " << first + i << " differs";
    }
    EXPECT_EQ(differing, 0u);
}

void expectRoundTrips(const Records& r) {
    ASSERT_GT(r.count(), 0u);
    SCOPED_TRACE("format " + std::to_string(r.format) + ", " + std::to_string(r.count()) +
                 " points");
    expectRoundTrip(r, r.count());
    expectRoundTrip(r, 997);
    expectRoundTrip(r, 7);
    // One-point chunks on the first few thousand points (each chunk starts fresh models).
    Records head = r;
    head.bytes.resize(std::min<std::size_t>(r.count(), 3000) * r.length);
    expectRoundTrip(head, 1);
}

/** Records that vary every field, with runs and jumps: channels switching (to new and to seen
 *  contexts), returns, class flags, GPS times that repeat, step, step back and jump beyond 32
 *  bits, grey and coloured RGB, NIR, extra bytes. */
Records generated(int format, std::size_t extra, std::size_t n, unsigned seed) {
    Records r;
    r.format = format;
    r.length = static_cast<std::size_t>(las::kLayouts[format].minRecordLength) + extra;
    r.bytes.assign(n * r.length, 0);
    std::mt19937 rng(seed);
    auto pick = [&](unsigned m) { return static_cast<unsigned>(rng() % m); };
    std::int32_t x = 1000, y = -5000, z = 300;
    double t = 3.0e8;
    unsigned channel = 0, ret = 1, returns = 1;
    std::uint16_t red = 100, green = 100, blue = 100;
    for (std::size_t i = 0; i < n; ++i) {
        unsigned char* p = r.bytes.data() + i * r.length;
        x += static_cast<std::int32_t>(pick(200)) - 100;
        y += static_cast<std::int32_t>(pick(50));
        z = pick(10) == 0 ? static_cast<std::int32_t>(rng()) : z + static_cast<int>(pick(7)) - 3;
        store(p, x);
        store(p + 4, y);
        store(p + 8, z);
        store(p + 12, static_cast<std::uint16_t>(pick(4) ? 500 + pick(40) : rng()));
        if (ret < returns && pick(4)) {
            ++ret;
        } else {
            returns = pick(8) == 0 ? pick(16) : 1 + pick(5);
            ret = pick(6) == 0 ? pick(16) : 1;
        }
        p[14] = static_cast<unsigned char>(ret | returns << 4);
        if (pick(40) == 0) channel = pick(4);
        p[15] = static_cast<unsigned char>((pick(8) == 0 ? pick(16) : 0) | channel << 4 |
                                           (pick(3) == 0 ? 1u : 0u) << 6 |
                                           (pick(50) == 0 ? 1u : 0u) << 7);
        p[16] = static_cast<unsigned char>(pick(3) ? 2 : pick(256));
        p[17] = static_cast<unsigned char>(pick(20) ? 0 : pick(256));
        store(p + 18, static_cast<std::int16_t>(pick(5) ? static_cast<int>(pick(60)) - 30
                                                        : static_cast<int>(rng() & 0xFFFF)));
        store(p + 20, static_cast<std::uint16_t>(pick(30) ? 7 : pick(65536)));
        switch (pick(12)) {
            case 0:
                t += 1.0e-5 * pick(1000);
                break;
            case 1:
                t -= 0.5;  // back in time
                break;
            case 2:
                t = 1.0e9 + pick(1000);  // a jump the 32-bit difference does not hold
                break;
            case 3:
                t = -t;
                break;
            case 4:
            case 5:
                break;  // the same time
            default:
                t += 1.0e-6;
        }
        store(p + 22, t);
        if (format >= 7) {
            if (pick(5) == 0) {
                red = static_cast<std::uint16_t>(rng());
                green = pick(2) ? red : static_cast<std::uint16_t>(rng());
                blue = pick(2) ? red : static_cast<std::uint16_t>(green + pick(300));
            } else if (pick(3) == 0) {
                red = green = blue = static_cast<std::uint16_t>(pick(65536));  // grey
            }
            store(p + 30, red);
            store(p + 32, green);
            store(p + 34, blue);
        }
        if (format == 8) store(p + 36, static_cast<std::uint16_t>(pick(3) ? red / 2 : rng()));
        for (std::size_t b = 0; b < extra; ++b)
            p[r.length - extra + b] = static_cast<unsigned char>(b == 0 ? i & 0xFF : pick(3));
    }
    return r;
}

TEST(LazEncoder, GeneratedRecordsOfFormats678ComeBackBitExact) {
    expectRoundTrips(generated(6, 0, 20000, 1));
    expectRoundTrips(generated(7, 0, 20000, 2));
    expectRoundTrips(generated(8, 0, 20000, 3));
    expectRoundTrips(generated(7, 3, 5000, 4));  // BYTE14: three extra bytes
}

TEST(LazEncoder, ConstantFieldsLeaveTheirLayersEmptyAndStillComeBack) {
    // Every field but x the same: only the coordinate layer holds bytes; the decoder keeps the
    // first point's values for the others.
    Records r = generated(8, 2, 1, 5);
    const std::vector<unsigned char> first = r.bytes;
    for (int i = 1; i < 300; ++i) {
        r.bytes.insert(r.bytes.end(), first.begin(), first.end());
        store(r.bytes.data() + i * r.length, i * 3);
    }
    expectRoundTrips(r);
    const laz::Laszip z = laz::layeredFor(8, r.length, laz::kVariableChunkSize);
    std::vector<unsigned char> encoded;
    laz::encodeChunk(z, r.length, r.bytes.data(), r.count(), encoded);
    // 9 POINT14 layers, RGB, NIR, 2 extra bytes: 13 sizes after the raw point and the count.
    const unsigned char* sizes = encoded.data() + r.length + 4;
    EXPECT_GT(load<std::uint32_t>(sizes), 0u);
    for (int i = 1; i < 13; ++i) EXPECT_EQ(load<std::uint32_t>(sizes + 4 * i), 0u) << i;
}

TEST(LazEncoder, OnePointChunkIsTheRawPointAndDecodes) {
    const Records r = generated(7, 0, 1, 6);
    const laz::Laszip z = laz::layeredFor(7, r.length, laz::kVariableChunkSize);
    std::vector<unsigned char> encoded;
    laz::encodeChunk(z, r.length, r.bytes.data(), 1, encoded);
    ASSERT_GE(encoded.size(), r.length + 4);
    EXPECT_EQ(std::memcmp(encoded.data(), r.bytes.data(), r.length), 0);
    EXPECT_EQ(load<std::uint32_t>(encoded.data() + r.length), 1u);
    std::vector<unsigned char> decoded(r.length);
    EXPECT_EQ(laz::decodeChunk(z, r.length, encoded.data(), encoded.size(), 1, decoded.data()), "");
    EXPECT_EQ(decoded, r.bytes);
}

/** The records of a real file: LAS read as stored, LAZ through pcvr's decoder, legacy formats
 *  (0-3) carried over field by field into 6 (no colour) or 7, channels from the point source
 *  so that the contexts switch on real data. */
Records recordsOf(const std::string& file) {
    Records r;
    const std::string bytes = test::readFile(file);
    const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
    std::vector<unsigned char> raw;
    int format = b[las::kPointFormat] & 0x3F;
    std::size_t length = load<std::uint16_t>(b + las::kRecordLength);
    if (b[las::kPointFormat] & 0x80) {
        auto lazFile =
            detail::parseLaz(memoryBytes(file, std::vector<unsigned char>(b, b + bytes.size())));
        EXPECT_TRUE(lazFile) << lazFile.error().message();
        if (!lazFile) return r;
        for (const detail::Chunk& c : lazFile->chunks) {
            const std::size_t at = raw.size();
            raw.resize(at + c.points * length);
            EXPECT_EQ(laz::decodeChunk(lazFile->laszip, length, b + c.offset, c.bytes, c.points,
                                       raw.data() + at),
                      "");
        }
    } else {
        const std::uint64_t count = b[las::kVersionMinor] >= 4
                                        ? load<std::uint64_t>(b + las::kCount64)
                                        : load<std::uint32_t>(b + las::kLegacyCount);
        const auto offset = load<std::uint32_t>(b + las::kOffsetToPoints);
        raw.assign(b + offset, b + offset + count * length);
    }
    if (format >= 6) {
        r.format = format;
        r.length = length;
        r.bytes = std::move(raw);
        return r;
    }
    const las::PointLayout& f = las::kLayouts[format];
    r.format = f.rgb >= 0 ? 7 : 6;
    r.length = static_cast<std::size_t>(las::kLayouts[r.format].minRecordLength);
    const std::size_t n = raw.size() / length;
    r.bytes.assign(n * r.length, 0);
    for (std::size_t i = 0; i < n; ++i) {
        const unsigned char* s = raw.data() + i * length;
        unsigned char* d = r.bytes.data() + i * r.length;
        std::memcpy(d, s, 14);
        d[14] = static_cast<unsigned char>((s[14] & 7) | ((s[14] >> 3) & 7) << 4);
        const unsigned pointSource = load<std::uint16_t>(s + 18);
        d[15] = static_cast<unsigned char>((s[15] >> 5) | (pointSource & 3) << 4 | (s[14] & 0xC0));
        d[16] = s[15] & 0x1F;
        d[17] = s[17];
        store(d + 18, static_cast<std::int16_t>(static_cast<signed char>(s[16]) * 100));
        store(d + 20, static_cast<std::uint16_t>(pointSource));
        if (f.gpsTime >= 0) std::memcpy(d + 22, s + f.gpsTime, 8);
        if (f.rgb >= 0) std::memcpy(d + 30, s + f.rgb, 6);
    }
    return r;
}

TEST(LazEncoder, RealFilesRecordsComeBackBitExact) {
    for (const std::string f :
         {"las/autzen_trim.las", "las/autzen_trim_7.las", "las/1.2-with-color.las",
          "las/epsg_4326.las", "las/mvk-thin.las", "las/test1_4.las", "laz/autzen_trim.laz",
          "laz/1.2-with-color.copc.laz"}) {
        SCOPED_TRACE(f);
        expectRoundTrips(recordsOf(test::sharedData(f).string()));
    }
    for (const std::string f : {"autzen_clip_native.copc.laz", "autzen_clip_4326.copc.laz"}) {
        SCOPED_TRACE(f);
        expectRoundTrips(recordsOf(test::sourcePath("tests/cloud/data/" + f).string()));
    }
}

TEST(LazEncoder, CompressesRealPointsLikeLaszip) {
    // autzen_trim_7.las (110,000 points, format 7, 3,960,000 bytes of records): 597,121 bytes
    // in chunks of 50,000; LASzip's own autzen_trim.laz of the same points takes 603,353. The
    // bound leaves room for changes of the encoder's free choices, not for a broken model.
    const Records r = recordsOf(test::sharedData("las/autzen_trim_7.las").string());
    const laz::Laszip z = laz::layeredFor(r.format, r.length, 50000);
    std::size_t total = 0;
    for (std::size_t first = 0; first < r.count(); first += 50000) {
        std::vector<unsigned char> encoded;
        laz::encodeChunk(z, r.length, r.bytes.data() + first * r.length,
                         std::min<std::size_t>(50000, r.count() - first), encoded);
        total += encoded.size();
    }
    EXPECT_LT(total, r.bytes.size() / 5) << total << " of " << r.bytes.size() << " bytes";
}

/** The records of every chunk of a LAZ file, decoded by pcvr. */
std::vector<unsigned char> decodedRecords(const std::filesystem::path& file) {
    auto bytes = openFileBytes(file);
    EXPECT_TRUE(bytes) << bytes.error().message();
    if (!bytes) return {};
    auto laz = detail::parseLaz(*bytes);
    EXPECT_TRUE(laz) << laz.error().message();
    if (!laz) return {};
    std::vector<unsigned char> out;
    for (const detail::Chunk& c : laz->chunks) {
        std::vector<unsigned char> chunk(c.bytes);
        EXPECT_TRUE((*bytes)->read(c.offset, chunk.data(), chunk.size()));
        const std::size_t at = out.size();
        out.resize(at + c.points * laz->layout.recordLength);
        EXPECT_EQ(laz::decodeChunk(laz->laszip, laz->layout.recordLength, chunk.data(),
                                   chunk.size(), c.points, out.data() + at),
                  "");
    }
    return out;
}

/** The reference file: 401 generated format 8 records (seed 7) written by LasWriter as LAZ in
 *  chunks of 100 (the last chunk one point), scale 0.01. */
constexpr std::size_t kReferencePoints = 401;
Status writeReference(const std::filesystem::path& file) {
    const Records r = generated(8, 0, kReferencePoints, 7);
    LasWriteOptions o;
    o.pointFormat = 8;
    o.compressed = true;
    o.chunkPoints = 100;
    o.scale = glm::dvec3(0.01);
    auto w = LasWriter::create(file, o);
    if (!w) return w.error();
    PCVR_TRY((*w)->writeRecords(r.bytes.data(), r.count()));
    return (*w)->close();
}

TEST(LazEncoder, LasWriterKeepsEveryByteOfTheRecordsItCompresses) {
    const auto file = test::scratchDir("LazEncoder_Records") / "records.laz";
    ASSERT_TRUE(writeReference(file));
    EXPECT_EQ(decodedRecords(file), generated(8, 0, kReferencePoints, 7).bytes);
}

TEST(LazEncoder, LaszipDecodesWhatPcvrWroteToTheSameFields) {
    // tests/cloud/data/pcvr_format8.laz is writeReference's file; its CSV is LASzip's decode
    // of it, every field (tests/cloud/data/README.md). pcvr's decode of the committed file must
    // give the records it was written from and LASzip's fields.
    const std::vector<unsigned char> records =
        decodedRecords(test::sourcePath("tests/cloud/data/pcvr_format8.laz"));
    ASSERT_EQ(records, generated(8, 0, kReferencePoints, 7).bytes);
    std::istringstream csv(
        test::readFile(test::sourcePath("tests/cloud/data/pcvr_format8.laszip.csv")));
    std::string line;
    std::getline(csv, line);
    EXPECT_EQ(line,
              "X,Y,Z,intensity,return_number,number_of_returns,classification_flags,"
              "scanner_channel,scan_direction_flag,edge_of_flight_line,classification,user_data,"
              "scan_angle,point_source_ID,gps_time,R,G,B,NIR");
    std::size_t n = 0;
    for (; std::getline(csv, line) && !line.empty(); ++n) {
        ASSERT_LT(n, kReferencePoints);
        const unsigned char* p = records.data() + n * 38;
        std::ostringstream mine;
        char gps[64];
        std::snprintf(gps, sizeof gps, "%.17g", load<double>(p + 22));
        mine << load<std::int32_t>(p) << ',' << load<std::int32_t>(p + 4) << ','
             << load<std::int32_t>(p + 8) << ',' << load<std::uint16_t>(p + 12) << ','
             << (p[14] & 15) << ',' << (p[14] >> 4) << ',' << (p[15] & 15) << ','
             << ((p[15] >> 4) & 3) << ',' << ((p[15] >> 6) & 1) << ',' << (p[15] >> 7) << ','
             << int{p[16]} << ',' << int{p[17]} << ',' << load<std::int16_t>(p + 18) << ','
             << load<std::uint16_t>(p + 20) << ',' << gps << ',' << load<std::uint16_t>(p + 30)
             << ',' << load<std::uint16_t>(p + 32) << ',' << load<std::uint16_t>(p + 34) << ','
             << load<std::uint16_t>(p + 36);
        ASSERT_EQ(line, mine.str()) << "point " << n;
    }
    EXPECT_EQ(n, kReferencePoints);
}

}  // namespace
}  // namespace pcvr::cloud
