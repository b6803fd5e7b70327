// Helpers of the sweep tests: a temporary folder per test, files in and out,
// and a small sweep on the default world (short runs).
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

namespace formation::testing {

namespace fs = std::filesystem;

inline std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

inline std::string SourceFile(const std::string& relative) {
  return std::string(FORMATION_SOURCE_DIR) + "/" + relative;
}

// A folder under the system's temporary folder, named after the test, empty
// at the start and removed at the end.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("formation_sweeps_" + std::string(info->test_suite_name()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  fs::path dir_;
};

// A sweep on worlds/default_kinematic.yaml: latency x law, `reps` repetitions of
// `duration` s. Written into `dir` as small.yaml; returns its path.
inline std::string WriteSmallSweep(const fs::path& dir, int reps = 2, double duration = 3.0,
                                   const std::string& extra = "") {
  const std::string text = "base: " + SourceFile("worlds/default_kinematic.yaml") +
                           "\n"
                           "seed: 11\n"
                           "repetitions: " + std::to_string(reps) +
                           "\n"
                           "set: {duration: " + std::to_string(duration) +
                           "}\n"
                           "axes:\n"
                           "  - name: latency\n"
                           "    path: robots[sensor].sensor.latency\n"
                           "    values: [0, 0.05]\n"
                           "  - name: law\n"
                           "    path: formation[*].controller\n"
                           "    values:\n"
                           "      - {type: first_order, variant: published}\n"
                           "      - {type: desai}\n"
                           "criteria: {after: 1, band: {l: 0.5, psi: 1, l13: 0.5, l23: 0.5}, max_error: 10, "
                           "min_separation: 0.05}\n" +
                           extra;
  const fs::path path = dir / "small.yaml";
  WriteText(path, text);
  return path.string();
}

// Every file of a sweep folder's runs/, by name.
inline std::map<std::string, std::string> RunFiles(const fs::path& dir) {
  std::map<std::string, std::string> files;
  if (!fs::exists(dir / "runs")) return files;
  for (const auto& entry : fs::directory_iterator(dir / "runs"))
    files[entry.path().filename().string()] = Slurp(entry.path());
  return files;
}

}  // namespace formation::testing
