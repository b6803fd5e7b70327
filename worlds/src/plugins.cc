#include "formation/worlds/plugins.h"

#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <set>
#include <stdexcept>

#include "formation/controllers/law_registry.h"

namespace formation {
namespace fs = std::filesystem;

std::string FindPlugin(const std::string& entry, const std::string& base, std::vector<std::string>* tried,
                       bool* on_search_path) {
  std::error_code ec;
  if (on_search_path) *on_search_path = false;
  auto is_file = [&](const fs::path& p) {
    if (tried) tried->push_back(p.string());
    return fs::is_regular_file(p, ec);
  };
  if (const char* env = std::getenv(kPluginPathVariable); env && *env) {
    const std::string dirs = env;
    const fs::path name = fs::path(entry).filename();
    for (std::size_t start = 0; start <= dirs.size();) {
      const std::size_t end = std::min(dirs.find(':', start), dirs.size());
      const std::string dir = dirs.substr(start, end - start);
      if (!dir.empty() && is_file(fs::path(dir) / name)) {
        if (on_search_path) *on_search_path = true;
        return (fs::path(dir) / name).lexically_normal().string();
      }
      start = end + 1;
    }
  }
  const fs::path p = fs::path(entry).is_absolute() ? fs::path(entry) : fs::path(base) / entry;
  if (is_file(p)) return p.lexically_normal().string();
  return "";
}

void LoadPlugin(const std::string& path) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  std::error_code ec;
  const std::string key = fs::weakly_canonical(path, ec).string();
  if (loaded.count(key)) return;
  std::fprintf(stderr, "formation: loading plugin %s\n", fs::absolute(path, ec).lexically_normal().c_str());
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    throw std::runtime_error("cannot load the plugin " + path + ": " + (why ? why : "unknown reason"));
  }
  // The handle stays open: the laws it registered live in it.
  using Version = int (*)();
  using Register = void (*)(LawRegistry&);
  auto version = reinterpret_cast<Version>(dlsym(handle, "formation_law_abi_version"));
  if (!version)
    throw std::runtime_error(path + " is not a formation law plugin: it has no formation_law_abi_version() (define "
                             "FORMATION_LAW_PLUGIN(your_register_function) in it)");
  if (const int v = version(); v != kLawAbiVersion)
    throw std::runtime_error(path + " was built for law ABI version " + std::to_string(v) + ", this program has " +
                             std::to_string(kLawAbiVersion) + ": rebuild the plugin against this formation");
  auto register_laws = reinterpret_cast<Register>(dlsym(handle, "formation_register_laws"));
  if (!register_laws)
    throw std::runtime_error(path + " is not a formation law plugin: it has no formation_register_laws(LawRegistry&) "
                             "(define FORMATION_LAW_PLUGIN(your_register_function) in it)");
  try {
    register_laws(Laws());
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": registering its laws failed: " + e.what());
  }
  loaded.insert(key);
}

}  // namespace formation
