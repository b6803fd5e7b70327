#include "formation/sweeps/criteria.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace formation {
namespace {

std::string Num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", v);
  return buffer;
}

}  // namespace

CriteriaObserver::CriteriaObserver(const Simulation& sim, const SweepCriteria& criteria) : criteria_(criteria) {
  const auto& links = sim.links();
  for (std::size_t i = 0; i < links.size(); ++i) {
    for (int k = 0; k < static_cast<int>(links[i].primary.q_names.size()); ++k) {
      Component c;
      c.name = links[i].spec.follower + "." + links[i].primary.q_names[k];
      c.link = static_cast<int>(i);
      c.k = k;
      auto bound = criteria_.band.find(links[i].primary.q_names[k]);
      c.bound = bound == criteria_.band.end() ? std::numeric_limits<double>::infinity() : bound->second;
      components_.push_back(c);
    }
  }
  for (const RobotSpec& r : sim.world().robots) body_names_.push_back(r.body.name);
  order_.resize(body_names_.size());
  for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
}

void CriteriaObserver::Observe(const Simulation& sim) {
  const double t = sim.time();
  end_time_ = t;
  const bool after = t >= criteria_.after - 1e-9;
  const auto& links = sim.links();
  for (Component& c : components_) {
    const LinkRuntime& link = links[static_cast<std::size_t>(c.link)];
    const double e = std::abs(link.primary.error_true(c.k));
    if (!diverged_ && (!std::isfinite(e) || e > criteria_.max_error)) {
      diverged_ = true;
      diverged_at_ = t;
      diverged_detail_ = std::isfinite(e) ? c.name + ": |error| " + Num(e) + " > max_error " + Num(criteria_.max_error)
                                          : c.name + ": the error is not finite";
      diverged_detail_ += " at t = " + Num(t) + " s";
    }
    if (link.avoiding()) continue;  // the link has left its formation on purpose
    c.outside_now = e > c.bound;
    if (c.outside_now) c.last_outside = t;
    if (after) {
      c.max_after = std::max(c.max_after, e);
      if (c.outside_now && c.first_outside_after < 0.0) c.first_outside_after = t;
    }
  }

  const Engine& engine = sim.engine();
  const int n = engine.num_bodies();
  // Bodies sorted by x (insertion sort: the order barely changes between
  // ticks), then each compared with the next ones closer in x than the best
  // distance so far.
  std::vector<Pose2>& poses = poses_;
  poses.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    poses[static_cast<std::size_t>(i)] = engine.State(i).pose;
    const Pose2& p = poses[static_cast<std::size_t>(i)];
    if (!diverged_ && !(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta))) {
      diverged_ = true;
      diverged_at_ = t;
      diverged_detail_ = body_names_[static_cast<std::size_t>(i)] + ": the pose is not finite at t = " + Num(t) + " s";
    }
  }
  if (n < 2 || diverged_) return;
  for (std::size_t i = 1; i < order_.size(); ++i) {
    const int v = order_[i];
    std::size_t j = i;
    while (j > 0 && poses[static_cast<std::size_t>(order_[j - 1])].x > poses[static_cast<std::size_t>(v)].x) {
      order_[j] = order_[j - 1];
      --j;
    }
    order_[j] = v;
  }
  double best2 = std::numeric_limits<double>::infinity();
  int best_a = -1, best_b = -1;
  for (std::size_t i = 0; i < order_.size(); ++i) {
    const Pose2& a = poses[static_cast<std::size_t>(order_[i])];
    for (std::size_t j = i + 1; j < order_.size(); ++j) {
      const Pose2& b = poses[static_cast<std::size_t>(order_[j])];
      const double dx = b.x - a.x;
      if (dx * dx >= best2) break;
      const double dy = b.y - a.y;
      const double d2 = dx * dx + dy * dy;
      if (d2 < best2) {
        best2 = d2;
        best_a = order_[i];
        best_b = order_[j];
      }
    }
  }
  const double separation = std::sqrt(best2);
  if (separation < min_separation_) {
    min_separation_ = separation;
    closest_pair_ = body_names_[static_cast<std::size_t>(std::min(best_a, best_b))] + " and " +
                    body_names_[static_cast<std::size_t>(std::max(best_a, best_b))];
  }
  if (!collided_ && separation < criteria_.min_separation) {
    collided_ = true;
    collision_at_ = t;
    collision_detail_ = closest_pair_ + " " + Num(separation) + " m apart (< min_separation " +
                        Num(criteria_.min_separation) + " m) at t = " + Num(t) + " s";
  }
}

RunVerdict CriteriaObserver::Verdict() const {
  RunVerdict v;
  v.min_separation = min_separation_;
  double settling = 0.0;
  for (const Component& c : components_) {
    v.max_error_after.emplace_back(c.name, c.max_after);
    if (!std::isfinite(c.bound)) continue;
    if (c.outside_now && c.last_outside >= end_time_) settling = std::numeric_limits<double>::infinity();
    else settling = std::max(settling, std::max(0.0, c.last_outside));
  }
  v.band_settling_time = settling;
  if (diverged_) {
    v.pass = false;
    v.failure = "diverged";
    v.detail = diverged_detail_;
    v.failure_time = diverged_at_;
    return v;
  }
  if (collided_) {
    v.pass = false;
    v.failure = "collision";
    v.detail = collision_detail_;
    v.failure_time = collision_at_;
    return v;
  }
  for (const Component& c : components_) {
    if (c.max_after > c.bound) {
      v.pass = false;
      v.failure = "band";
      v.detail = c.name + ": max |error| after " + Num(criteria_.after) + " s is " + Num(c.max_after) + " > " +
                 Num(c.bound);
      v.failure_time = c.first_outside_after;
      return v;
    }
  }
  return v;
}

}  // namespace formation
