#include "cloud/io/ValueRanges.h"

#include <algorithm>
#include <cmath>

namespace pcvr::cloud {
namespace {

constexpr std::size_t kBins = 65536;

/** The smallest value whose cumulative count reaches percentile of total (total > 0). */
std::uint16_t percentileOf(const std::vector<std::uint64_t>& hist, std::uint64_t total,
                           double percentile) {
    const auto wanted = std::max<std::uint64_t>(
        1, static_cast<std::uint64_t>(std::ceil(static_cast<double>(total) * percentile / 100.0)));
    std::uint64_t seen = 0;
    for (std::size_t v = 0; v < hist.size(); ++v) {
        seen += hist[v];
        if (seen >= wanted) return static_cast<std::uint16_t>(v);
    }
    return static_cast<std::uint16_t>(hist.size() - 1);
}

ValueRange<std::uint16_t> rangeOf(const std::vector<std::uint64_t>& hist, std::uint64_t total) {
    ValueRange<std::uint16_t> r{percentileOf(hist, total, kLowPercentile),
                                percentileOf(hist, total, kHighPercentile)};
    if (r.lo == r.hi) {
        std::size_t first = 0, last = hist.size() - 1;
        while (hist[first] == 0) ++first;
        while (hist[last] == 0) --last;
        r = {static_cast<std::uint16_t>(first), static_cast<std::uint16_t>(last)};
    }
    return r;
}

/** The value at percentile of sorted values (nearest rank; values not empty). */
double rankOf(const std::vector<double>& sorted, double percentile) {
    const auto n = static_cast<double>(sorted.size());
    const auto rank = static_cast<std::size_t>(std::max(1.0, std::ceil(n * percentile / 100.0)));
    return sorted[std::min(rank, sorted.size()) - 1];
}

}  // namespace

RangeAccumulator::RangeAccumulator() = default;

void RangeAccumulator::addZ(double z) {
    if (mPoints == 0) {
        mZMin = mZMax = z;
    } else {
        mZMin = std::min(mZMin, z);
        mZMax = std::max(mZMax, z);
    }
    if (mPoints % mStride == 0) {
        mZ.push_back(z);
        // Full: keep every other sample, which is every (2 * stride)-th point from the first.
        if (mZ.size() > kMaxZSamples) {
            std::size_t kept = 0;
            for (std::size_t i = 0; i < mZ.size(); i += 2) mZ[kept++] = mZ[i];
            mZ.resize(kept);
            mStride *= 2;
        }
    }
    ++mPoints;
}

void RangeAccumulator::add(const PointChunk& chunk) {
    const std::size_t n = chunk.size();
    if (chunk.has(kIntensity) && chunk.intensity.size() == n) {
        if (mIntensity.empty()) mIntensity.assign(kBins, 0);
        for (const std::uint16_t v : chunk.intensity) ++mIntensity[v];
        mIntensityPoints += n;
    }
    if (chunk.has(kRgb) && chunk.rgb.size() == n) {
        if (mRgb.empty()) mRgb.assign(kBins, 0);
        for (const glm::u16vec3& c : chunk.rgb) ++mRgb[std::max({c.r, c.g, c.b})];
        mRgbPoints += n;
    }
    for (const glm::dvec3& p : chunk.position) addZ(p.z);
}

ValueRanges RangeAccumulator::ranges() const {
    ValueRanges out;
    if (mIntensityPoints > 0) out.intensity = rangeOf(mIntensity, mIntensityPoints);
    if (mRgbPoints > 0) out.rgbWhite = percentileOf(mRgb, mRgbPoints, kWhitePercentile);
    if (mPoints > 0) {
        std::vector<double> sorted = mZ;
        std::sort(sorted.begin(), sorted.end());
        ValueRange<double> z{rankOf(sorted, kLowPercentile), rankOf(sorted, kHighPercentile)};
        if (z.lo == z.hi) z = {mZMin, mZMax};
        out.z = z;
    }
    return out;
}

ValueRanges rangesOf(const PointChunk& points) {
    RangeAccumulator acc;
    acc.add(points);
    return acc.ranges();
}

}  // namespace pcvr::cloud
