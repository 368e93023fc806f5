// Image metrics of the accuracy figures (render/ImageMetrics.h): PSNR, SSIM and holes against a
// reference, with the values they must take on images built for the purpose.

#include "render/ImageMetrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace pcvr::render {
namespace {

Image pattern(int width, int height, int offset = 0) {
    Image im{width, height, 4, {}};
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const auto v = static_cast<std::uint8_t>(40 + (x * 7 + y * 13) % 150 + offset);
            im.pixels.insert(im.pixels.end(), {v, static_cast<std::uint8_t>(255 - v), v, 255});
        }
    return im;
}

TEST(ImageMetrics, IdenticalImagesScorePerfectly) {
    const Image a = pattern(40, 30);
    EXPECT_EQ(psnrDb(a, a), std::numeric_limits<double>::infinity());
    EXPECT_DOUBLE_EQ(ssim(a, a), 1.0);
    const Image small = pattern(5, 4);  // smaller than one SSIM window
    EXPECT_DOUBLE_EQ(ssim(small, small), 1.0);
}

TEST(ImageMetrics, PsnrOfAKnownError) {
    // Every RGB channel off by 10: MSE 100, PSNR 10 log10(255^2 / 100) = 28.1308 dB (alpha is
    // not counted).
    const Image a = pattern(32, 32);
    Image b = a;
    for (std::size_t i = 0; i < b.pixels.size(); ++i)
        if (i % 4 != 3) b.pixels[i] = static_cast<std::uint8_t>(b.pixels[i] + 10);
    EXPECT_NEAR(psnrDb(a, b), 28.1308, 1e-3);
}

TEST(ImageMetrics, SsimFallsWithNoiseNotWithABrightnessShift) {
    const Image a = pattern(64, 48);
    std::mt19937 rng(5);
    double last = 1.0;
    for (int amplitude : {4, 16, 48}) {
        Image b = a;
        std::uniform_int_distribution<int> noise(-amplitude, amplitude);
        for (std::size_t i = 0; i < b.pixels.size(); ++i)
            if (i % 4 != 3)
                b.pixels[i] =
                    static_cast<std::uint8_t>(std::clamp(int(b.pixels[i]) + noise(rng), 0, 255));
        const double s = ssim(a, b);
        EXPECT_LT(s, last) << amplitude;
        EXPECT_GT(s, 0.0);
        last = s;
    }
    EXPECT_LT(last, 0.8);
    // A uniform brightness shift keeps structure: SSIM stays high while PSNR drops.
    const Image shifted = pattern(64, 48, 20);
    EXPECT_GT(ssim(a, shifted), 0.9);
    EXPECT_LT(psnrDb(a, shifted), 25.0);
}

TEST(ImageMetrics, ShapesThatDifferGiveNaN) {
    EXPECT_TRUE(std::isnan(psnrDb(pattern(8, 8), pattern(8, 9))));
    EXPECT_TRUE(std::isnan(ssim(pattern(8, 8), pattern(9, 8))));
    EXPECT_TRUE(std::isnan(ssim(Image{}, Image{})));
}

TEST(ImageMetrics, HolesCountBackgroundInsideTheReferenceSilhouette) {
    const Image image = pattern(4, 2);
    // Reference: six surface pixels, one background, one hidden-area mask.
    const std::vector<float> reference = {0.5f, 0.5f, 0.5f, 0.0f, 0.5f, 0.5f, 0.5f, 1.0f};
    // Frame: two of the six show background; background outside the silhouette and on the mask
    // does not count.
    const std::vector<float> frame = {0.5f, 0.0f, 0.4f, 0.0f, 0.0f, 0.5f, 0.5f, 0.0f};
    const Accuracy a = measureAccuracy(image, frame, image, reference);
    EXPECT_EQ(a.silhouettePixels, 6u);
    EXPECT_DOUBLE_EQ(a.holes, 2.0 / 6.0);
    EXPECT_EQ(a.psnrDb, std::numeric_limits<double>::infinity());
    // Nothing in the reference: no holes, defined.
    const std::vector<float> empty(8, 0.0f);
    EXPECT_EQ(measureAccuracy(image, frame, image, empty).holes, 0.0);
    EXPECT_EQ(measureAccuracy(image, frame, image, empty).silhouettePixels, 0u);
}

}  // namespace
}  // namespace pcvr::render
