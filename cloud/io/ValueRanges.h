#pragma once
// The range a cloud's values actually hold (intensity, colour, height), robust to outliers: what
// colours are mapped through, so that a 12-bit intensity or a 16-bit colour that never reaches
// 65535 is not drawn almost black, and a few birds or noise points do not flatten a height ramp.

#include "cloud/io/Points.h"

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace pcvr::cloud {

/** The range colours are mapped through: lo..hi, the kLowPercentile..kHighPercentile share of
 *  the points' values, or their minimum and maximum where those percentiles meet (a cloud with
 *  few distinct values); lo <= hi. */
template <typename T>
struct ValueRange {
    T lo{};
    T hi{};
    /** Every point holds the same value. */
    bool constant() const { return lo == hi; }
    friend bool operator==(const ValueRange&, const ValueRange&) = default;
};

/** What RangeAccumulator found; a range is missing when the points lack the attribute (or, for
 *  z, when there are no points). */
struct ValueRanges {
    std::optional<ValueRange<std::uint16_t>> intensity;
    /** The white point of colours as stored (0..255 or 0..65535): kWhitePercentile of the points
     *  have no channel brighter. */
    std::optional<std::uint16_t> rgbWhite;
    std::optional<ValueRange<double>> z;  ///< world z, file units
    friend bool operator==(const ValueRanges&, const ValueRanges&) = default;
};

/** lo and hi of intensity and z are these percentiles (0..100) of the points' values. */
inline constexpr double kLowPercentile = 1.0;
inline constexpr double kHighPercentile = 99.0;
/** rgbWhite: this percentile of the points' brightest channel. */
inline constexpr double kWhitePercentile = 99.9;

/** Collects ranges over every point it is given, in order. Intensity and colour are exact
 *  (histograms of every 16-bit value); z percentiles come from every 2^k-th point (k the
 *  smallest that keeps at most kMaxZSamples), so that the same points in the same order give
 *  the same ranges bit for bit, however they are split into chunks. Not thread-safe. */
class RangeAccumulator {
  public:
    RangeAccumulator();
    /** Adds the chunk's intensity (if kIntensity), colour (if kRgb) and z. */
    void add(const PointChunk& chunk);
    /** The ranges of everything added so far. */
    ValueRanges ranges() const;
    std::uint64_t points() const { return mPoints; }

    static constexpr std::size_t kMaxZSamples = std::size_t{1} << 20;

  private:
    void addZ(double z);

    std::uint64_t mPoints = 0;
    std::vector<std::uint64_t> mIntensity;  ///< 65536 bins, empty until a chunk has intensity
    std::vector<std::uint64_t> mRgb;        ///< 65536 bins of the brightest channel
    std::uint64_t mIntensityPoints = 0;
    std::uint64_t mRgbPoints = 0;
    std::vector<double> mZ;  ///< every mStride-th z
    std::uint64_t mStride = 1;
    double mZMin = 0.0;
    double mZMax = 0.0;
};

/** The ranges of points (RangeAccumulator over them). */
ValueRanges rangesOf(const PointChunk& points);

}  // namespace pcvr::cloud
