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

ColorSource colorSource(ColorMode mode, bool rgb, bool intensity, bool classification,
                        bool returns) {
    switch (mode) {
        case ColorMode::Auto:
            return rgb ? ColorSource::Rgb
                       : (intensity ? ColorSource::Intensity : ColorSource::Elevation);
        case ColorMode::Rgb:
            return rgb ? ColorSource::Rgb : ColorSource::Elevation;
        case ColorMode::Intensity:
            return intensity ? ColorSource::Intensity : ColorSource::Elevation;
        case ColorMode::Classification:
            return classification ? ColorSource::Classification : ColorSource::Elevation;
        case ColorMode::Return:
            return returns ? ColorSource::Return : ColorSource::Elevation;
        case ColorMode::Elevation:
            return ColorSource::Elevation;
        case ColorMode::Constant:
            return ColorSource::Constant;
    }
    return ColorSource::Elevation;
}

std::array<std::uint8_t, 4> classColor(std::uint8_t c) {
    static constexpr std::uint8_t kPalette[19][3] = {
        {150, 150, 150},  // 0 created, never classified
        {200, 200, 200},  // 1 unclassified
        {166, 118, 64},   // 2 ground
        {150, 210, 100},  // 3 low vegetation
        {70, 170, 60},    // 4 medium vegetation
        {20, 105, 35},    // 5 high vegetation
        {220, 70, 55},    // 6 building
        {255, 0, 255},    // 7 low point (noise)
        {255, 255, 0},    // 8 model key point (LAS 1.0-1.3) / reserved
        {40, 95, 230},    // 9 water
        {130, 80, 50},    // 10 rail
        {90, 90, 90},     // 11 road surface
        {255, 200, 0},    // 12 overlap (LAS 1.0-1.3) / reserved
        {255, 255, 190},  // 13 wire guard
        {255, 235, 40},   // 14 wire conductor
        {170, 170, 255},  // 15 transmission tower
        {255, 150, 0},    // 16 wire connector
        {150, 120, 200},  // 17 bridge deck
        {255, 60, 190},   // 18 high noise
    };
    if (c < 19) return {kPalette[c][0], kPalette[c][1], kPalette[c][2], 255};
    // Reserved and user classes: a fixed colour per class, spread over the height ramp.
    return heightRamp(static_cast<double>((c * 37) % 256) / 255.0);
}

std::array<std::uint8_t, 4> returnColor(std::uint8_t r) {
    static constexpr std::uint8_t kPalette[6][3] = {{128, 128, 128}, {60, 200, 60}, {240, 210, 40},
                                                    {245, 130, 30},  {220, 40, 40}, {160, 50, 210}};
    const int i = r < 5 ? r : 5;
    return {kPalette[i][0], kPalette[i][1], kPalette[i][2], 255};
}

std::array<std::uint8_t, 4> constantColor(glm::vec3 rgb) {
    std::array<std::uint8_t, 4> out{0, 0, 0, 255};
    for (int c = 0; c < 3; ++c) {
        const float v = rgb[c] >= 0.0f ? std::min(rgb[c], 1.0f) : 0.0f;  // NaN fails >= 0
        out[c] = static_cast<std::uint8_t>(std::lround(v * 255.0f));
    }
    return out;
}

PackedCloud packPoints(const cloud::PointChunk& points, int colorDepth,
                       const ColorSettings& color) {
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
    const bool rgb = points.has(cloud::kRgb) && points.rgb.size() == n;
    const bool intensity = points.has(cloud::kIntensity) && points.intensity.size() == n;
    const bool cls = points.has(cloud::kClassification) && points.classification.size() == n;
    const bool returns = points.has(cloud::kReturnNumber) && points.returnNumber.size() == n;
    switch (colorSource(color.mode, rgb, intensity, cls, returns)) {
        case ColorSource::Rgb:
            if (colorDepth != 8 && colorDepth != 16) colorDepth = cloud::colorDepthOf(points);
            packRgb(
                n, [&](std::size_t i) { return points.rgb[i]; }, colorDepth == 16 ? 65535u : 255u,
                out.points.data());
            break;
        case ColorSource::Intensity: {
            const std::uint16_t top =
                n ? *std::max_element(points.intensity.begin(), points.intensity.end()) : 0;
            packIntensity(points.intensity, top <= 255 ? 255u : 65535u, out.points.data());
            break;
        }
        case ColorSource::Classification:
            packPalette(points.classification, classColor, out.points.data());
            break;
        case ColorSource::Return:
            packPalette(points.returnNumber, returnColor, out.points.data());
            break;
        case ColorSource::Constant:
            for (PackedPoint& p : out.points) p.rgba = constantColor(color.constant);
            break;
        case ColorSource::Elevation:
            packHeight(
                n, [&](std::size_t i) { return points.position[i].z; }, bounds.min.z, bounds.max.z,
                out.points.data());
            break;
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
