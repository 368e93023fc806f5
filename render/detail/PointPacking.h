#pragma once
// CPU side of a cloud upload: double world positions to float offsets, attributes to RGBA8.

#include "cloud/io/Points.h"
#include "cloud/io/ValueRanges.h"
#include "render/RenderSettings.h"

#include <algorithm>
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

/** What a cloud's colours come from once its attributes are known. */
enum class ColorSource { Rgb, Intensity, Classification, Return, Elevation, Constant };

/** The attributes a cloud holds, as colours choose among them. */
struct ColorAttributes {
    bool rgb = false;
    bool intensity = false;
    bool intensityConstant = false;  ///< every point has the same intensity
    bool classification = false;
    bool returns = false;
};

/** The source for mode given which attributes a cloud holds: Auto takes rgb, else intensity
 *  unless it is constant, else elevation; a mode whose attribute is missing falls back to
 *  elevation. */
ColorSource colorSource(ColorMode mode, const ColorAttributes& has);

/** Grey levels of 16-bit intensities: t = (v - lo) / (hi - lo) clamped to 0..1 (0.5 for v
 *  equal to lo = hi), then 255 * t^(1 / gamma), rounded; a table of every value. */
class IntensityRamp {
  public:
    /** lo <= hi; gamma > 0 (1: linear; above 1 brightens the middle greys). */
    IntensityRamp(double lo = 0.0, double hi = 65535.0, double gamma = 1.0);
    std::uint8_t operator()(std::uint16_t v) const { return mGrey[v]; }
    double lo() const { return mLo; }
    double hi() const { return mHi; }

  private:
    double mLo, mHi;
    std::vector<std::uint8_t> mGrey;  ///< 65536 entries
};

/** How one cloud's (or one store's) values become colours, the same for all of its points. */
struct ColorMapping {
    ColorSource source = ColorSource::Elevation;
    /** Rgb: colour values as stored at or above this are full bright (>= 1). */
    std::uint32_t rgbMax = 255;
    IntensityRamp intensity;
    double zLo = 0.0;  ///< Elevation: the ramp runs from blue at zLo ...
    double zHi = 0.0;  ///< ... to red at zHi (world z)
    glm::vec3 constant{1.0f};
};

/** The mapping for a cloud holding these attributes whose values span ranges (RangeAccumulator),
 *  colour stored at colorDepth (8 or 16): intensity through its range (or the settings' fixed
 *  one) and gamma; 16-bit colour scaled so that its white point is full bright; heights through
 *  their range (or the settings' fixed one). */
ColorMapping colorMapping(const ColorSettings& settings, const cloud::ValueRanges& ranges,
                          const ColorAttributes& has, int colorDepth);

/** See StereoRenderer::addCloud for the colour rules; the mapping comes from the points' own
 *  ranges (colorMapping). */
PackedCloud packPoints(const cloud::PointChunk& points, int colorDepth,
                       const ColorSettings& color = {});

/** The ASPRS class palette (LAS 1.4 table 17: 2 ground brown, 5 high vegetation dark green, 6
 *  building red, 9 water blue...); classes without a standard meaning get a fixed ramp colour. */
std::array<std::uint8_t, 4> classColor(std::uint8_t classification);
/** Return number 1 green, 2 yellow, 3 orange, 4 red, 5 and later purple, 0 (none) grey. */
std::array<std::uint8_t, 4> returnColor(std::uint8_t returnNumber);
/** linear 0..1 (clamped, NaN as 0) to opaque RGBA8. */
std::array<std::uint8_t, 4> constantColor(glm::vec3 rgb);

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

/** out[i].rgba the grey of intensity[i] under ramp, opaque. */
void packIntensity(std::span<const std::uint16_t> intensity, const IntensityRamp& ramp,
                   PackedPoint* out);

/** out[i].rgba = palette(values[i]) (classColor or returnColor). */
template <typename Palette>
void packPalette(std::span<const std::uint8_t> values, Palette palette, PackedPoint* out) {
    for (std::size_t i = 0; i < values.size(); ++i) out[i].rgba = palette(values[i]);
}

/** out[i].rgba the height ramp of zAt(i) (world metres) over [zMinM, zMaxM]; the ramp's middle
 *  for every point when the range is empty. */
template <typename ZAt>
void packHeight(std::size_t n, ZAt zAt, double zMinM, double zMaxM, PackedPoint* out) {
    const double range = zMaxM - zMinM;
    for (std::size_t i = 0; i < n; ++i)
        out[i].rgba = heightRamp(range > 0.0 ? (zAt(i) - zMinM) / range : 0.5);
}

/** Layers at upload (RenderSettings::layers): out[i]'s alpha byte becomes layer[i], the layer
 *  index the points' shader reads (kNoLayer: none; unlayered clouds keep 255 there too), and
 *  the points of a layer l with its own colour settings take the colours packWith(l) gives
 *  (a vector of PackedPoint in the same point order). layer has an entry per point of out. */
template <typename PackWith>
void applyLayers(const std::vector<LayerSettings>& layers, std::span<const std::uint8_t> layer,
                 PackedPoint* out, PackWith packWith) {
    for (std::size_t l = 0; l < layers.size(); ++l) {
        if (!layers[l].color || std::find(layer.begin(), layer.end(), l) == layer.end()) continue;
        const std::vector<PackedPoint> colored = packWith(l);
        for (std::size_t i = 0; i < layer.size(); ++i)
            if (layer[i] == l) out[i].rgba = colored[i].rgba;
    }
    for (std::size_t i = 0; i < layer.size(); ++i) out[i].rgba[3] = layer[i];
}

}  // namespace pcvr::render::detail
