// The OpenImageIO side of render/Image.cpp, built as a module that Image.cpp loads on the first
// image it reads or writes: OpenImageIO brings some 260 shared libraries (codecs, GDAL, OpenCV)
// whose loading costs a process about 0.6 s of CPU, which every command that never touches an
// image (build, merge, info, gen) would otherwise pay at start. A C interface, so that nothing
// of the C++ standard library crosses the boundary.

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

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

}  // extern "C"
