#include "formation/worlds/step_study.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace formation {
namespace {

double Round12(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.12g", value);
  return std::strtod(buffer, nullptr);
}

std::string Fmt3(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", v);
  return buffer;
}

// The mantissa and exponent without the "s": "1e-4", "2.5e-4".
std::string Bare(double dt) {
  const int exponent = static_cast<int>(std::floor(std::log10(dt) + 1e-9));
  if (exponent == 0) return Fmt3(dt);
  const double mantissa = dt / std::pow(10.0, exponent);
  char buffer[32];
  if (std::abs(mantissa - std::round(mantissa)) < 1e-9)
    std::snprintf(buffer, sizeof buffer, "%.0fe%d", std::round(mantissa), exponent);
  else
    std::snprintf(buffer, sizeof buffer, "%.3ge%d", mantissa, exponent);
  return buffer;
}

}  // namespace

StepConvergence ConvergedStep(const std::vector<std::string>& verdicts) {
  StepConvergence c;
  if (verdicts.empty()) return c;
  const std::size_t last = verdicts.size() - 1;
  c.step = last;
  if (verdicts.size() < 2 || verdicts[last] != verdicts[last - 1]) return c;
  c.converged = true;
  while (c.step > 0 && verdicts[c.step - 1] == verdicts[last]) --c.step;
  return c;
}

bool NeedsSmallerStep(const std::vector<std::vector<ClaimResult>>& by_step) {
  if (by_step.size() < 2) return true;
  const auto& a = by_step[by_step.size() - 2];
  const auto& b = by_step.back();
  if (a.size() != b.size()) throw std::logic_error("step study: the claims differ between steps");
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].claim != b[i].claim) throw std::logic_error("step study: the claims differ between steps");
    if (a[i].verdict != b[i].verdict) return true;
  }
  return false;
}

std::string StepText(double dt) { return Bare(dt) + " s"; }

std::string ConvergenceText(const std::vector<double>& steps, const std::vector<std::string>& verdicts) {
  if (steps.size() != verdicts.size() || steps.empty())
    throw std::logic_error("step study: one verdict per step expected");
  const StepConvergence c = ConvergedStep(verdicts);
  if (!c.converged) {
    if (steps.size() == 1) return StepText(steps[0]) + " (not judged at a smaller step)";
    std::string text = "still changing:";
    for (std::size_t i = 0; i < steps.size(); ++i)
      text += std::string(i ? "," : "") + " " + verdicts[i] + " at " + Bare(steps[i]);
    return text;
  }
  std::string text = StepText(steps[c.step]) + " (same at ";
  for (std::size_t i = c.step + 1; i < steps.size(); ++i) text += (i > c.step + 1 ? ", " : "") + Bare(steps[i]);
  // Coarser steps with another verdict, finest first.
  for (std::size_t i = c.step; i-- > 0;) text += (i + 1 == c.step ? "; " : ", ") + verdicts[i] + " at " + Bare(steps[i]);
  return text + ")";
}

StepStudy StudySteps(double dt0, const std::function<std::vector<ClaimResult>(double dt)>& judge,
                     const StepStudyOptions& options) {
  if (!(options.refine > 1.0) || options.max_steps < 2)
    throw std::invalid_argument("step study: refine must be > 1 and max_steps >= 2");
  if (!(dt0 > 0.0) || !std::isfinite(dt0)) throw std::invalid_argument("step study: the first step must be > 0");
  StepStudy study;
  while (static_cast<int>(study.steps.size()) < options.max_steps && NeedsSmallerStep(study.claims)) {
    const double dt = Round12(dt0 / std::pow(options.refine, static_cast<double>(study.steps.size())));
    study.steps.push_back(dt);
    study.claims.push_back(judge(dt));
  }
  NeedsSmallerStep(study.claims);  // checks that the last two steps judged the same claims
  return study;
}

std::vector<ConvergedClaim> Converge(const StepStudy& study) {
  std::vector<ConvergedClaim> out;
  if (study.claims.empty()) return out;
  for (std::size_t k = 0; k < study.claims.front().size(); ++k) {
    std::vector<std::string> verdicts;
    for (const auto& step : study.claims) {
      if (step.size() != study.claims.front().size() || step[k].claim != study.claims.front()[k].claim)
        throw std::logic_error("step study: the claims differ between steps");
      verdicts.push_back(step[k].verdict);
    }
    const StepConvergence c = ConvergedStep(verdicts);
    ConvergedClaim claim;
    claim.result = study.claims[c.step][k];
    claim.step = study.steps[c.step];
    claim.converged = c.converged;
    claim.converged_at = ConvergenceText(study.steps, verdicts);
    out.push_back(std::move(claim));
  }
  return out;
}

}  // namespace formation
