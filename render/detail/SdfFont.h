#pragma once
// Glyphs rasterised by FreeType as signed distance fields (FT_RENDER_MODE_SDF) into one 8-bit
// atlas, so labels stay sharp at any size and distance.

#include "core/Result.h"

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

namespace pcvr::render::detail {

/** Printable ASCII (32..126) of one font face. Units are atlas pixels at the face's pixel
 *  size; the atlas holds distances with 128 on the outline, larger inside. */
struct SdfFont {
    struct Glyph {
        glm::ivec2 atlasPos{0};   ///< top-left corner in the atlas
        glm::ivec2 size{0};       ///< bitmap size (0 for a space)
        glm::vec2 bearing{0.0f};  ///< from the pen to the bitmap's top-left, y up
        float advance = 0.0f;
    };
    static constexpr int kFirst = 32;
    static constexpr int kLast = 126;

    int pixelSize = 0;
    float ascender = 0.0f;  ///< above the baseline
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> atlas;  ///< width * height, rows top to bottom
    std::array<Glyph, kLast - kFirst + 1> glyphs{};

    /** The glyph of c, a space's for characters outside the range. */
    const Glyph& glyph(char c) const;
    /** Width of text at the face's pixel size. */
    float advance(std::string_view text) const;
};

/** Loads a font file (TrueType, OpenType) and rasterises its printable ASCII. Error naming the
 *  file when FreeType cannot open it. */
Result<SdfFont> loadSdfFont(const std::filesystem::path& file, int pixelSize = 48);

/** The font labels use: DejaVu Sans from Debian's fonts-dejavu-core, or PCVR_FONT when set. */
std::filesystem::path defaultFontPath();

}  // namespace pcvr::render::detail
