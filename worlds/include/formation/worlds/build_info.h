// Which build made a result: the project version, the git commit the
// program was built from (and whether the tree had uncommitted changes),
// and the build type. Captured when the program is built; written into
// summary.json and sweep.json, printed by `formation --version`.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace formation {

struct BuildInfo {
  std::string version;     // the project's version, e.g. "0.1.0"
  std::string commit;      // full git commit hash, or "unknown" outside a git checkout
  bool dirty = false;      // tracked files differed from the commit
  std::string build_type;  // CMake build type, e.g. "Release" ("+asan+ubsan" when sanitized)
  std::string compiler;    // e.g. "GNU 12.2.0"
};

const BuildInfo& ThisBuild();

// {"version", "commit", "dirty", "build_type", "compiler"}.
nlohmann::json BuildJson(const BuildInfo& build = ThisBuild());

// "formation 0.1.0 (commit 5bacdee1..., dirty; Release build, GNU 12.2.0)".
std::string BuildText(const BuildInfo& build = ThisBuild());

// What BuildJson wrote, read back (missing fields empty).
BuildInfo BuildFromJson(const nlohmann::json& recorded);

// The same build, judged from what BuildJson wrote (compiler aside).
bool SameBuild(const nlohmann::json& recorded, const BuildInfo& build = ThisBuild());

}  // namespace formation
