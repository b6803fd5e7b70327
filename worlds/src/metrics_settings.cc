#include "internal/metrics_settings.h"

#include <cmath>
#include <numbers>

#include "formation/core/format.h"
#include "formation/worlds/input.h"

namespace formation::internal {
namespace {

// {l: .., psi: .., l13: .., l23: ..}: each in [1e-9, 1e6].
std::map<std::string, double> ReadQuantities(YamlReader& parent, const char* key) {
  std::map<std::string, double> values;
  auto map = parent.OptionalMap(key);
  if (!map) return values;
  for (const char* q : {"l", "psi", "l13", "l23"}) {
    if (!map->Has(q)) continue;
    const double v = map->Number(q, Range{1e-9, 1e6});  // m or rad
    values[q] = v;
  }
  map->Finish();
  return values;
}

}  // namespace

MetricsSettings ReadMetrics(YamlReader& r) {
  MetricsSettings m;
  m.line = r.line();
  m.settling_fraction = r.Number("settling_fraction", m.settling_fraction, Range{0.0, 1.0});
  if (!(m.settling_fraction >= 0.0 && m.settling_fraction < 1.0))
    r.Fail("settling_fraction", "expected a fraction in [0, 1), got " + FormatNumber(m.settling_fraction));
  m.settling_tolerance = ReadQuantities(r, "settling_tolerance");
  m.max_error = ReadQuantities(r, "max_error");
  m.max_tilt = r.Number("max_tilt", m.max_tilt, Range{1e-6, std::numbers::pi});
  if (!(m.max_tilt > 0.0 && m.max_tilt <= std::numbers::pi))
    r.Fail("max_tilt", "expected an angle in (0, pi] rad, got " + FormatNumber(m.max_tilt));
  r.Finish();
  return m;
}

}  // namespace formation::internal
