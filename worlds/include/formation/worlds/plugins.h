// Laws from shared libraries: the world file's `plugins:` key names them;
// each is loaded once per program and registers its laws in the program's
// law registry (formation/controllers/law_registry.h).
#pragma once

#include <string>
#include <vector>

namespace formation {

// The environment variable that overrides where plugins are found: folders
// separated by ':', searched first for each plugin's file name.
inline constexpr const char* kPluginPathVariable = "FORMATION_PLUGIN_PATH";

// Where a `plugins:` entry is found: the first folder of FORMATION_PLUGIN_PATH
// holding a file of the entry's name, else the entry itself (absolute, or
// relative to the world file's folder `base`). Returns "" if none exists;
// `tried` lists the places looked at; `on_search_path` says whether it was
// found through FORMATION_PLUGIN_PATH.
std::string FindPlugin(const std::string& entry, const std::string& base, std::vector<std::string>* tried,
                       bool* on_search_path = nullptr);

// Loads the shared library at `path` (once: a second call for the same file
// does nothing), announcing it on stderr ("formation: loading plugin
// /abs/path.so"), checks its entry symbols and ABI version, and calls its
// registration. Throws std::runtime_error with a one-line reason. Whether a
// world may load it is the caller's question (LoadOptions::allow_plugins).
void LoadPlugin(const std::string& path);

}  // namespace formation
