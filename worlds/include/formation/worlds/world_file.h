// Reading world files (YAML). Strict: an unknown key, a wrong type or a
// missing field is an error naming the file, the line and the key.
#pragma once

#include <stdexcept>
#include <string>

#include "formation/worlds/world_spec.h"

namespace formation {

// A user-facing error: the message says where and what ("file:line: key: ...").
class WorldError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

WorldSpec LoadWorldFile(const std::string& path);
WorldSpec ParseWorld(const std::string& yaml_text, const std::string& source_name);

// Checks cross-references (leaders exist, no cycles, followers carry a
// sensor, ...) and values; throws WorldError. LoadWorldFile calls it.
void ValidateWorld(const WorldSpec& world);

}  // namespace formation
