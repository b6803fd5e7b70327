// An 8-bit RGB image (rows top to bottom) and PNG files (libpng).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace formation::render {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb&) const = default;
};

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3 bytes, row 0 at the top

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgb(static_cast<std::size_t>(w) * h * 3, 0) {}
  Rgb At(int x, int y) const {
    const std::uint8_t* p = rgb.data() + (static_cast<std::size_t>(y) * width + x) * 3;
    return {p[0], p[1], p[2]};
  }
};

// Writes through PATH.tmp and a rename; throws RenderError naming the path.
void WritePng(const std::string& path, const Image& image);
// Decodes any PNG to 8-bit RGB (alpha dropped); throws RenderError.
Image ReadPng(const std::string& path);

}  // namespace formation::render
