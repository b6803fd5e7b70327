// Loading a RobotModel from URDF (parsed by urdfdom), with meshes read by
// assimp and resource names resolved through a package search path.
//
// Where a mesh filename is looked for, in this order:
//   package://NAME/REL
//     1. UrdfOptions::package_path.packages: NAME=DIR pairs -> DIR/REL
//     2. UrdfOptions::package_path.roots: ROOT/NAME/REL
//     3. FORMATION_PACKAGE_PATH (if use_environment), colon-separated; each
//        entry is NAME=DIR (as 1) or a ROOT (as 2)
//     4. a folder named NAME among the URDF file's ancestors (ROS layout
//        NAME/urdf/robot.urdf)
//     5. the packages shipped in robots/ (if use_shipped_packages):
//        turtlebot3_description -> robots/turtlebot3
//   file:///ABS -> /ABS;  /ABS -> /ABS;  REL -> the URDF's folder / REL
// A mesh found nowhere is a RobotError naming the URI and every place tried.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "formation/robots/robot_model.h"

namespace formation {

struct PackagePath {
  std::vector<std::pair<std::string, std::string>> packages;  // (NAME, DIR): package://NAME/x -> DIR/x
  std::vector<std::string> roots;                              // ROOT: package://NAME/x -> ROOT/NAME/x
};

struct UrdfOptions {
  PackagePath package_path;           // searched first
  bool use_environment = true;        // then FORMATION_PACKAGE_PATH
  bool use_shipped_packages = true;   // last, the packages in robots/
  bool load_visual_meshes = true;     // read visual mesh files (a renderer needs them)
  bool load_collision_meshes = true;  // read collision mesh files (a physics engine needs them)
};

// Reads and checks the URDF at `path`. Throws RobotError (one line, naming
// the file and, where it applies, the line, link or joint and what was
// expected): unreadable file, XML or URDF errors, a mesh that cannot be
// found or read, a mass <= 0, an inertia that is not positive semi-definite.
std::shared_ptr<const RobotModel> LoadRobotModel(const std::string& path, const UrdfOptions& options = {});

// The same from text; relative filenames resolve against `base_dir` and
// messages name `source`.
std::shared_ptr<const RobotModel> ParseRobotModel(std::string_view urdf_xml, const std::string& base_dir,
                                                  const UrdfOptions& options = {},
                                                  const std::string& source = "<string>");

// Resolves a resource filename as the loader does (see above). Returns the
// path of the existing file; throws RobotError naming `uri` and every place
// tried. `urdf_dir` is the folder of the URDF (relative names, ancestors).
std::string ResolveResource(const std::string& uri, const std::string& urdf_dir, const UrdfOptions& options);

// Every candidate path for `uri`, in search order (existing or not).
std::vector<std::string> ResourceCandidates(const std::string& uri, const std::string& urdf_dir,
                                            const UrdfOptions& options);

}  // namespace formation
