#include "render/detail/PointPacking.h"

#include <gtest/gtest.h>

#include <cmath>

namespace pcvr::render::detail {
namespace {

using Rgba = std::array<std::uint8_t, 4>;

cloud::PointChunk chunkWith(std::uint32_t mask, std::vector<glm::dvec3> positions) {
    cloud::PointChunk c;
    c.reset(mask);
    c.position = std::move(positions);
    return c;
}

TEST(PointPacking, OffsetsAreFromBoundsCentreFormedInDouble) {
    // At 5e6 m a float steps by 0.5 m; offsets formed in double keep the centimetres.
    const glm::dvec3 base{5e6, -5e6, 120.0};
    auto c = chunkWith(0, {base + glm::dvec3(-1.25, 0.0, 0.0), base + glm::dvec3(1.25, 0.02, 0.5),
                           base + glm::dvec3(0.01, -0.02, -0.5)});
    const PackedCloud packed = packPoints(c, 0);
    EXPECT_EQ(packed.origin, base);
    ASSERT_EQ(packed.points.size(), 3u);
    EXPECT_FLOAT_EQ(packed.points[0].offset[0], -1.25f);
    EXPECT_FLOAT_EQ(packed.points[1].offset[1], 0.02f);
    EXPECT_FLOAT_EQ(packed.points[2].offset[0], 0.01f);
    EXPECT_FLOAT_EQ(packed.points[2].offset[2], -0.5f);
    // What naive float world coordinates would have kept of that centimetre:
    EXPECT_NE(static_cast<float>(base.x + 0.01) - static_cast<float>(base.x), 0.01f);
}

TEST(PointPacking, RgbScaledByColourDepth) {
    auto c = chunkWith(cloud::kRgb, {{0, 0, 0}, {1, 0, 0}});
    c.rgb = {{255, 128, 0}, {65535, 32896, 257}};
    const PackedCloud deep = packPoints(c, 16);
    EXPECT_EQ(deep.points[0].rgba, (Rgba{1, 0, 0, 255}));
    EXPECT_EQ(deep.points[1].rgba, (Rgba{255, 128, 1, 255}));
    // Detected depth: a value above 255 means 16 bits.
    EXPECT_EQ(packPoints(c, 0).points[1].rgba, deep.points[1].rgba);

    c.rgb = {{255, 128, 0}, {10, 20, 30}};
    const PackedCloud shallow = packPoints(c, 8);
    EXPECT_EQ(shallow.points[0].rgba, (Rgba{255, 128, 0, 255}));
    EXPECT_EQ(shallow.points[1].rgba, (Rgba{10, 20, 30, 255}));
    EXPECT_EQ(packPoints(c, 3).points[1].rgba, shallow.points[1].rgba);
}

TEST(PointPacking, IntensityAsGreyThroughTheDataOwnRange) {
    // A 12-bit scan (17..2686, the common range of national lidar) with a few outliers: its
    // 1st to 99th percentile spans black to white, not 0..65535 (which drew it almost black).
    auto c = chunkWith(cloud::kIntensity, {});
    for (int i = 0; i < 1000; ++i) {
        c.position.push_back({0.0, 0.0, double(i)});
        c.intensity.push_back(static_cast<std::uint16_t>(17 + (2686 - 17) * i / 999));
    }
    c.intensity[0] = 0;
    c.intensity[999] = 65535;
    const PackedCloud packed = packPoints(c, 8);
    EXPECT_EQ(packed.points[0].rgba, (Rgba{0, 0, 0, 255}));
    EXPECT_EQ(packed.points[999].rgba, (Rgba{255, 255, 255, 255}));
    double mean = 0.0;
    for (const PackedPoint& p : packed.points) mean += p.rgba[0] / 1000.0;
    EXPECT_NEAR(mean, 127.5, 4.0);
    // Fixed by hand, and brightened by a gamma.
    ColorSettings fixed;
    fixed.mode = ColorMode::Intensity;
    fixed.intensityRange = std::array<double, 2>{0.0, 4095.0};
    EXPECT_EQ(packPoints(c, 8, fixed).points[500].rgba[0],
              std::lround(255.0 * c.intensity[500] / 4095.0));
    fixed.intensityGamma = 2.0;
    EXPECT_EQ(packPoints(c, 8, fixed).points[500].rgba[0],
              std::lround(255.0 * std::sqrt(c.intensity[500] / 4095.0)));
    // Constant intensity tells nothing: auto colours by height, intensity asked for is mid-grey.
    auto flat = chunkWith(cloud::kIntensity, {{0, 0, 0}, {0, 0, 1}});
    flat.intensity = {900, 900};
    EXPECT_EQ(packPoints(flat, 8).points[1].rgba, heightRamp(1.0));
    fixed.intensityRange.reset();
    fixed.intensityGamma = 1.0;
    EXPECT_EQ(packPoints(flat, 8, fixed).points[1].rgba, (Rgba{128, 128, 128, 255}));
}

TEST(PointPacking, SixteenBitColourAndHeightsThroughTheirRange) {
    // 16-bit colour that never passes 4095 (a 12-bit camera): its white point is full bright.
    auto c = chunkWith(cloud::kRgb, {});
    for (int i = 0; i < 1000; ++i) {
        c.position.push_back({0.0, 0.0, 100.0 + 0.01 * i});
        c.rgb.push_back({static_cast<std::uint16_t>(4 * i), 300, 0});
    }
    c.position[0].z = -500.0;  // a stray echo far below
    const PackedCloud packed = packPoints(c, 16);
    EXPECT_EQ(packed.points[999].rgba[0], 255);
    EXPECT_GE(packed.points[500].rgba[0], 127);
    ColorSettings height;
    height.mode = ColorMode::Elevation;
    // The outlier does not squeeze the ramp: the 1st to 99th percentile spans blue to red.
    const PackedCloud ramp = packPoints(c, 16, height);
    EXPECT_EQ(ramp.points[0].rgba, heightRamp(0.0));
    EXPECT_EQ(ramp.points[999].rgba, heightRamp(1.0));
    // Nearest ranks of 1000 heights: the 10th (100.09 m) and the 990th (109.89 m).
    const double lo = c.position[9].z, hi = c.position[989].z;
    EXPECT_EQ(ramp.points[500].rgba, heightRamp((c.position[500].z - lo) / (hi - lo)));
    height.elevationRange = std::array<double, 2>{100.0, 120.0};
    EXPECT_EQ(packPoints(c, 16, height).points[999].rgba, heightRamp(9.99 / 20.0));
}

TEST(PointPacking, HeightRampWithoutColourOrIntensity) {
    auto c = chunkWith(0, {{0, 0, 10}, {0, 0, 15}, {0, 0, 20}});
    const PackedCloud packed = packPoints(c, 0);
    EXPECT_EQ(packed.points[0].rgba, (Rgba{0, 0, 255, 255}));
    EXPECT_EQ(packed.points[1].rgba, (Rgba{0, 255, 0, 255}));
    EXPECT_EQ(packed.points[2].rgba, (Rgba{255, 0, 0, 255}));
    EXPECT_EQ(heightRamp(std::nan("")), heightRamp(0.0));
    EXPECT_EQ(heightRamp(7.0), heightRamp(1.0));
    // A flat cloud sits mid-ramp.
    auto flat = chunkWith(0, {{0, 0, 3}, {1, 1, 3}});
    EXPECT_EQ(packPoints(flat, 0).points[0].rgba, heightRamp(0.5));
}

TEST(PointPacking, ColourModesChooseTheirAttribute) {
    auto c =
        chunkWith(cloud::kRgb | cloud::kIntensity | cloud::kClassification | cloud::kReturnNumber,
                  {{0, 0, 0}, {0, 0, 10}});
    c.rgb = {{255, 0, 0}, {0, 0, 255}};
    c.intensity = {100, 200};
    c.classification = {2, 6};
    c.returnNumber = {1, 3};
    const auto packed = [&](ColorMode mode) {
        ColorSettings color;
        color.mode = mode;
        color.constant = {0.0f, 0.5f, 1.0f};
        return packPoints(c, 8, color).points;
    };
    EXPECT_EQ(packed(ColorMode::Auto)[0].rgba, (Rgba{255, 0, 0, 255}));
    EXPECT_EQ(packed(ColorMode::Rgb)[1].rgba, (Rgba{0, 0, 255, 255}));
    EXPECT_EQ(packed(ColorMode::Intensity)[0].rgba, (Rgba{0, 0, 0, 255}));
    EXPECT_EQ(packed(ColorMode::Intensity)[1].rgba, (Rgba{255, 255, 255, 255}));
    EXPECT_EQ(packed(ColorMode::Classification)[0].rgba, classColor(2));
    EXPECT_EQ(packed(ColorMode::Classification)[1].rgba, classColor(6));
    EXPECT_EQ(packed(ColorMode::Return)[1].rgba, returnColor(3));
    EXPECT_EQ(packed(ColorMode::Elevation)[0].rgba, heightRamp(0.0));
    EXPECT_EQ(packed(ColorMode::Elevation)[1].rgba, heightRamp(1.0));
    EXPECT_EQ(packed(ColorMode::Constant)[0].rgba, (Rgba{0, 128, 255, 255}));
}

TEST(PointPacking, MissingAttributesFallBackToElevation) {
    auto c = chunkWith(0, {{0, 0, 0}, {0, 0, 10}});
    for (const ColorMode mode :
         {ColorMode::Rgb, ColorMode::Intensity, ColorMode::Classification, ColorMode::Return}) {
        ColorSettings color;
        color.mode = mode;
        EXPECT_EQ(packPoints(c, 8, color).points[1].rgba, heightRamp(1.0)) << nameOf(mode);
    }
}

TEST(PointPacking, PalettesAreDistinctAndDefinedForEveryValue) {
    // The ASPRS classes a survey reads most: ground, vegetation, building, water, noise.
    const std::vector<std::uint8_t> classes = {1, 2, 3, 4, 5, 6, 7, 9, 17, 18};
    for (std::size_t i = 0; i < classes.size(); ++i)
        for (std::size_t j = i + 1; j < classes.size(); ++j)
            EXPECT_NE(classColor(classes[i]), classColor(classes[j]))
                << int(classes[i]) << " " << int(classes[j]);
    EXPECT_EQ(classColor(2), (Rgba{166, 118, 64, 255}));  // ground is brown
    for (int v = 0; v < 256; ++v) {
        EXPECT_EQ(classColor(static_cast<std::uint8_t>(v))[3], 255);
        EXPECT_EQ(returnColor(static_cast<std::uint8_t>(v))[3], 255);
    }
    EXPECT_EQ(returnColor(9), returnColor(5));
    EXPECT_EQ(constantColor({std::nanf(""), -1.0f, 7.0f}), (Rgba{0, 0, 255, 255}));
}

TEST(PointPacking, EmptyChunk) {
    const PackedCloud packed = packPoints(cloud::PointChunk{}, 8);
    EXPECT_TRUE(packed.points.empty());
    EXPECT_EQ(packed.origin, glm::dvec3(0.0));
}

}  // namespace
}  // namespace pcvr::render::detail
