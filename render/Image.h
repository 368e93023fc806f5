#pragma once
// 8-bit images for screenshots and golden-image tests, read and written through OpenImageIO.

#include "core/Result.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace pcvr::render {

/** Interleaved 8-bit pixels, rows top to bottom; pixels.size() == width * height * channels. */
struct Image {
    int width = 0;
    int height = 0;
    int channels = 0;  ///< 1 (grey), 2 (grey, alpha), 3 (RGB) or 4 (RGBA)
    std::vector<std::uint8_t> pixels;

    /** Channel c of pixel (x, y), y counted from the top. Bounds are the caller's contract. */
    std::uint8_t at(int x, int y, int c) const {
        return pixels[(static_cast<std::size_t>(y) * width + x) * channels + c];
    }
    bool valid() const {
        return width > 0 && height > 0 && channels >= 1 && channels <= 4 &&
               pixels.size() == static_cast<std::size_t>(width) * height * channels;
    }
};

/** Writes image as PNG: to a temporary name in the same folder, then renamed over path, so that a
 *  reader never sees half a file. Error when the image is not valid() or the folder is missing or
 *  not writable. */
Status writePng(const std::filesystem::path& path, const Image& image);

/** Formats encodeImage writes. */
enum class ImageFormat { Png, Jpeg };

/** The image encoded in memory as PNG (every channel) or JPEG (the first three channels, at
 *  jpegQuality 1..100), through OpenImageIO. Error when the image is not valid(), the quality is
 *  out of range or the encoder fails. */
Result<std::vector<std::uint8_t>> encodeImage(const Image& image, ImageFormat format,
                                              int jpegQuality = 90);

/** Reads any image OpenImageIO reads (PNG, ...), converted to 8 bits per channel; images with more
 *  than 4 channels keep the first 4. BadInput error for files that are missing, malformed or larger
 *  than kMaxImagePixels. */
Result<Image> readImage(const std::filesystem::path& path);

/** Images larger than this (pixels) are refused by readImage. */
constexpr std::size_t kMaxImagePixels = std::size_t{1} << 28;

/** How two images differ. */
struct ImageDiff {
    bool sameShape = false;           ///< same width, height and channel count
    std::size_t differingPixels = 0;  ///< pixels with any channel off by more than the tolerance
    double differingFraction = 0.0;   ///< differingPixels / pixel count (1 when shapes differ)
    int maxDifference = 0;            ///< largest per-channel difference over all pixels (0..255)
    /** RGB, same size as the inputs when sameShape: red where pixels differ, the first image
     *  dimmed to a quarter of its grey level elsewhere. Empty when shapes differ. */
    Image diffImage;

    /** True when the shapes match and at most maxPixels pixels differ. */
    bool within(std::size_t maxPixels) const { return sameShape && differingPixels <= maxPixels; }
};

/** Compares a and b pixel by pixel: a pixel differs when any channel differs by more than
 *  perChannelTolerance (0..255). Write ImageDiff::diffImage with writePng to inspect. */
ImageDiff compareImages(const Image& a, const Image& b, int perChannelTolerance);

}  // namespace pcvr::render
