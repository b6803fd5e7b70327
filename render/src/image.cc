#include "formation/render/image.h"

#include <png.h>

#include <cstdio>
#include <filesystem>
#include <system_error>

#include "formation/render/render_error.h"
#include "formation/worlds/output_file.h"

namespace formation::render {

void WritePng(const std::string& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != static_cast<std::size_t>(image.width) * image.height * 3)
    throw RenderError(path + ": the image to write is empty or malformed");
  const std::string tmp = path + ".tmp";
  std::FILE* file = nullptr;
  try {
    file = OpenStreamForWriting(tmp);
  } catch (const std::runtime_error& e) {
    throw RenderError(e.what());
  }
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  const int ok = png_image_write_to_stdio(&png, file, 0, image.rgb.data(), image.width * 3, nullptr);
  const std::string message = png.message;
  png_image_free(&png);
  const bool closed = std::fclose(file) == 0;
  std::error_code ec;
  if (!ok || !closed) {
    std::filesystem::remove(tmp, ec);
    throw RenderError(path + ": writing the PNG failed" + (message.empty() ? "" : ": " + message));
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw RenderError(path + ": cannot move the finished file into place");
  }
}

Image ReadPng(const std::string& path) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str()))
    throw RenderError(path + ": not a readable PNG: " + png.message);
  png.format = PNG_FORMAT_RGB;
  Image image(static_cast<int>(png.width), static_cast<int>(png.height));
  if (!png_image_finish_read(&png, nullptr, image.rgb.data(), image.width * 3, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    throw RenderError(path + ": decoding the PNG failed: " + message);
  }
  return image;
}

}  // namespace formation::render
