// Gradient distance-based formation control (Krick, Broucke and Francis
// 2009; surveyed by Oh, Park and Ahn, Automatica 2015, section 4): each
// follower descends the potential phi_i = 1/4 sum_j (|z_ij|^2 - d_ij^2)^2
// over its neighbours j, z_ij = C_j - C_i:
//   u_i = k sum_j (|z_ij|^2 - d_ij^2) z_ij,
// applied to the follower's point C (a single integrator: C' = R(th) (v, d w)),
// so v = u_x and w = u_y / d in the body frame. Only distances are kept: no
// common frame, no leader speeds; z_ij comes from the sensor's range,
// bearing and relative heading of neighbour j and its offset d_j. With an
// undirected, infinitesimally rigid graph (every neighbour pair listed both
// ways) the desired shape is locally exponentially stable; a moving
// neighbour that runs no law (a leader on a trajectory) is tracked with a lag.
// Reads: the sensor's observations of the link's neighbours. Writes: (v, w).
#pragma once

#include <limits>
#include <memory>

#include "formation/controllers/law_registry.h"

namespace formation {

struct DistanceGradientGains {
  double k = 0.5;          // 1 / (m^2 s), > 0
  double max_speed = std::numeric_limits<double>::infinity();  // m/s, |u| scaled down to it
  double min_range = 1e-3;  // m; a neighbour closer than this stops the follower
};

// `controller: {type: distance_gradient, k, max_speed, min_range}` on a
// graph link (`neighbours:` with `desired: {distances: [...]}`).
class DistanceGradientConfig final : public LawConfig {
 public:
  explicit DistanceGradientConfig(const DistanceGradientGains& gains) : gains(gains) {}
  std::unique_ptr<Controller> Make(const LinkContext& link) const override;

  DistanceGradientGains gains;
};
LawInfo DistanceGradientLawInfo();

}  // namespace formation
