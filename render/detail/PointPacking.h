#pragma once
// CPU side of a cloud upload: double world positions to float offsets, attributes to RGBA8.

#include "cloud/io/Points.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace pcvr::render::detail {

/** One vertex as the GPU reads it: 16 bytes. */
struct PackedPoint {
    float offset[3];  ///< metres from the cloud origin
    std::array<std::uint8_t, 4> rgba;
};
static_assert(sizeof(PackedPoint) == 16);

struct PackedCloud {
    glm::dvec3 origin{0.0};  ///< centre of the points' bounds
    std::vector<PackedPoint> points;
};

/** See StereoRenderer::addCloud for the colour rules. */
PackedCloud packPoints(const cloud::PointChunk& points, int colorDepth);

/** The height ramp colour for t in [0, 1] (clamped): blue, cyan, green, yellow, red. */
std::array<std::uint8_t, 4> heightRamp(double t);

// The colour packer: plain clouds (packPoints) and store nodes (ChunkPool) choose a source per
// cloud and fill PackedPoint::rgba through these, so both draw the same value the same colour.

/** value / maxValue in 0..255, rounded; value clamped to maxValue; maxValue >= 1. */
inline std::uint8_t scaleTo8(std::uint32_t value, std::uint32_t maxValue) {
    const std::uint32_t v = value < maxValue ? value : maxValue;
    return static_cast<std::uint8_t>((v * 255u + maxValue / 2) / maxValue);
}

/** out[i].rgba from colorAt(i) (anything with r, g, b in 0..maxValue), opaque; maxValue >= 1. */
template <typename ColorAt>
void packRgb(std::size_t n, ColorAt colorAt, std::uint32_t maxValue, PackedPoint* out) {
    for (std::size_t i = 0; i < n; ++i) {
        const auto c = colorAt(i);
        out[i].rgba = {scaleTo8(c.r, maxValue), scaleTo8(c.g, maxValue), scaleTo8(c.b, maxValue),
                       255};
    }
}

/** out[i].rgba grey intensity[i] / maxValue, opaque; maxValue >= 1. */
void packIntensity(std::span<const std::uint16_t> intensity, std::uint32_t maxValue,
                   PackedPoint* out);

/** out[i].rgba the height ramp of zAt(i) (world metres) over [zMinM, zMaxM]; the ramp's middle
 *  for every point when the range is empty. */
template <typename ZAt>
void packHeight(std::size_t n, ZAt zAt, double zMinM, double zMaxM, PackedPoint* out) {
    const double range = zMaxM - zMinM;
    for (std::size_t i = 0; i < n; ++i)
        out[i].rgba = heightRamp(range > 0.0 ? (zAt(i) - zMinM) / range : 0.5);
}

}  // namespace pcvr::render::detail
