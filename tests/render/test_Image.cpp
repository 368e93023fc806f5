#include "render/Image.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

namespace pcvr::render {
namespace {

Image gradient(int width, int height, int channels) {
    Image image{width, height, channels, {}};
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            for (int c = 0; c < channels; ++c)
                image.pixels.push_back(static_cast<std::uint8_t>((x * 7 + y * 13 + c * 50) & 255));
    return image;
}

TEST(Image, PngRoundTripKeepsEveryByteAndRowOrder) {
    const auto dir = pcvr::test::scratchDir("image_roundtrip");
    for (int channels : {1, 3, 4}) {
        Image image = gradient(37, 21, channels);
        image.pixels[0] = 255;  // top-left marks the row order
        const auto path = dir / ("g" + std::to_string(channels) + ".png");
        ASSERT_TRUE(writePng(path, image).ok());
        auto back = readImage(path);
        ASSERT_TRUE(back.ok()) << back.error().message();
        EXPECT_EQ(back->width, 37);
        EXPECT_EQ(back->height, 21);
        EXPECT_EQ(back->channels, channels);
        EXPECT_EQ(back->pixels, image.pixels);
    }
    // Only the final files remain: the temporaries were renamed.
    int files = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        EXPECT_EQ(entry.path().extension(), ".png") << entry.path();
        ++files;
    }
    EXPECT_EQ(files, 3);
}

TEST(Image, EncodedPngAndJpegDecodeToTheImage) {
    const auto dir = pcvr::test::scratchDir("image_encode");
    // Smooth enough for JPEG to keep within a few levels.
    Image image{64, 32, 3, {}};
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 64; ++x)
            for (int c = 0; c < 3; ++c)
                image.pixels.push_back(static_cast<std::uint8_t>(x * 2 + c * 40 + y));
    auto png = encodeImage(image, ImageFormat::Png);
    ASSERT_TRUE(png.ok()) << png.error().message();
    ASSERT_GT(png->size(), 8u);
    EXPECT_EQ((*png)[1], 'P');
    pcvr::test::writeFile(dir / "e.png", std::string(png->begin(), png->end()));
    auto back = readImage(dir / "e.png");
    ASSERT_TRUE(back.ok()) << back.error().message();
    EXPECT_EQ(back->pixels, image.pixels);

    auto jpeg = encodeImage(image, ImageFormat::Jpeg, 95);
    ASSERT_TRUE(jpeg.ok()) << jpeg.error().message();
    EXPECT_EQ((*jpeg)[0], 0xFF);
    EXPECT_EQ((*jpeg)[1], 0xD8);
    pcvr::test::writeFile(dir / "e.jpg", std::string(jpeg->begin(), jpeg->end()));
    auto decoded = readImage(dir / "e.jpg");
    ASSERT_TRUE(decoded.ok()) << decoded.error().message();
    EXPECT_EQ(decoded->width, 64);
    EXPECT_EQ(decoded->height, 32);
    EXPECT_LE(compareImages(*decoded, image, 8).differingPixels, 0u);

    EXPECT_FALSE(encodeImage(image, ImageFormat::Jpeg, 0).ok());
    EXPECT_FALSE(encodeImage(Image{}, ImageFormat::Png).ok());
}

TEST(Image, WriteIntoMissingDirectoryIsAnError) {
    const auto dir = pcvr::test::scratchDir("image_missing");
    const auto path = dir / "no" / "such" / "dir" / "out.png";
    const Status s = writePng(path, gradient(4, 4, 3));
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.error().message().find("out.png"), std::string::npos) << s.error().message();
    EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(Image, WriteRejectsInvalidImage) {
    const auto dir = pcvr::test::scratchDir("image_invalid");
    Image bad = gradient(4, 4, 3);
    bad.pixels.pop_back();
    EXPECT_FALSE(writePng(dir / "bad.png", bad).ok());
    EXPECT_FALSE(writePng(dir / "empty.png", Image{}).ok());
}

TEST(Image, ReadMissingOrGarbageIsBadInput) {
    const auto dir = pcvr::test::scratchDir("image_read_bad");
    auto missing = readImage(dir / "absent.png");
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().kind, ErrorKind::BadInput);

    // A real PNG cut after its header, and bytes that are no image at all.
    const auto good = dir / "good.png";
    ASSERT_TRUE(writePng(good, gradient(64, 64, 3)).ok());
    const std::string bytes = pcvr::test::readFile(good);
    pcvr::test::writeFile(dir / "cut.png", bytes.substr(0, 60));
    pcvr::test::writeFile(dir / "junk.png", std::string(300, 'x'));
    for (const char* name : {"cut.png", "junk.png"}) {
        auto r = readImage(dir / name);
        ASSERT_FALSE(r.ok()) << name;
        EXPECT_EQ(r.error().kind, ErrorKind::BadInput);
    }
}

TEST(ImageCompare, CountsPixelsBeyondTolerance) {
    const Image a = gradient(10, 10, 4);
    Image b = a;
    b.pixels[(3 * 10 + 4) * 4 + 1] += 3;     // within a tolerance of 3
    b.pixels[(7 * 10 + 2) * 4 + 2] ^= 0x80;  // far off
    const ImageDiff strict = compareImages(a, b, 0);
    EXPECT_TRUE(strict.sameShape);
    EXPECT_EQ(strict.differingPixels, 2u);
    EXPECT_DOUBLE_EQ(strict.differingFraction, 0.02);
    EXPECT_EQ(strict.maxDifference, 128);
    const ImageDiff loose = compareImages(a, b, 3);
    EXPECT_EQ(loose.differingPixels, 1u);
    EXPECT_TRUE(loose.within(1));
    EXPECT_FALSE(loose.within(0));
    // The diff image marks the differing pixel red and nothing else.
    ASSERT_EQ(loose.diffImage.channels, 3);
    EXPECT_EQ(loose.diffImage.at(2, 7, 0), 255);
    EXPECT_EQ(loose.diffImage.at(2, 7, 1), 0);
    EXPECT_NE(loose.diffImage.at(4, 3, 1), 0);
    EXPECT_EQ(compareImages(a, a, 0).differingPixels, 0u);
}

TEST(ImageCompare, DifferentShapesNeverMatch) {
    const ImageDiff d = compareImages(gradient(10, 10, 4), gradient(10, 10, 3), 255);
    EXPECT_FALSE(d.sameShape);
    EXPECT_FALSE(d.within(1000));
    EXPECT_DOUBLE_EQ(d.differingFraction, 1.0);
    EXPECT_FALSE(compareImages(gradient(10, 9, 3), gradient(10, 10, 3), 255).sameShape);
}

}  // namespace
}  // namespace pcvr::render
