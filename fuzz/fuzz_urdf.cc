// The URDF loader on arbitrary bytes: it may only succeed or throw RobotError.
// Mesh files are not read (their loading is a file, not this input) and no
// package path outside an empty folder is searched.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "formation/robots/robot_model.h"
#include "formation/robots/urdf.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  formation::UrdfOptions options;
  options.use_environment = false;
  options.use_shipped_packages = false;
  options.load_visual_meshes = false;
  options.load_collision_meshes = false;
  try {
    (void)formation::ParseRobotModel(std::string_view(reinterpret_cast<const char*>(data), size), "/nonexistent",
                                     options, "fuzz.urdf");
  } catch (const formation::RobotError&) {
  }
  return 0;
}
