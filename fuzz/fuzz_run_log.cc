// The log reader of `formation render` on arbitrary bytes: it may only
// succeed or throw RenderError.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "formation/render/render_error.h"
#include "formation/render/run_log.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const formation::render::RunLog log =
        formation::render::ParseRunLog(std::string_view(reinterpret_cast<const char*>(data), size), "log.csv");
    if (log.Find("t") == 0) (void)log.t();
  } catch (const formation::render::RenderError&) {
  }
  return 0;
}
