// PNG files: what is written reads back the same, through a temporary file
// that never stays behind; a bad path or file is an error naming it.
#include "formation/render/image.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "formation/render/render_error.h"

namespace formation::render {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("formation_render_image_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(Png, WhatIsWrittenReadsBackTheSame) {
  const fs::path dir = TempDir("roundtrip");
  Image image(37, 21);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      std::uint8_t* p = &image.rgb[(static_cast<std::size_t>(y) * image.width + x) * 3];
      p[0] = static_cast<std::uint8_t>(x * 7), p[1] = static_cast<std::uint8_t>(y * 11), p[2] = static_cast<std::uint8_t>(x ^ y);
    }
  const std::string path = (dir / "a.png").string();
  WritePng(path, image);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const Image back = ReadPng(path);
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.height, 21);
  EXPECT_EQ(back.rgb, image.rgb);
  EXPECT_EQ(back.At(3, 2), (Rgb{21, 22, 1}));
  fs::remove_all(dir);
}

TEST(Png, ErrorsNameThePathAndLeaveNothing) {
  const fs::path dir = TempDir("errors");
  Image image(4, 4);
  const std::string bad = (dir / "missing_folder" / "a.png").string();
  try {
    WritePng(bad, image);
    FAIL();
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
  EXPECT_THROW(WritePng((dir / "empty.png").string(), Image{}), RenderError);
  EXPECT_FALSE(fs::exists(dir / "empty.png"));
  std::ofstream(dir / "not.png") << "not a png";
  EXPECT_THROW(ReadPng((dir / "not.png").string()), RenderError);
  fs::remove_all(dir);
}

// The temporary name PATH.tmp can be foreseen: a link planted there is not
// written through (the file it points to is not created), and the old file stays.
TEST(Png, ALinkPlantedAtTheTemporaryNameIsRefused) {
  const fs::path dir = TempDir("planted");
  const std::string path = (dir / "a.png").string();
  std::ofstream(path) << "old";
  fs::create_symlink(dir / "victim", path + ".tmp");
  try {
    WritePng(path, Image(4, 4));
    FAIL();
  } catch (const RenderError& e) {
    EXPECT_EQ(std::string(e.what()), path + ".tmp: is a symbolic link; refusing to write through it");
  }
  EXPECT_FALSE(fs::exists(dir / "victim"));
  std::ifstream in(path);
  std::string old;
  in >> old;
  EXPECT_EQ(old, "old");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace formation::render
