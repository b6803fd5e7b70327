#include "internal/text.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cstdlib>
#include <filesystem>

namespace formation::render::internal {

int FontAtlas::Measure(std::string_view text) const {
  int w = 0;
  for (char c : text) w += Find(c).advance;
  return w;
}

std::string FindFont(const std::string& requested) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!requested.empty()) return fs::exists(requested, ec) ? requested : "";
  if (const char* env = std::getenv("FORMATION_FONT"); env && *env && fs::exists(env, ec)) return env;
  for (const char* p : {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf",
                        "/usr/share/fonts/dejavu/DejaVuSans.ttf", "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf"})
    if (fs::exists(p, ec)) return p;
  return "";
}

std::optional<FontAtlas> BuildFontAtlas(const std::string& font_path, int pixel_size, std::string* error) {
  FT_Library library = nullptr;
  if (FT_Init_FreeType(&library) != 0) {
    *error = "FreeType could not start";
    return std::nullopt;
  }
  FT_Face face = nullptr;
  if (FT_New_Face(library, font_path.c_str(), 0, &face) != 0) {
    FT_Done_FreeType(library);
    *error = font_path + ": not a font FreeType can read";
    return std::nullopt;
  }
  FT_Set_Pixel_Sizes(face, 0, static_cast<FT_UInt>(pixel_size));

  FontAtlas atlas;
  atlas.ascender = static_cast<int>(face->size->metrics.ascender >> 6);
  atlas.descender = static_cast<int>(face->size->metrics.descender >> 6);
  atlas.line_height = static_cast<int>(face->size->metrics.height >> 6);

  // Shelf packing into a fixed-width atlas; height as needed.
  atlas.width = 16 * (pixel_size + 2);
  struct Bitmap {
    int w, h;
    std::vector<std::uint8_t> data;
  };
  std::vector<Bitmap> bitmaps(95);
  int pen_x = 1, pen_y = 1, row_h = 0;
  for (int i = 0; i < 95; ++i) {
    Glyph& g = atlas.glyphs[i];
    if (FT_Load_Char(face, static_cast<FT_ULong>(32 + i), FT_LOAD_RENDER) != 0) continue;
    const FT_GlyphSlot slot = face->glyph;
    const FT_Bitmap& bm = slot->bitmap;
    g.w = static_cast<int>(bm.width);
    g.h = static_cast<int>(bm.rows);
    g.left = slot->bitmap_left;
    g.top = slot->bitmap_top;
    g.advance = static_cast<int>(slot->advance.x >> 6);
    bitmaps[i] = {g.w, g.h, {}};
    bitmaps[i].data.resize(static_cast<std::size_t>(g.w) * g.h);
    for (int r = 0; r < g.h; ++r)
      std::copy_n(bm.buffer + r * bm.pitch, g.w, bitmaps[i].data.begin() + static_cast<std::ptrdiff_t>(r) * g.w);
    if (pen_x + g.w + 1 > atlas.width) {
      pen_x = 1;
      pen_y += row_h + 1;
      row_h = 0;
    }
    g.x = pen_x;
    g.y = pen_y;
    pen_x += g.w + 1;
    row_h = std::max(row_h, g.h);
  }
  atlas.height = pen_y + row_h + 1;
  atlas.pixels.assign(static_cast<std::size_t>(atlas.width) * atlas.height, 0);
  for (int i = 0; i < 95; ++i) {
    const Glyph& g = atlas.glyphs[i];
    for (int r = 0; r < g.h; ++r)
      std::copy_n(bitmaps[i].data.begin() + static_cast<std::ptrdiff_t>(r) * g.w, g.w,
                  atlas.pixels.begin() + static_cast<std::ptrdiff_t>(g.y + r) * atlas.width + g.x);
  }
  FT_Done_Face(face);
  FT_Done_FreeType(library);
  return atlas;
}

}  // namespace formation::render::internal
