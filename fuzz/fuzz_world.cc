// The world parser on arbitrary bytes: it may only succeed or throw WorldError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "formation/worlds/world_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    // Never dlopen a file an input names under `plugins:`.
    const formation::WorldSpec world =
        formation::ParseWorld(text, "fuzz.yaml", formation::LoadOptions{.load_plugins = false});
    (void)formation::RunSteps(world);
    (void)formation::WorkText(world);
  } catch (const formation::WorldError&) {
  }
  return 0;
}
