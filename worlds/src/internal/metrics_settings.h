// Reading `metrics:` of a world file (formation::MetricsSettings).
#pragma once

#include "formation/worlds/world_spec.h"
#include "internal/yaml_reader.h"

namespace formation::internal {

// `metrics: {settling_fraction, settling_tolerance: {l, psi, l13, l23},
// max_error: {...}, max_tilt}`; every value range-checked at its line.
MetricsSettings ReadMetrics(YamlReader& metrics);

}  // namespace formation::internal
