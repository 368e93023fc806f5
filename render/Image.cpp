#include "render/Image.h"

#include "core/AtomicFile.h"
#include "core/Module.h"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

namespace pcvr::render {

namespace {
Error ioError(const std::filesystem::path& path, std::string what) {
    return Error{ErrorKind::Other, path.string(), "", std::move(what)};
}

// OpenImageIO lives in a module (render/oiio/ImageOiio.cpp) loaded on the first image read or
// written, so that a process that never touches an image never loads its 260 libraries.
struct ImageModule {
    int (*writePng)(const char*, int, int, int, const unsigned char*, char*, std::size_t) = nullptr;
    int (*open)(const char*, void**, int*, int*, int*, char*, std::size_t) = nullptr;
    int (*readPixels)(void*, int, unsigned char*, char*, std::size_t) = nullptr;
    void (*close)(void*) = nullptr;
    int (*encode)(const char*, int, int, int, const unsigned char*, int, unsigned char**,
                  std::size_t*, char*, std::size_t) = nullptr;
    void (*free)(unsigned char*) = nullptr;
    std::string error;  // why it could not be loaded
};

const ImageModule& imageModule() {
    static ImageModule module;
    static std::once_flag once;
    std::call_once(once, [] {
        void* lib = openModule(PCVR_IMAGE_MODULE_NAME, PCVR_IMAGE_MODULE_PATH, module.error);
        if (!lib) return;
        module.writePng =
            reinterpret_cast<decltype(module.writePng)>(::dlsym(lib, "pcvr_oiio_write_png"));
        module.open = reinterpret_cast<decltype(module.open)>(::dlsym(lib, "pcvr_oiio_open"));
        module.readPixels =
            reinterpret_cast<decltype(module.readPixels)>(::dlsym(lib, "pcvr_oiio_read_pixels"));
        module.close = reinterpret_cast<decltype(module.close)>(::dlsym(lib, "pcvr_oiio_close"));
        module.encode = reinterpret_cast<decltype(module.encode)>(::dlsym(lib, "pcvr_oiio_encode"));
        module.free = reinterpret_cast<decltype(module.free)>(::dlsym(lib, "pcvr_oiio_free"));
        if (!module.writePng || !module.open || !module.readPixels || !module.close ||
            !module.encode || !module.free)
            module.error = "the image module lacks its functions";
    });
    return module;
}
}  // namespace

Status writePng(const std::filesystem::path& path, const Image& image) {
    if (!image.valid()) return ioError(path, "not a valid image (size or channel count)");
    const ImageModule& m = imageModule();
    if (!m.error.empty()) return ioError(path, m.error);
    auto file = AtomicFile::create(path);
    if (!file) return file.error();
    // OpenImageIO writes the file itself, under the partial name; the format is PNG whatever
    // that name's extension says.
    char why[1024] = {};
    if (!m.writePng(file->partialPath().c_str(), image.width, image.height, image.channels,
                    image.pixels.data(), why, sizeof(why)))
        return ioError(path, why);
    return file->commit();
}

Result<std::vector<std::uint8_t>> encodeImage(const Image& image, ImageFormat format,
                                              int jpegQuality) {
    if (!image.valid()) return ioError("image", "not a valid image (size or channel count)");
    if (format == ImageFormat::Jpeg && (jpegQuality < 1 || jpegQuality > 100))
        return ioError("image", "JPEG quality " + std::to_string(jpegQuality) + " not in 1..100");
    const ImageModule& m = imageModule();
    if (!m.error.empty()) return ioError("image", m.error);
    char why[1024] = {};
    unsigned char* bytes = nullptr;
    std::size_t size = 0;
    if (!m.encode(format == ImageFormat::Jpeg ? "jpeg" : "png", image.width, image.height,
                  image.channels, image.pixels.data(), jpegQuality, &bytes, &size, why,
                  sizeof(why)))
        return ioError("image", why);
    std::vector<std::uint8_t> out(bytes, bytes + size);
    m.free(bytes);
    return out;
}

Result<Image> readImage(const std::filesystem::path& path) {
    const ImageModule& m = imageModule();
    if (!m.error.empty()) return ioError(path, m.error);
    char why[1024] = {};
    void* handle = nullptr;
    int width = 0, height = 0, channels = 0;
    if (!m.open(path.c_str(), &handle, &width, &height, &channels, why, sizeof(why)))
        return badInput(path.string(), "", why);
    if (width <= 0 || height <= 0 || channels <= 0) {
        m.close(handle);
        return badInput(path.string(), "header", "empty image");
    }
    const std::size_t pixels = static_cast<std::size_t>(width) * height;
    if (pixels > kMaxImagePixels) {
        m.close(handle);
        return badInput(path.string(), "header",
                        "image of " + std::to_string(width) + "x" + std::to_string(height) +
                            " pixels is too large");
    }
    Image image;
    image.width = width;
    image.height = height;
    image.channels = std::min(channels, 4);
    image.pixels.resize(pixels * image.channels);
    if (!m.readPixels(handle, image.channels, image.pixels.data(), why, sizeof(why)))
        return badInput(path.string(), "", why);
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
