// What a run folder holds, read back by the tests of its writing
// (tests/worlds/run_folder_test.cc, tests/render/render_command_test.cc).
#pragma once

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

namespace formation::test {

using Files = std::map<std::string, std::string>;

inline std::string Slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every file under a folder, by path relative to it (plots/paths.png).
inline Files Tree(const std::filesystem::path& dir) {
  Files files;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (!e.is_directory()) files[e.path().lexically_relative(dir).string()] = Slurp(e.path());
  return files;
}

// What writers left beside a folder (temporary and set-aside folders; not its lock).
inline std::vector<std::string> Beside(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  const std::string hidden = "." + dir.filename().string() + ".";
  for (const auto& e : std::filesystem::directory_iterator(dir.parent_path())) {
    const std::string n = e.path().filename().string();
    if (n.rfind(hidden, 0) == 0 && n != hidden + "lock") names.push_back(n);
  }
  return names;
}

}  // namespace formation::test
