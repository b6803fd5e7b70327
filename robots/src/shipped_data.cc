// Where the shipped data lives, relative to the binary that holds this code.
#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "formation/robots/robot_model.h"  // RobotError
#include "formation/robots/shipped.h"

// share/formation relative to the library folder and to the program folder
// of the install layout (GNUInstallDirs), set by robots/CMakeLists.txt.
#ifndef FORMATION_DATA_FROM_LIBDIR
#define FORMATION_DATA_FROM_LIBDIR "../share/formation"
#endif
#ifndef FORMATION_DATA_FROM_BINDIR
#define FORMATION_DATA_FROM_BINDIR "../share/formation"
#endif

namespace formation {
namespace {

namespace fs = std::filesystem;

bool HoldsRobots(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir / "robots", ec);
}

// The file this code was loaded from: the shared library, or the program it
// is linked into.
fs::path OwnBinary() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&HoldsRobots), &info) != 0 && info.dli_fname && *info.dli_fname)
    return fs::path(info.dli_fname);
  return {};
}

fs::path RunningProgram() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe;
}

// Beside the library, then beside the program.
std::string FindBesideBinaries() {
  std::vector<fs::path> tried;
  std::error_code ec;
  for (const auto& [binary, relative] : {std::pair{OwnBinary(), FORMATION_DATA_FROM_LIBDIR},
                                         std::pair{RunningProgram(), FORMATION_DATA_FROM_BINDIR}}) {
    if (binary.empty()) continue;
    const fs::path folder = fs::weakly_canonical(fs::absolute(binary, ec).parent_path() / relative, ec);
    if (HoldsRobots(folder)) return folder.string();
    tried.push_back(folder);
  }
  std::string message = "the testbed's data (robots/, worlds/, plots/) was not found in";
  for (const fs::path& t : tried) message += " " + t.string();
  throw RobotError(message + "; reinstall, or set FORMATION_DATA_DIR to the installed share/formation");
}

}  // namespace

std::string ShippedDataDir() {
  if (const char* env = std::getenv("FORMATION_DATA_DIR"); env && *env) {
    if (!HoldsRobots(env))
      throw RobotError(std::string("FORMATION_DATA_DIR=") + env +
                       ": no robots/ folder there; point it at the installed share/formation or unset it");
    return fs::path(env).lexically_normal().string();
  }
  static const std::string dir = FindBesideBinaries();
  return dir;
}

std::string ShippedRobotsDir() { return (fs::path(ShippedDataDir()) / "robots").string(); }
std::string ShippedWorldsDir() { return (fs::path(ShippedDataDir()) / "worlds").string(); }

}  // namespace formation
