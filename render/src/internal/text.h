// Text through FreeType: the printable ASCII glyphs of one TrueType face at
// one pixel size, packed into an 8-bit coverage atlas the renderer uploads once.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace formation::render::internal {

struct Glyph {
  int x = 0, y = 0, w = 0, h = 0;  // in the atlas
  int left = 0, top = 0;           // bitmap offset from the pen (top: above the baseline)
  int advance = 0;                 // pixels
};

struct FontAtlas {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;  // coverage, row 0 at the top
  Glyph glyphs[95];                  // ' ' .. '~'
  int ascender = 0, descender = 0, line_height = 0;  // pixels (descender <= 0)

  const Glyph& Find(char c) const { return glyphs[(c >= 32 && c <= 126) ? c - 32 : '?' - 32]; }
  int Measure(std::string_view text) const;
};

// The font to use: `requested`, else $FORMATION_FONT, else DejaVu Sans from
// fonts-dejavu-core; "" when none exists.
std::string FindFont(const std::string& requested);

// nullopt (with *error set) when FreeType cannot read the file.
std::optional<FontAtlas> BuildFontAtlas(const std::string& font_path, int pixel_size, std::string* error);

}  // namespace formation::render::internal
