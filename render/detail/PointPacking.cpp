#include "render/detail/PointPacking.h"

#include <algorithm>
#include <cmath>

namespace pcvr::render::detail {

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
        packRgb(
            n, [&](std::size_t i) { return points.rgb[i]; }, colorDepth == 16 ? 65535u : 255u,
            out.points.data());
    } else if (points.has(cloud::kIntensity) && points.intensity.size() == n) {
        const std::uint16_t top =
            n ? *std::max_element(points.intensity.begin(), points.intensity.end()) : 0;
        packIntensity(points.intensity, top <= 255 ? 255u : 65535u, out.points.data());
    } else {
        packHeight(
            n, [&](std::size_t i) { return points.position[i].z; }, bounds.min.z, bounds.max.z,
            out.points.data());
    }
    return out;
}

void packIntensity(std::span<const std::uint16_t> intensity, std::uint32_t maxValue,
                   PackedPoint* out) {
    for (std::size_t i = 0; i < intensity.size(); ++i) {
        const std::uint8_t g = scaleTo8(intensity[i], maxValue);
        out[i].rgba = {g, g, g, 255};
    }
}

}  // namespace pcvr::render::detail
