#include "core/Units.h"

#include <gtest/gtest.h>

namespace pcvr {
namespace {

TEST(Units, ParsesMemorySizes) {
    EXPECT_EQ(*parseMemorySize("512M"), 512ull << 20);
    EXPECT_EQ(*parseMemorySize("1G"), 1ull << 30);
    EXPECT_EQ(*parseMemorySize("1.5GiB"), 3ull << 29);
    EXPECT_EQ(*parseMemorySize("64k"), 64ull << 10);
    EXPECT_EQ(*parseMemorySize("100000"), 100000ull);
    EXPECT_EQ(*parseMemorySize("2TB"), 2ull << 40);
    for (const char* bad : {"", "G", "1X", "-1G", "1.2.3M", "0", "1 G"}) {
        auto r = parseMemorySize(bad);
        EXPECT_FALSE(r.ok()) << bad;
        if (!r.ok()) {
            EXPECT_EQ(r.error().kind, ErrorKind::BadInput);
            EXPECT_EQ(r.error().file, "--max-memory");
        }
    }
    auto named = parseMemorySize("lots", "--cache");
    ASSERT_FALSE(named.ok());
    EXPECT_EQ(named.error().file, "--cache");
}

}  // namespace
}  // namespace pcvr
