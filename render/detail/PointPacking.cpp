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

ColorSource colorSource(ColorMode mode, const ColorAttributes& has) {
    switch (mode) {
        case ColorMode::Auto:
            return has.rgb                                   ? ColorSource::Rgb
                   : has.intensity && !has.intensityConstant ? ColorSource::Intensity
                                                             : ColorSource::Elevation;
        case ColorMode::Rgb:
            return has.rgb ? ColorSource::Rgb : ColorSource::Elevation;
        case ColorMode::Intensity:
            return has.intensity ? ColorSource::Intensity : ColorSource::Elevation;
        case ColorMode::Classification:
            return has.classification ? ColorSource::Classification : ColorSource::Elevation;
        case ColorMode::Return:
            return has.returns ? ColorSource::Return : ColorSource::Elevation;
        case ColorMode::Elevation:
            return ColorSource::Elevation;
        case ColorMode::Constant:
            return ColorSource::Constant;
    }
    return ColorSource::Elevation;
}

IntensityRamp::IntensityRamp(double lo, double hi, double gamma) : mLo(lo), mHi(hi), mGrey(65536) {
    const double range = hi - lo;
    for (std::size_t v = 0; v < mGrey.size(); ++v) {
        const auto x = static_cast<double>(v);
        double t = range > 0.0 ? std::clamp((x - lo) / range, 0.0, 1.0)
                               : (x < lo ? 0.0 : (x > hi ? 1.0 : 0.5));
        if (gamma != 1.0) t = std::pow(t, 1.0 / gamma);
        mGrey[v] = static_cast<std::uint8_t>(std::lround(255.0 * t));
    }
}

ColorMapping colorMapping(const ColorSettings& settings, const cloud::ValueRanges& ranges,
                          const ColorAttributes& has, int colorDepth) {
    ColorMapping m;
    ColorAttributes attributes = has;
    attributes.intensityConstant =
        has.intensity && ranges.intensity && ranges.intensity->constant();
    m.source = colorSource(settings.mode, attributes);
    m.constant = settings.constant;
    if (colorDepth == 16) m.rgbMax = std::max<std::uint32_t>(255, ranges.rgbWhite.value_or(65535));
    const std::array<double, 2> intensity =
        settings.intensityRange
            ? *settings.intensityRange
            : (ranges.intensity ? std::array<double, 2>{double(ranges.intensity->lo),
                                                        double(ranges.intensity->hi)}
                                : std::array<double, 2>{0.0, 65535.0});
    m.intensity = IntensityRamp(intensity[0], intensity[1], settings.intensityGamma);
    if (settings.elevationRange) {
        m.zLo = (*settings.elevationRange)[0];
        m.zHi = (*settings.elevationRange)[1];
    } else if (ranges.z) {
        m.zLo = ranges.z->lo;
        m.zHi = ranges.z->hi;
    }
    return m;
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
    ColorAttributes has;
    has.rgb = points.has(cloud::kRgb) && points.rgb.size() == n;
    has.intensity = points.has(cloud::kIntensity) && points.intensity.size() == n;
    has.classification = points.has(cloud::kClassification) && points.classification.size() == n;
    has.returns = points.has(cloud::kReturnNumber) && points.returnNumber.size() == n;
    if (has.rgb && colorDepth != 8 && colorDepth != 16) colorDepth = cloud::colorDepthOf(points);
    const ColorMapping m = colorMapping(color, cloud::rangesOf(points), has, colorDepth);
    switch (m.source) {
        case ColorSource::Rgb:
            packRgb(
                n, [&](std::size_t i) { return points.rgb[i]; }, m.rgbMax, out.points.data());
            break;
        case ColorSource::Intensity:
            packIntensity(points.intensity, m.intensity, out.points.data());
            break;
        case ColorSource::Classification:
            packPalette(points.classification, classColor, out.points.data());
            break;
        case ColorSource::Return:
            packPalette(points.returnNumber, returnColor, out.points.data());
            break;
        case ColorSource::Constant:
            for (PackedPoint& p : out.points) p.rgba = constantColor(m.constant);
            break;
        case ColorSource::Elevation:
            packHeight(
                n, [&](std::size_t i) { return points.position[i].z; }, m.zLo, m.zHi,
                out.points.data());
            break;
    }
    return out;
}

void packIntensity(std::span<const std::uint16_t> intensity, const IntensityRamp& ramp,
                   PackedPoint* out) {
    for (std::size_t i = 0; i < intensity.size(); ++i) {
        const std::uint8_t g = ramp(intensity[i]);
        out[i].rgba = {g, g, g, 255};
    }
}

}  // namespace pcvr::render::detail
