// The flags by which the user, not a file, widens what a file may make the
// program do: load its plugins (--allow-plugins) and read from further
// folders (--allow-folder DIR).
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace formation {

inline void AddAllowFolderFlag(CLI::App& command, std::vector<std::string>& folders) {
  command.add_option("--allow-folder", folders,
                     "Also let the world's URDFs and meshes be read from DIR (repeatable; FORMATION_ALLOW_FOLDERS, "
                     "':'-separated, adds more). Otherwise only the world file's folder, robots/ and the "
                     "package folders of the environment")
      ->type_name("DIR")
      ->take_all()
      ->allow_extra_args(false);
}

inline void AddAllowPluginsFlag(CLI::App& command, bool& allow) {
  command.add_flag("--allow-plugins", allow,
                   "Load the shared libraries the world's plugins: key names (native code). Otherwise only those "
                   "found in a folder of FORMATION_PLUGIN_PATH");
}

}  // namespace formation
