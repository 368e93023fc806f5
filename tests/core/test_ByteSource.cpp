// Byte sources and the seekable istream over them: reads across blocks, large reads past the
// block, empty reads, and reads past the end that fail without touching the bytes beyond.

#include "core/ByteSource.h"

#include <gtest/gtest.h>

#include <numeric>

namespace pcvr {
namespace {

std::vector<unsigned char> counting(std::size_t n) {
    std::vector<unsigned char> v(n);
    std::iota(v.begin(), v.end(), static_cast<unsigned char>(0));
    return v;
}

TEST(ByteSourceStream, SmallAndLargeReadsGiveTheSourcesBytes) {
    const auto bytes = counting(1000);
    ByteSourceStream in(memoryBytes("counting", bytes), 64);
    std::vector<unsigned char> a(10), b(500);
    in.seekg(5);
    in.read(reinterpret_cast<char*>(a.data()), 10);   // inside one block
    in.read(reinterpret_cast<char*>(b.data()), 500);  // past the block: straight from the source
    ASSERT_TRUE(in.good());
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], bytes[5 + i]);
    for (std::size_t i = 0; i < b.size(); ++i) EXPECT_EQ(b[i], bytes[15 + i]);
    EXPECT_EQ(static_cast<std::streamoff>(in.tellg()), 515);
}

TEST(ByteSourceStream, AnEmptyReadIntoNoBufferIsNothing) {
    // A zero-length VLR body reads into an empty vector, whose data() may be null.
    ByteSourceStream in(memoryBytes("counting", counting(100)), 16);
    std::vector<unsigned char> none;
    in.read(reinterpret_cast<char*>(none.data()), 0);
    EXPECT_TRUE(in.good());
    EXPECT_EQ(in.gcount(), 0);
}

TEST(ByteSourceStream, AReadPastTheEndFailsWithWhatWasThere) {
    ByteSourceStream in(memoryBytes("counting", counting(100)), 16);
    in.seekg(90);
    std::vector<unsigned char> v(20, 0xEE);
    in.read(reinterpret_cast<char*>(v.data()), 20);
    EXPECT_TRUE(in.fail());
    EXPECT_EQ(in.gcount(), 10);
    EXPECT_EQ(v[9], 99);
    EXPECT_EQ(v[10], 0xEE);
}

TEST(ByteSource, ReadVectorChecksItsRangeBeforeAllocating) {
    const auto source = memoryBytes("counting", counting(100));
    auto ok = source->readVector(98, 2);
    ASSERT_TRUE(ok.ok());
    EXPECT_EQ((*ok)[1], 99);
    // A damaged length of 2^40 bytes is an error, not a terabyte allocation.
    auto past = source->readVector(10, std::size_t{1} << 40);
    ASSERT_FALSE(past.ok());
    EXPECT_NE(past.error().message().find("counting"), std::string::npos) << past.error().message();
}

}  // namespace
}  // namespace pcvr
