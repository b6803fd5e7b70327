// Untrusted input within stated bounds: only regular files below the size
// limit are read (a FIFO, a device or a folder is one line, at once), and
// YAML is read strictly (duplicate keys, long scalars, depth, alias budget).
#include "formation/worlds/input.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include "formation/worlds/world_file.h"

namespace formation {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string ReadError(const std::string& path) {
  try {
    ReadInputFile(path, "world file");
  } catch (const WorldError& e) {
    return e.what();
  }
  return "";
}

std::string YamlError(const std::string& text) {
  try {
    CheckYamlText(text, "x.yaml");
  } catch (const WorldError& e) {
    return e.what();
  }
  return "";
}

class InputFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("formation_input_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(InputFile, SpecialFilesAreRefusedAtOnceWithoutReading) {
  const fs::path fifo = dir_ / "fifo.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto start = Clock::now();
  const struct {
    std::string path, expected;
  } cases[] = {
      {fifo.string(), "fifo.yaml: cannot open the world file (it is a FIFO (named pipe), not a regular file)"},
      {"/dev/zero", "/dev/zero: cannot open the world file (it is a device, not a regular file)"},
      {"/dev/urandom", "/dev/urandom: cannot open the world file (it is a device, not a regular file)"},
      {dir_.string(), "cannot open the world file (it is a folder, not a regular file)"},
      {(dir_ / "missing.yaml").string(), "missing.yaml: cannot open the world file (No such file or directory)"},
  };
  for (const auto& c : cases) {
    const std::string message = ReadError(c.path);
    EXPECT_NE(message.find(c.expected), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 5.0);
  // The same through the world loader, which reads nothing else.
  EXPECT_THROW(LoadWorldFile(fifo.string()), WorldError);
}

TEST_F(InputFile, FilesBeyondTheSizeLimitAreRefused) {
  const fs::path big = dir_ / "big.yaml";
  {
    std::ofstream out(big);
    out << "# " << std::string(kMaxInputFileBytes, 'x') << "\nduration: 1\n";
  }
  EXPECT_NE(ReadError(big.string()).find("it is larger than the limit of 1 MiB"), std::string::npos);
  const fs::path small = dir_ / "small.yaml";
  std::ofstream(small) << "duration: 1\n";
  EXPECT_EQ(ReadInputFile(small.string(), "world file"), "duration: 1\n");
  std::string why;
  EXPECT_FALSE(TryReadInputFile(small.string(), 4, &why));
  EXPECT_EQ(why, "it is larger than the limit of 4 bytes");
}

// A link is read through by default (a world file the user names) and
// refused, unopened, with InputLinks::kRefuse (a file of a folder from someone else).
TEST_F(InputFile, LinksAreFollowedOrRefusedAsAsked) {
  const fs::path target = dir_ / "target.yaml", link = dir_ / "link.yaml";
  std::ofstream(target) << "duration: 1\n";
  fs::create_symlink(target, link);
  EXPECT_EQ(ReadInputFile(link.string(), "world file"), "duration: 1\n");
  EXPECT_EQ(ReadInputFile(target.string(), "world file", kMaxInputFileBytes, InputLinks::kRefuse), "duration: 1\n");
  std::string why;
  EXPECT_FALSE(TryReadInputFile(link.string(), kMaxInputFileBytes, &why, InputLinks::kRefuse));
  EXPECT_EQ(why, "it is a symbolic link; refusing to read through it");
  const fs::path dangling = dir_ / "dangling.yaml";
  fs::create_symlink(dir_ / "nothing", dangling);
  EXPECT_FALSE(TryReadInputFile(dangling.string(), kMaxInputFileBytes, &why, InputLinks::kRefuse));
  EXPECT_EQ(why, "it is a symbolic link; refusing to read through it");
}

TEST(StrictYaml, DuplicateKeysNameBothLines) {
  EXPECT_EQ(YamlError("duration: 5\nseed: 1\nduration: -1\n"),
            "x.yaml:3: duration: the key is given twice in one map (lines 1 and 3); keep one");
  EXPECT_EQ(YamlError("robots:\n  - name: a\n    sensor:\n      rate: 1\n      rate: 2\n"),
            "x.yaml:5: robots[0].sensor.rate: the key is given twice in one map (lines 4 and 5); keep one");
  // The same key in two maps is no duplicate.
  EXPECT_EQ(YamlError("a: {x: 1}\nb: {x: 1}\nc: [{x: 1}, {x: 2}]\n"), "");
}

TEST(StrictYaml, ScalarsAndDepthAreBounded) {
  EXPECT_EQ(YamlError("name: " + std::string(kMaxScalarBytes, 'n') + "\n"), "");
  EXPECT_EQ(YamlError("name: " + std::string(kMaxScalarBytes + 1, 'n') + "\n"),
            "x.yaml:1: name: a value of 4097 bytes is longer than the limit of 4096 bytes");
  EXPECT_NE(YamlError("a: " + std::string(300, '[') + std::string(300, ']')).find("nested"), std::string::npos);
  EXPECT_NE(YamlError("a: " + std::string(100000, '[') + std::string(100000, ']')).find("nested more than 200 levels deep"),
            std::string::npos);
}

TEST(StrictYaml, AliasExpansionIsBudgetedAndNamesTheAnchor) {
  // 10^6 copies of a 10-element list: past the budget of nodes, found in linear time.
  std::string bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 9; ++i) {
    bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) bomb += (k ? ", *a" : "*a") + std::to_string(i - 1);
    bomb += "]\n";
  }
  const auto start = Clock::now();
  const std::string message = YamlError(bomb);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 1.0);
  EXPECT_NE(message.find("expanding the alias '*a4' (anchor '&a4' at line 5, 111111 nodes) makes "
                         "the document larger than 1000000 nodes"),
            std::string::npos)
      << message;
  // Aliases within the budget are fine, and so are aliases used as keys of scalars.
  EXPECT_EQ(YamlError("s: &s {rate: 1}\nt: *s\nk: &k name\n*k : 1\n"), "");
  // Bytes are budgeted as well as nodes.
  std::string text = "a: &a " + std::string(4000, 'x') + "\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]\n";
  text += "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c, *c]\n";
  text += "e: [*d, *d, *d, *d, *d]\n";
  EXPECT_NE(YamlError(text).find("of text"), std::string::npos) << YamlError(text);
}

TEST(Numbers, IntegersAreNeverTruncated) {
  std::string why;
  const IntRange range{1, 100000};
  EXPECT_EQ(ParseIntegerText("100000", range, &why), 100000);
  for (const char* bad : {"4294967296", "2147483648", "1e9", "2.0", "0", "-5", "", "0x10", "99999999999999999999999"}) {
    EXPECT_FALSE(ParseIntegerText(bad, range, &why)) << bad;
    EXPECT_NE(why.find("expected a whole number in [1, 100000]"), std::string::npos) << why;
  }
}

}  // namespace
}  // namespace formation
