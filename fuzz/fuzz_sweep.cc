// The sweep parser and the overrides on arbitrary bytes: ParseSweep on the
// whole input (a relative `base` resolves in worlds/sweeps/ of the source
// tree), then the first line as a path and the rest as the value written
// into the default world's document, read back by the world parser. Each may
// only succeed or throw WorldError (std::invalid_argument for a bad path).
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "formation/sweeps/sweep_file.h"
#include "formation/sweeps/world_document.h"
#include "formation/worlds/input.h"
#include "formation/worlds/world_file.h"

namespace {

const formation::DocNode& DefaultWorld() {
  static const formation::DocNode doc = formation::ParseDocument(
      formation::ReadInputFile(FORMATION_SOURCE_DIR "/worlds/default.yaml", "world file"), "default.yaml");
  return doc;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const formation::SweepSpec sweep = formation::ParseSweep(text, FORMATION_SOURCE_DIR "/worlds/sweeps/fuzz.yaml");
    (void)formation::WorkText(sweep);
  } catch (const formation::WorldError&) {
  }
  const std::size_t newline = text.find('\n');
  if (newline == std::string::npos) return 0;
  try {
    const formation::DocPath path = formation::DocPath::Parse(text.substr(0, newline));
    const formation::DocNode value = formation::ParseDocument(text.substr(newline + 1), "value.yaml");
    formation::DocNode doc = DefaultWorld();
    formation::SetPath(doc, path, value);
    (void)formation::ToFlowYaml(doc);
    (void)formation::ParseWorld(formation::ToLinePreservingYaml(doc), "default.yaml");
  } catch (const formation::WorldError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
