// Textures decoded by stb_image (libstb-dev), the decoder tinygltf itself is built with.

#include "mesh/detail/Soup.h"

#include <stb/stb_image.h>

#include <fstream>
#include <iterator>

namespace pcvr::mesh::detail {

/** Textures larger than this on a side are refused (no GPU takes them). */
constexpr int kMaxTextureSide = 16384;

std::optional<Texture> decodeImage(std::span<const std::uint8_t> bytes, const std::string& name,
                                   std::string& why) {
    if (bytes.empty() || bytes.size() > static_cast<std::size_t>(INT32_MAX)) {
        why = "no image data";
        return std::nullopt;
    }
    int w = 0, h = 0, channels = 0;
    const int size = static_cast<int>(bytes.size());
    if (!stbi_info_from_memory(bytes.data(), size, &w, &h, &channels)) {
        why = stbi_failure_reason() ? stbi_failure_reason() : "not an image";
        return std::nullopt;
    }
    if (w <= 0 || h <= 0 || w > kMaxTextureSide || h > kMaxTextureSide) {
        why = std::to_string(w) + " x " + std::to_string(h) + " pixels is not a texture size";
        return std::nullopt;
    }
    stbi_uc* pixels = stbi_load_from_memory(bytes.data(), size, &w, &h, &channels, 4);
    if (!pixels) {
        why = stbi_failure_reason() ? stbi_failure_reason() : "cannot be decoded";
        return std::nullopt;
    }
    Texture t{name, w, h, {}};
    t.rgba.assign(pixels, pixels + std::size_t{4} * w * h);
    stbi_image_free(pixels);
    return t;
}

std::optional<Texture> readImage(const std::filesystem::path& file, std::string& why) {
    std::ifstream in(file, std::ios::binary);
    if (!in) {
        why = "cannot open " + file.string();
        return std::nullopt;
    }
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                          std::istreambuf_iterator<char>());
    return decodeImage(bytes, file.filename().string(), why);
}

}  // namespace pcvr::mesh::detail
