// The only file that includes the generated header, so that a new commit
// recompiles this file alone.
#include "formation/worlds/build_info.h"

#include "build_info_generated.h"

namespace formation {

const BuildInfo& ThisBuild() {
  static const BuildInfo build{FORMATION_BUILD_VERSION, FORMATION_BUILD_COMMIT, FORMATION_BUILD_DIRTY,
                               FORMATION_BUILD_TYPE, FORMATION_BUILD_COMPILER};
  return build;
}

nlohmann::json BuildJson(const BuildInfo& b) {
  return {{"version", b.version},
          {"commit", b.commit},
          {"dirty", b.dirty},
          {"build_type", b.build_type},
          {"compiler", b.compiler}};
}

std::string BuildText(const BuildInfo& b) {
  return "formation " + b.version + " (commit " + b.commit + (b.dirty ? ", with uncommitted changes" : "") + "; " +
         b.build_type + " build, " + b.compiler + ")";
}

BuildInfo BuildFromJson(const nlohmann::json& j) {
  BuildInfo b;
  if (!j.is_object()) return b;
  b.version = j.value("version", std::string("?"));
  b.commit = j.value("commit", std::string("?"));
  b.dirty = j.value("dirty", false);
  b.build_type = j.value("build_type", std::string("?"));
  b.compiler = j.value("compiler", std::string("?"));
  return b;
}

bool SameBuild(const nlohmann::json& recorded, const BuildInfo& b) {
  if (!recorded.is_object()) return false;
  return recorded.value("version", std::string()) == b.version && recorded.value("commit", std::string()) == b.commit &&
         recorded.value("dirty", !b.dirty) == b.dirty && recorded.value("build_type", std::string()) == b.build_type;
}

}  // namespace formation
