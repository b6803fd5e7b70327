// The one exception type of the renderer: a message a user can act on
// (what is missing or wrong, and where), never a crash.
#pragma once

#include <stdexcept>

namespace formation::render {

class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace formation::render
