// The OpenImageIO side of render/Image.cpp, built as a module that Image.cpp loads on the first
// image it reads or writes: OpenImageIO brings some 260 shared libraries (codecs, GDAL, OpenCV)
// whose loading costs a process about 0.6 s of CPU, which every command that never touches an
// image (build, merge, info, gen) would otherwise pay at start. A C interface, so that nothing
// of the C++ standard library crosses the boundary.

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace {

void say(char* error, std::size_t size, const std::string& what) {
    if (size == 0) return;
    std::strncpy(error, what.c_str(), size - 1);
    error[size - 1] = '\0';
}

}  // namespace

extern "C" {

/** Writes 8-bit pixels as PNG to path (whatever its extension). 1 on success, else 0 with the
 *  reason in error. */
__attribute__((visibility("default"))) int pcvr_oiio_write_png(const char* path, int width,
                                                               int height, int channels,
                                                               const unsigned char* pixels,
                                                               char* error, std::size_t errorSize) {
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create("png");
    if (!out) {
        say(error, errorSize, "no PNG writer: " + OIIO::geterror());
        return 0;
    }
    OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT8);
    // The pixels are straight (unassociated) alpha, as PNG stores them: no premultiply round trip.
    spec.attribute("oiio:UnassociatedAlpha", 1);
    if (!out->open(path, spec)) {
        const std::string why = out->geterror();
        say(error, errorSize, "cannot create: " + (why.empty() ? "open failed" : why));
        return 0;
    }
    const bool written = out->write_image(OIIO::TypeDesc::UINT8, pixels);
    const std::string why = out->geterror();
    const bool closed = out->close();
    if (!written || !closed) {
        say(error, errorSize, "write failed: " + why);
        return 0;
    }
    return 1;
}

/** Opens an image and gives its size and channel count. 1 on success (then *handle is to be
 *  passed to pcvr_oiio_read_pixels or pcvr_oiio_close), else 0 with the reason in error. */
__attribute__((visibility("default"))) int pcvr_oiio_open(const char* path, void** handle,
                                                          int* width, int* height, int* channels,
                                                          char* error, std::size_t errorSize) {
    // Ask for alpha as stored; by default OpenImageIO premultiplies it on read.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path, &config);
    if (!in) {
        say(error, errorSize, "cannot read image: " + OIIO::geterror());
        return 0;
    }
    *width = in->spec().width;
    *height = in->spec().height;
    *channels = in->spec().nchannels;
    *handle = in.release();
    return 1;
}

/** Reads the first `channels` channels of every pixel as 8 bits into pixels and closes the
 *  image. 1 on success, else 0 with the reason in error. */
__attribute__((visibility("default"))) int pcvr_oiio_read_pixels(void* handle, int channels,
                                                                 unsigned char* pixels, char* error,
                                                                 std::size_t errorSize) {
    std::unique_ptr<OIIO::ImageInput> in(static_cast<OIIO::ImageInput*>(handle));
    if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT8, pixels)) {
        say(error, errorSize, "cannot decode image: " + in->geterror());
        return 0;
    }
    in->close();
    return 1;
}

/** Closes an image opened with pcvr_oiio_open without reading it. */
__attribute__((visibility("default"))) void pcvr_oiio_close(void* handle) {
    delete static_cast<OIIO::ImageInput*>(handle);
}

/** Encodes 8-bit pixels as format ("png" or "jpeg"; JPEG drops an alpha channel and takes quality
 *  1..100) into memory: *bytes (malloc'd, freed by pcvr_oiio_free) of *size bytes. 1 on success,
 *  else 0 with the reason in error. */
__attribute__((visibility("default"))) int pcvr_oiio_encode(
    const char* format, int width, int height, int channels, const unsigned char* pixels,
    int quality, unsigned char** bytes, std::size_t* size, char* error, std::size_t errorSize) {
    const std::string kind(format);
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(kind);
    if (!out) {
        say(error, errorSize, "no " + kind + " writer: " + OIIO::geterror());
        return 0;
    }
    std::vector<unsigned char> encoded;
    OIIO::Filesystem::IOVecOutput proxy(encoded);
    if (!out->supports("ioproxy") || !out->set_ioproxy(&proxy)) {
        say(error, errorSize, "the " + kind + " writer cannot write to memory");
        return 0;
    }
    // JPEG has no alpha: its first three channels only.
    const int written = kind == "jpeg" ? std::min(channels, 3) : channels;
    OIIO::ImageSpec spec(width, height, written, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:UnassociatedAlpha", 1);
    if (kind == "jpeg") spec.attribute("CompressionQuality", quality);
    if (!out->open(kind == "jpeg" ? "memory.jpg" : "memory.png", spec)) {
        say(error, errorSize, "cannot encode: " + out->geterror());
        return 0;
    }
    const bool ok = out->write_image(OIIO::TypeDesc::UINT8, pixels, channels);
    const std::string why = out->geterror();
    if (!out->close() || !ok) {
        say(error, errorSize, "encoding failed: " + why);
        return 0;
    }
    *bytes = static_cast<unsigned char*>(std::malloc(encoded.size()));
    if (!*bytes) {
        say(error, errorSize, "out of memory");
        return 0;
    }
    std::memcpy(*bytes, encoded.data(), encoded.size());
    *size = encoded.size();
    return 1;
}

/** Frees the bytes of pcvr_oiio_encode. */
__attribute__((visibility("default"))) void pcvr_oiio_free(unsigned char* bytes) {
    std::free(bytes);
}

}  // extern "C"
