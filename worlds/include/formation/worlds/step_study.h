// Step convergence of claims judged on simulated runs: each claim is judged
// on runs at successively smaller time steps (dt, dt/10, dt/100, ...), and
// its verdict is reported with the step from which it no longer changes. A
// verdict that changes with the step is about the integrator, not the law.
// Used by `formation reproduce` (reproduction.h).
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace formation {

// One claim judged on one run.
struct ClaimResult {
  std::string claim;      // e.g. "errors -> 0 in < 1 s"
  std::string criterion;  // what is measured and its bound
  std::string measured;   // the figure on this run
  std::string verdict;    // "holds", "fails", "fails: diverges", ...: no numbers, comparable across steps
};

// Where one claim's verdicts, judged at steps dt_0 > dt_1 > ... (in that
// order), stop changing.
struct StepConvergence {
  bool converged = false;  // the verdicts at the last two steps agree
  std::size_t step = 0;    // converged: the first step from which every verdict agrees; else the last step
};
StepConvergence ConvergedStep(const std::vector<std::string>& verdicts);

// Whether the claims judged so far (one list per step, the same claims in
// the same order at every step) need a smaller step: fewer than two steps,
// or some claim's verdict differs between the last two.
bool NeedsSmallerStep(const std::vector<std::vector<ClaimResult>>& by_step);

// "1e-4 s", "2.5e-4 s": a step for the report.
std::string StepText(double dt);

// The report's "converged at dt" cell for one claim:
//   "1e-4 s (same at 1e-5)"
//   "1e-4 s (same at 1e-5; fails: diverges at 1e-3)"
//   "still changing: fails at 1e-3, holds at 1e-4, fails at 1e-5"
std::string ConvergenceText(const std::vector<double>& steps, const std::vector<std::string>& verdicts);

struct StepStudyOptions {
  double refine = 10.0;  // each step is the previous one divided by this, > 1
  int max_steps = 3;     // the cap: dt, dt/10, dt/100; >= 2
};

// A study's steps and its claims judged at each.
struct StepStudy {
  std::vector<double> steps;
  std::vector<std::vector<ClaimResult>> claims;  // per step, as `judge` returned them
};

// Judges at dt0, dt0 / refine, ...: always the first two steps, then one
// more while NeedsSmallerStep, up to max_steps. `judge(dt)` runs the world
// at time step dt and judges its claims; it must return the same claims in
// the same order at every step (std::logic_error otherwise). Steps are
// rounded to 12 significant digits (1e-4 / 10 is 1e-5, not 1.0000000000000001e-05).
StepStudy StudySteps(double dt0, const std::function<std::vector<ClaimResult>(double dt)>& judge,
                     const StepStudyOptions& options = {});

// One claim of a study, at its converged step (or, still changing, the last).
struct ConvergedClaim {
  ClaimResult result;        // measured and verdict at that step
  double step = 0.0;         // that step
  bool converged = false;
  std::string converged_at;  // ConvergenceText
};
std::vector<ConvergedClaim> Converge(const StepStudy& study);

}  // namespace formation
