#pragma once
// CPU side of a cloud upload: double world positions to float offsets, attributes to RGBA8.

#include "cloud/Points.h"

#include <array>
#include <cstdint>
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

}  // namespace pcvr::render::detail
