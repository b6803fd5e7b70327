// `formation reproduce`: runs the paper's three simulations (worlds/paper/)
// under every variant of their law, measures each of the paper's claims and
// writes REPRODUCTION.md with the measured figure and a verdict per claim,
// plus every run's log.csv and summary.json (the figures' data).
#pragma once

#include <string>

namespace formation {

struct ReproductionOptions {
  std::string worlds_dir = "worlds/paper";  // where sim{1,2,3}_*.yaml live
  std::string out_dir = "out/reproduction";  // one folder per run
  std::string report_path = "REPRODUCTION.md";
  bool progress = true;
};

// Returns the report's text (also written, atomically, to report_path).
std::string Reproduce(const ReproductionOptions& options);

}  // namespace formation
