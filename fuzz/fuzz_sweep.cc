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

// A sweep's runs, roughly, from its document: fuzzing skips ParseSweep on
// sweeps of more than 100 runs, which are legal (up to 10,000) but cost a
// world parse per point and value (seconds under the sanitizers, a time-out
// for the fuzzer, not a finding).
double RunsOf(const formation::DocNode& root) {
  auto number = [](const formation::DocNode* n, double fallback) {
    if (!n || n->kind != formation::DocNode::Kind::kScalar) return fallback;
    const auto v = formation::ParseNumberText(n->scalar);
    return v && *v > 0 ? *v : fallback;
  };
  if (root.kind != formation::DocNode::Kind::kMap) return 0.0;
  double runs = number(root.Find("repetitions"), 1.0);
  if (const auto* samples = root.Find("samples")) runs *= number(samples, 1.0);
  if (const auto* axes = root.Find("axes"); axes && axes->kind == formation::DocNode::Kind::kList) {
    for (const formation::DocNode& axis : axes->items) {
      if (axis.kind != formation::DocNode::Kind::kMap) continue;
      const auto* values = axis.Find("values");
      const auto* range = axis.Find("range");
      if (values && values->kind == formation::DocNode::Kind::kList) runs *= static_cast<double>(values->items.size());
      if (range && range->kind == formation::DocNode::Kind::kMap) runs *= number(range->Find("steps"), 1.0);
    }
  }
  return runs;
}

const formation::DocNode& DefaultWorld() {
  static const formation::DocNode doc = formation::ParseDocument(
      formation::ReadInputFile(FORMATION_SOURCE_DIR "/worlds/default.yaml", "world file"), "default.yaml");
  return doc;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const formation::DocNode root = formation::ParseDocument(text, "fuzz.yaml");
    if (RunsOf(root) <= 100.0) {
      const formation::SweepSpec sweep = formation::ParseSweep(text, FORMATION_SOURCE_DIR "/worlds/sweeps/fuzz.yaml");
      (void)formation::WorkText(sweep);
    }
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
    (void)formation::ParseWorld(formation::ToLinePreservingYaml(doc), "default.yaml",
                                formation::LoadOptions{.load_plugins = false});  // never dlopen an input's plugins
  } catch (const formation::WorldError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
