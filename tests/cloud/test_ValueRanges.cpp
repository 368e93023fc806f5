// The ranges colours are mapped through: percentiles that ignore outliers, the same bit for bit
// however the points are chunked, and from every point of a store's inputs (all tiles alike).

#include "cloud/io/ValueRanges.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace pcvr::cloud {
namespace {

PointChunk intensities(const std::vector<std::uint16_t>& values) {
    PointChunk c;
    c.reset(kIntensity);
    for (std::size_t i = 0; i < values.size(); ++i) {
        c.position.push_back({0.0, 0.0, static_cast<double>(i)});
        c.intensity.push_back(values[i]);
    }
    return c;
}

TEST(ValueRanges, PercentilesIgnoreOutliers) {
    // 12-bit intensities 17..2686 with 0.5 % stray values at both ends of the 16-bit range.
    std::vector<std::uint16_t> v;
    for (int i = 0; i < 10'000; ++i) v.push_back(static_cast<std::uint16_t>(17 + i % 2670));
    for (int i = 0; i < 50; ++i) v.push_back(0), v.push_back(65535);
    const ValueRanges r = rangesOf(intensities(v));
    ASSERT_TRUE(r.intensity);
    EXPECT_NEAR(r.intensity->lo, 17 + 0.005 * 2670, 30);
    EXPECT_NEAR(r.intensity->hi, 2686 - 0.005 * 2670, 30);
    EXPECT_FALSE(r.rgbWhite);  // no colour
    ASSERT_TRUE(r.z);
    EXPECT_EQ(r.z->lo, 100.0);  // nearest rank 101 of 10,100 heights 0, 1, 2...
    EXPECT_EQ(r.z->hi, 9998.0);
}

TEST(ValueRanges, FewValuesAndConstantOnes) {
    // 99.5 % of the points at 5: the percentiles meet, so the range is the extremes.
    std::vector<std::uint16_t> v(995, 5);
    v.insert(v.end(), 5, 100);
    EXPECT_EQ(rangesOf(intensities(v)).intensity, (ValueRange<std::uint16_t>{5, 100}));
    const ValueRanges flat = rangesOf(intensities(std::vector<std::uint16_t>(10, 700)));
    EXPECT_TRUE(flat.intensity->constant());
    PointChunk one = intensities({42});
    EXPECT_EQ(rangesOf(one).z, (ValueRange<double>{0.0, 0.0}));
    EXPECT_EQ(rangesOf(PointChunk{}), ValueRanges{});
}

TEST(ValueRanges, ColourWhitePointIsTheBrightestChannel) {
    PointChunk c;
    c.reset(kRgb);
    for (int i = 0; i < 2000; ++i) {
        c.position.push_back({0.0, 0.0, 0.0});
        c.rgb.push_back({static_cast<std::uint16_t>(i % 7), static_cast<std::uint16_t>(2 * i), 3});
    }
    // 99.9 % of the points have no channel above the 1998th green value.
    EXPECT_EQ(rangesOf(c).rgbWhite, 2 * 1997);
}

TEST(ValueRanges, SameBitForBitHoweverChunkedAndPastTheSampleLimit) {
    // More points than z samples kept: every 2nd, then 4th... point's height is kept.
    const std::size_t n = RangeAccumulator::kMaxZSamples * 2 + 12'345;
    PointChunk all;
    all.reset(kIntensity);
    std::mt19937 rng(5);
    std::normal_distribution<double> height(30.0, 8.0);
    for (std::size_t i = 0; i < n; ++i) {
        all.position.push_back({0.0, 0.0, height(rng)});
        all.intensity.push_back(static_cast<std::uint16_t>(rng() % 4096));
    }
    const ValueRanges whole = rangesOf(all);
    for (const std::size_t step : {std::size_t{1000}, std::size_t{65536}, n / 3 + 1}) {
        RangeAccumulator acc;
        for (std::size_t from = 0; from < n; from += step) {
            PointChunk part;
            part.reset(kIntensity);
            part.appendRange(all, from, std::min(step, n - from));
            acc.add(part);
        }
        EXPECT_EQ(acc.ranges(), whole) << step;
    }
    // The sample's percentiles are those of all heights within 5 cm (they spread over 8 m).
    std::vector<double> z;
    for (const glm::dvec3& p : all.position) z.push_back(p.z);
    std::sort(z.begin(), z.end());
    EXPECT_NEAR(whole.z->lo, z[n / 100], 0.05);
    EXPECT_NEAR(whole.z->hi, z[n * 99 / 100], 0.05);
}

}  // namespace
}  // namespace pcvr::cloud
