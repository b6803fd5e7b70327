// Pass/fail of one run, judged at every engine step (not from the log):
//   - diverged:  a link's true error above max_error, or a non-finite error
//                or body state;
//   - collision: two bodies' axle centres (robots and obstacles) closer than
//                min_separation;
//   - band:      after `after` s, a link's true error component whose q name
//                is in `band` exceeds its bound (not checked while the link
//                avoids an obstacle).
// The first of these that applies, in that order, is the run's failure.
#pragma once

#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "formation/worlds/simulation.h"

namespace formation {

struct SweepCriteria {
  double after = 0.0;                    // s
  std::map<std::string, double> band;    // q name (l, psi, l13, l23) -> bound on |true error|
  double max_error = std::numeric_limits<double>::infinity();
  double min_separation = 0.0;           // m; 0: no collision check
};

struct RunVerdict {
  bool pass = true;
  std::string failure;  // "", "diverged", "collision" or "band"
  std::string detail;   // what failed, with the numbers
  double failure_time = std::numeric_limits<double>::quiet_NaN();  // s; NaN when passed
  // The last time a banded component was outside its bound (0: never was,
  // infinity: still outside at the end).
  double band_settling_time = 0.0;
  double min_separation = std::numeric_limits<double>::infinity();  // m, over the run
  std::vector<std::pair<std::string, double>> max_error_after;     // "r2.psi" -> max |err| after `after`
};

// Observes every tick of a run. Once it has seen divergence, diverged() is
// true and the caller may stop the run.
class CriteriaObserver final : public TickObserver {
 public:
  CriteriaObserver(const Simulation& sim, const SweepCriteria& criteria);
  void Observe(const Simulation& sim) override;
  bool diverged() const { return diverged_; }
  RunVerdict Verdict() const;

 private:
  struct Component {
    std::string name;  // follower.q
    int link = 0, k = 0;
    double bound = 0.0;  // +inf: not banded
    double max_after = 0.0;
    double last_outside = -1.0;
    double first_outside_after = -1.0;
    bool outside_now = false;
  };
  SweepCriteria criteria_;
  std::vector<Component> components_;
  std::vector<std::string> body_names_;
  std::vector<Pose2> poses_;  // this tick's, by body
  std::vector<int> order_;    // bodies sorted by x, for the separation sweep
  bool diverged_ = false, collided_ = false;
  double diverged_at_ = 0.0, collision_at_ = 0.0;
  std::string diverged_detail_, collision_detail_;
  double min_separation_ = std::numeric_limits<double>::infinity();
  std::string closest_pair_;
  double end_time_ = 0.0;
};

}  // namespace formation
