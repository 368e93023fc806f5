#include "render/detail/PointPacking.h"

#include <algorithm>
#include <cmath>

namespace pcvr::render::detail {

namespace {
std::uint8_t scaleTo8(std::uint32_t value, std::uint32_t maxValue) {
    const std::uint32_t v = std::min(value, maxValue);
    return static_cast<std::uint8_t>((v * 255u + maxValue / 2) / maxValue);
}
}  // namespace

std::array<std::uint8_t, 4> heightRamp(double t) {
    static const double kStops[5][3] = {
        {0.0, 0.0, 1.0}, {0.0, 1.0, 1.0}, {0.0, 1.0, 0.0}, {1.0, 1.0, 0.0}, {1.0, 0.0, 0.0}};
    if (!(t >= 0.0)) t = 0.0;  // also catches NaN
    t = std::min(t, 1.0) * 4.0;
    const int i = std::min(static_cast<int>(t), 3);
    const double f = t - i;
    std::array<std::uint8_t, 4> out{0, 0, 0, 255};
    for (int c = 0; c < 3; ++c)
        out[c] = static_cast<std::uint8_t>(
            std::lround(255.0 * (kStops[i][c] + (kStops[i + 1][c] - kStops[i][c]) * f)));
    return out;
}

PackedCloud packPoints(const cloud::PointChunk& points, int colorDepth) {
    PackedCloud out;
    const std::size_t n = points.size();
    Box3d bounds;
    for (const glm::dvec3& p : points.position) bounds.extend(p);
    out.origin = bounds.center();
    out.points.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        // The subtraction happens in double: at 1e7 m a float has half-metre steps, an offset of a
        // few hundred metres keeps sub-millimetre ones.
        const glm::vec3 offset(points.position[i] - out.origin);
        out.points[i].offset[0] = offset.x;
        out.points[i].offset[1] = offset.y;
        out.points[i].offset[2] = offset.z;
    }
    if (points.has(cloud::kRgb) && points.rgb.size() == n) {
        if (colorDepth != 8 && colorDepth != 16) colorDepth = cloud::colorDepthOf(points);
        const std::uint32_t maxValue = colorDepth == 16 ? 65535u : 255u;
        for (std::size_t i = 0; i < n; ++i) {
            const glm::u16vec3 c = points.rgb[i];
            out.points[i].rgba = {scaleTo8(c.r, maxValue), scaleTo8(c.g, maxValue),
                                  scaleTo8(c.b, maxValue), 255};
        }
    } else if (points.has(cloud::kIntensity) && points.intensity.size() == n) {
        const std::uint16_t top =
            n ? *std::max_element(points.intensity.begin(), points.intensity.end()) : 0;
        const std::uint32_t maxValue = top <= 255 ? 255u : 65535u;
        for (std::size_t i = 0; i < n; ++i) {
            const std::uint8_t g = scaleTo8(points.intensity[i], maxValue);
            out.points[i].rgba = {g, g, g, 255};
        }
    } else {
        const double low = bounds.min.z;
        const double range = bounds.max.z - bounds.min.z;
        for (std::size_t i = 0; i < n; ++i) {
            const double t = range > 0.0 ? (points.position[i].z - low) / range : 0.5;
            out.points[i].rgba = heightRamp(t);
        }
    }
    return out;
}

}  // namespace pcvr::render::detail
