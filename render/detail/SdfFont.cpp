#include "render/detail/SdfFont.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cstdlib>
#include <memory>

namespace pcvr::render::detail {

const SdfFont::Glyph& SdfFont::glyph(char c) const {
    const int i = static_cast<unsigned char>(c);
    return glyphs[(i < kFirst || i > kLast) ? 0 : i - kFirst];
}

float SdfFont::advance(std::string_view text) const {
    float a = 0.0f;
    for (char c : text) a += glyph(c).advance;
    return a;
}

std::filesystem::path defaultFontPath() {
    if (const char* env = std::getenv("PCVR_FONT"); env && *env) return env;
    return "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
}

Result<SdfFont> loadSdfFont(const std::filesystem::path& file, int pixelSize) {
    FT_Library lib = nullptr;
    if (FT_Init_FreeType(&lib) != 0)
        return Error{ErrorKind::Other, file.string(), "", "FreeType did not start"};
    std::unique_ptr<FT_LibraryRec_, decltype(&FT_Done_FreeType)> libGuard(lib, FT_Done_FreeType);
    FT_Face face = nullptr;
    if (FT_New_Face(lib, file.c_str(), 0, &face) != 0)
        return Error{ErrorKind::MissingRuntime, file.string(), "",
                     "cannot open the label font (install fonts-dejavu-core or set PCVR_FONT)"};
    std::unique_ptr<FT_FaceRec_, decltype(&FT_Done_Face)> faceGuard(face, FT_Done_Face);
    FT_Set_Pixel_Sizes(face, 0, static_cast<FT_UInt>(pixelSize));

    SdfFont font;
    font.pixelSize = pixelSize;
    font.ascender = static_cast<float>(face->size->metrics.ascender) / 64.0f;
    struct Bitmap {
        int w = 0, h = 0;
        std::vector<std::uint8_t> pixels;
    };
    std::vector<Bitmap> bitmaps;
    for (int c = SdfFont::kFirst; c <= SdfFont::kLast; ++c) {
        SdfFont::Glyph& g = font.glyphs[c - SdfFont::kFirst];
        Bitmap b;
        if (FT_Load_Char(face, static_cast<FT_ULong>(c), FT_LOAD_DEFAULT) == 0) {
            g.advance = static_cast<float>(face->glyph->advance.x) / 64.0f;
            if (c != ' ' && FT_Render_Glyph(face->glyph, FT_RENDER_MODE_SDF) == 0) {
                const FT_Bitmap& bm = face->glyph->bitmap;
                b.w = static_cast<int>(bm.width);
                b.h = static_cast<int>(bm.rows);
                for (int y = 0; y < b.h; ++y)
                    for (int x = 0; x < b.w; ++x) b.pixels.push_back(bm.buffer[y * bm.pitch + x]);
                g.size = {b.w, b.h};
                g.bearing = {static_cast<float>(face->glyph->bitmap_left),
                             static_cast<float>(face->glyph->bitmap_top)};
            }
        }
        bitmaps.push_back(std::move(b));
    }
    // Shelves of glyphs, left to right, a pixel apart, 512 pixels wide.
    font.width = 512;
    int x = 1, y = 1, shelf = 0;
    for (std::size_t i = 0; i < bitmaps.size(); ++i) {
        if (x + bitmaps[i].w + 1 > font.width) {
            x = 1;
            y += shelf + 1;
            shelf = 0;
        }
        font.glyphs[i].atlasPos = {x, y};
        x += bitmaps[i].w + 1;
        shelf = std::max(shelf, bitmaps[i].h);
    }
    font.height = y + shelf + 1;
    font.atlas.assign(static_cast<std::size_t>(font.width) * font.height, 0);
    for (std::size_t i = 0; i < bitmaps.size(); ++i) {
        const glm::ivec2 p = font.glyphs[i].atlasPos;
        for (int r = 0; r < bitmaps[i].h; ++r)
            std::copy_n(bitmaps[i].pixels.begin() + r * bitmaps[i].w, bitmaps[i].w,
                        font.atlas.begin() + (p.y + r) * font.width + p.x);
    }
    return font;
}

}  // namespace pcvr::render::detail
