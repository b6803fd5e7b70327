// Loading a RobotModel from URDF (parsed by urdfdom), with meshes read by
// assimp and resource names resolved through a package search path. URDF
// and mesh files are untrusted input: sizes, nesting, numbers and paths are
// bounded and checked before anything is handed to a parser.
//
// Where package://NAME/REL is looked for, in this order (the first folder
// holding REL wins):
//   1. UrdfOptions::package_path.packages: NAME=DIR pairs -> DIR/REL
//   2. UrdfOptions::package_path.roots: ROOT/NAME/REL, or PKG/REL for a
//      folder PKG below ROOT (at most 4 levels down) whose package.xml says
//      <name>NAME</name> (ROS's package convention)
//   3. FORMATION_PACKAGE_PATH (if use_environment), colon-separated; each
//      entry is NAME=DIR (as 1) or a ROOT (as 2)
//   4. ROS_PACKAGE_PATH entries as roots (as 2), AMENT_PREFIX_PATH entries
//      as PREFIX/share/NAME (if use_environment)
//   5. the URDF's ancestors: a folder named NAME, or one whose package.xml
//      names NAME (the ROS layout NAME/urdf/robot.urdf)
//   6. the packages shipped in robots/ (if use_shipped_packages):
//      turtlebot3_description -> robots/turtlebot3
// file:///ABS -> /ABS;  /ABS -> /ABS;  REL -> the URDF's folder / REL.
//
// A resource must be a regular file inside a folder the URDF may read:
// its package's folder (for package://), the URDF's folder, the URDF's own
// package (the nearest ancestor with a package.xml, or the parent of a
// folder named urdf), every package_path entry and FORMATION_PACKAGE_PATH
// entry, UrdfOptions::allowed_folders, and robots/; and, when
// UrdfOptions::confine_to is given, inside one of ConfinementRoots too.
// Paths are compared after symbolic links are resolved.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "formation/robots/robot_model.h"

namespace formation {

// Limits on a URDF file, checked before it is parsed.
inline constexpr std::size_t kMaxUrdfBytes = 16u << 20;  // 16 MiB (real descriptions are well under 1 MiB)
inline constexpr int kMaxXmlDepth = 64;                  // element nesting (a URDF needs 6)

struct PackagePath {
  std::vector<std::pair<std::string, std::string>> packages;  // (NAME, DIR): package://NAME/x -> DIR/x
  std::vector<std::string> roots;                              // ROOT: package://NAME/x -> ROOT/NAME/x
};

struct UrdfOptions;
// The folders every file must lie in when options.confine_to is given
// (links resolved): confine_to, the environment's package folders and
// robots/. Empty when confine_to is empty.
std::vector<std::string> ConfinementRoots(const UrdfOptions& options);

struct UrdfOptions {
  PackagePath package_path;           // searched first
  std::vector<std::string> allowed_folders;  // further folders resources may be read from
  // Not empty: every file read (a resource, a mesh's companion files) must
  // also lie inside one of these folders, the environment's package folders
  // (if use_environment) or robots/ (if use_shipped_packages): the roots a
  // world's user allowed (ConfinementRoots). Empty: no such limit.
  std::vector<std::string> confine_to = {};
  bool use_environment = true;        // then FORMATION_PACKAGE_PATH, ROS_PACKAGE_PATH, AMENT_PREFIX_PATH
  bool use_shipped_packages = true;   // last, the packages in robots/
  bool load_visual_meshes = true;     // read visual mesh files (a renderer needs them)
  bool load_collision_meshes = true;  // read collision mesh files (a physics engine needs them)
  // Collision meshes with more triangles are simplified to this many
  // (meshoptimizer), with a warning; 0: no limit.
  std::size_t collision_triangle_budget = kCollisionTriangleBudget;
};

// Reads and checks the URDF at `path`. Throws RobotError (one line, naming
// the file and, where it applies, the line, link or joint and what to do):
// a file that is not a regular file or is larger than kMaxUrdfBytes, a
// xacro file, XML nested deeper than kMaxXmlDepth or malformed, any error
// urdfdom reports, joints that do not form a tree, a non-finite or
// out-of-range number, a collision mesh that cannot be found, read or is
// outside the allowed folders, an impossible mass or inertia. A visual mesh
// that cannot be found is a warning (RobotModel::warnings), not an error.
std::shared_ptr<const RobotModel> LoadRobotModel(const std::string& path, const UrdfOptions& options = {});

// The same from text; relative filenames resolve against `base_dir` and
// messages name `source`.
std::shared_ptr<const RobotModel> ParseRobotModel(std::string_view urdf_xml, const std::string& base_dir,
                                                  const UrdfOptions& options = {},
                                                  const std::string& source = "<string>");

// Resolves a resource filename as the loader does (see above). Returns the
// path of the existing file; throws RobotError naming `uri` and what to do
// (an unknown package: how to give it; a file missing: every place tried; a
// file outside the allowed folders: those folders). `urdf_dir` is the
// folder of the URDF (relative names, ancestors, the URDF's package).
std::string ResolveResource(const std::string& uri, const std::string& urdf_dir, const UrdfOptions& options);

// Every candidate path for `uri`, in search order (existing or not).
std::vector<std::string> ResourceCandidates(const std::string& uri, const std::string& urdf_dir,
                                            const UrdfOptions& options);

// The folders resources of a URDF in `urdf_dir` may be read from (above),
// symbolic links resolved, without the package folders found on the way.
std::vector<std::string> AllowedResourceFolders(const std::string& urdf_dir, const UrdfOptions& options);

}  // namespace formation
