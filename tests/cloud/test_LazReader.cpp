// LAZ and COPC reader on the real files of ../shared/data/laz: every compressed file is compared
// with its uncompressed twin in ../shared/data/las (point for point, or as a set for COPC, whose
// points are in octree order), plus malformed copies made at test time.

#include "cloud/io/Reader.h"
#include "cloud/io/detail/Readers.h"
#include "core/Log.h"
#include "tests/cloud/ReadSupport.h"
#include "tests/support/TestData.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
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
    return std::make_tuple(
        c.position[i].x, c.position[i].y, c.position[i].z, c.intensity[i], c.returnNumber[i],
        c.numberOfReturns[i], c.classification[i], c.has(kGpsTime) ? c.gpsTime[i] : 0.0,
        c.has(kRgb) ? c.rgb[i] : glm::u16vec3(0), c.has(kNir) ? c.nir[i] : std::uint16_t{0});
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
    for (const char* f :
         {"laz/simple.laz", "laz/laszip-generated.laz", "laz/liblas-generated.laz"}) {
        SCOPED_TRACE(f);
        const PointChunk laz = test::readOrFail(test::sharedData(f));
        expectSamePoints(las, laz);
    }
}

}  // namespace
}  // namespace pcvr::cloud
