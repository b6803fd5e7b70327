// `formation reproduce`: runs the paper's three simulations (worlds/paper/)
// under every variant of their law and the Desai baseline, and the shipped
// graph formation (worlds/formations/distance_square4.yaml), and the
// robust and Bullet twins of simulations 1-3 (worlds/paper/twins/), judges each
// claim at the world's step and smaller ones (step_study.h), and writes
// REPRODUCTION.md with each claim's criterion, measured figure, verdict and
// the step it converged at, plus every run's log.csv and summary.json.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace formation {

struct ReproductionOptions {
  std::string worlds_dir = "worlds/paper";  // where sim{1,2,3}_*.yaml live
  std::string out_dir = "out/reproduction";  // one folder per run
  std::string report_path = "REPRODUCTION.md";
  bool progress = true;
  int jobs = 0;       // runs at once; 0: every core this process may use
  int max_steps = 3;  // the step study's cap: dt, dt/10, dt/100
  // Not empty: only the cases whose run folder (at the world's step) is named
  // here, e.g. {"sim1_robust", "sim1_robust_off"}; the report is partial.
  std::vector<std::string> only;
  // Set: called after the runs; its lines (a section in markdown) go into the
  // report before "Which claims survive" (the regions of attraction,
  // formation/sweeps/regions.h, which this library cannot run itself).
  std::function<std::vector<std::string>()> appendix;
};

// Returns the report's text (also written, atomically, to report_path).
std::string Reproduce(const ReproductionOptions& options);

}  // namespace formation
