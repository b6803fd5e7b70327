#include "internal/gl_api.h"

namespace formation::render::internal {

std::string JoinNames(const std::vector<std::string>& names) {
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  return list;
}

}  // namespace formation::render::internal
