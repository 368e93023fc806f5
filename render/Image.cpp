#include "render/Image.h"

#include "core/AtomicFile.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstdlib>

namespace pcvr::render {

namespace {
Error ioError(const std::filesystem::path& path, std::string what) {
    return Error{ErrorKind::Other, path.string(), "", std::move(what)};
}
}  // namespace

Status writePng(const std::filesystem::path& path, const Image& image) {
    if (!image.valid()) return ioError(path, "not a valid image (size or channel count)");
    auto file = AtomicFile::create(path);
    if (!file) return file.error();
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create("png");
    if (!out) return ioError(path, "no PNG writer: " + OIIO::geterror());
    OIIO::ImageSpec spec(image.width, image.height, image.channels, OIIO::TypeDesc::UINT8);
    // The pixels are straight (unassociated) alpha, as PNG stores them: no premultiply round trip.
    spec.attribute("oiio:UnassociatedAlpha", 1);
    // OpenImageIO writes the file itself, under the partial name; the format is PNG whatever
    // that name's extension says.
    if (!out->open(file->partialPath().string(), spec)) {
        std::string why = out->geterror();
        return ioError(path, "cannot create: " + (why.empty() ? "open failed" : why));
    }
    const bool written = out->write_image(OIIO::TypeDesc::UINT8, image.pixels.data());
    std::string why = out->geterror();
    const bool closed = out->close();
    if (!written || !closed) return ioError(path, "write failed: " + why);
    return file->commit();
}

Result<Image> readImage(const std::filesystem::path& path) {
    // Ask for alpha as stored; by default OpenImageIO premultiplies it on read.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path.string(), &config);
    if (!in) return badInput(path.string(), "", "cannot read image: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
        return badInput(path.string(), "header", "empty image");
    const std::size_t pixels = static_cast<std::size_t>(spec.width) * spec.height;
    if (pixels > kMaxImagePixels)
        return badInput(path.string(), "header",
                        "image of " + std::to_string(spec.width) + "x" +
                            std::to_string(spec.height) + " pixels is too large");
    Image image;
    image.width = spec.width;
    image.height = spec.height;
    image.channels = std::min(spec.nchannels, 4);
    image.pixels.resize(pixels * image.channels);
    if (!in->read_image(0, 0, 0, image.channels, OIIO::TypeDesc::UINT8, image.pixels.data()))
        return badInput(path.string(), "", "cannot decode image: " + in->geterror());
    in->close();
    return image;
}

ImageDiff compareImages(const Image& a, const Image& b, int perChannelTolerance) {
    ImageDiff diff;
    diff.sameShape = a.valid() && b.valid() && a.width == b.width && a.height == b.height &&
                     a.channels == b.channels;
    if (!diff.sameShape) {
        diff.differingPixels = std::max(a.pixels.size() / std::max(a.channels, 1),
                                        b.pixels.size() / std::max(b.channels, 1));
        diff.differingFraction = 1.0;
        diff.maxDifference = 255;
        return diff;
    }
    const std::size_t count = static_cast<std::size_t>(a.width) * a.height;
    const int channels = a.channels;
    diff.diffImage = Image{a.width, a.height, 3, std::vector<std::uint8_t>(count * 3)};
    for (std::size_t i = 0; i < count; ++i) {
        int worst = 0;
        int grey = 0;
        for (int c = 0; c < channels; ++c) {
            const int va = a.pixels[i * channels + c];
            worst = std::max(worst, std::abs(va - static_cast<int>(b.pixels[i * channels + c])));
            if (c < 3) grey += va;
        }
        diff.maxDifference = std::max(diff.maxDifference, worst);
        std::uint8_t* out = &diff.diffImage.pixels[i * 3];
        if (worst > perChannelTolerance) {
            ++diff.differingPixels;
            out[0] = 255;
            out[1] = 0;
            out[2] = 0;
        } else {
            const auto dim = static_cast<std::uint8_t>(grey / std::min(channels, 3) / 4);
            out[0] = out[1] = out[2] = dim;
        }
    }
    diff.differingFraction = static_cast<double>(diff.differingPixels) / static_cast<double>(count);
    return diff;
}

}  // namespace pcvr::render
