#include "internal/metrics_settings.h"

#include <cmath>
#include <numbers>

#include "formation/core/format.h"

namespace formation::internal {
namespace {

// {l: .., psi: .., l13: .., l23: ..}: each > 0.
std::map<std::string, double> ReadQuantities(YamlReader& parent, const char* key) {
  std::map<std::string, double> values;
  auto map = parent.OptionalMap(key);
  if (!map) return values;
  for (const char* q : {"l", "psi", "l13", "l23"}) {
    if (!map->Has(q)) continue;
    const double v = map->Number(q);
    if (!(v > 0.0)) map->Fail(q, "expected a value > 0, got " + FormatNumber(v));
    values[q] = v;
  }
  map->Finish();
  return values;
}

}  // namespace

MetricsSettings ReadMetrics(YamlReader& r) {
  MetricsSettings m;
  m.line = r.line();
  m.settling_fraction = r.Number("settling_fraction", m.settling_fraction);
  if (!(m.settling_fraction >= 0.0 && m.settling_fraction < 1.0))
    r.Fail("settling_fraction", "expected a fraction in [0, 1), got " + FormatNumber(m.settling_fraction));
  m.settling_tolerance = ReadQuantities(r, "settling_tolerance");
  m.max_error = ReadQuantities(r, "max_error");
  m.max_tilt = r.Number("max_tilt", m.max_tilt);
  if (!(m.max_tilt > 0.0 && m.max_tilt <= std::numbers::pi))
    r.Fail("max_tilt", "expected an angle in (0, pi] rad, got " + FormatNumber(m.max_tilt));
  r.Finish();
  return m;
}

}  // namespace formation::internal
