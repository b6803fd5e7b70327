// What a formation law may use, and all it needs to include. A law sees only
// what the follower itself has: its odometry (ControlInput::odometry) and its
// relative sensor's measurement of its targets (ControlInput::measurement:
// range, bearing, relative heading and the sensor's own rate estimates of
// each), never the engine or another robot's state. From those it may build:
//   - the formation models of formation_model.h (l-psi, l-l: q, G, F, M, N);
//   - the measured model q, q' (from the rate estimates), G (Measure),
//     its inverse or, near the l-l singularity, the damped inverse (InvertG,
//     DampedInverse);
//   - for graph links, each neighbour's reference point in the follower's
//     body frame (RelativePoint);
// and it registers itself by name (law_registry.h). docs/extending.md shows
// a law written against this header alone, in-tree and as a plugin.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "formation/controllers/controller.h"
#include "formation/controllers/formation_model.h"
#include "formation/controllers/law_registry.h"
#include "formation/core/format.h"
#include "formation/core/geometry.h"
#include "formation/core/types.h"

namespace formation {

// The ranges the shipped laws check their keys against (docs/world-files.md).
namespace law_ranges {
inline constexpr KeyRange kGain{1e-6, 1e6};             // > 0
inline constexpr KeyRange kSignedGain{-1e6, 1e6};
inline constexpr KeyRange kNonNegativeGain{0.0, 1e6};
inline constexpr KeyRange kMinRange{1e-9, 1e6};         // m
inline constexpr KeyRange kFraction{0.0, 1.0};
}  // namespace law_ranges

// Builders' checks: std::invalid_argument "field = value: expected ...".
inline void RequireFinite(const char* field, double value) {
  if (!std::isfinite(value))
    throw std::invalid_argument(std::string(field) + " = " + FormatNumber(value) + ": expected a finite value");
}
inline void RequirePositive(const char* field, double value) {
  if (!(std::isfinite(value) && value > 0.0))
    throw std::invalid_argument(std::string(field) + " = " + FormatNumber(value) + ": expected a value > 0");
}

// What every l-psi / l-l law checks alike: the link is one (not a graph
// link), its geometry thresholds, the sensor offset d and the desired
// formation (finite; distances > 0).
inline void RequireLinkGeometry(FormationKind kind, double min_range, double singular_sine,
                                const Eigen::Vector2d& q_desired, double d) {
  if (kind == FormationKind::kGraph)
    throw std::invalid_argument("this law keeps an l-psi or l-l link (leader: or leaders:), not a graph link "
                                "(neighbours:); use a graph law such as distance_gradient");
  RequirePositive("min_range", min_range);
  RequirePositive("singular_sine", singular_sine);
  RequirePositive("d", d);
  RequireFinite("desired[0]", q_desired(0));
  RequireFinite("desired[1]", q_desired(1));
  if (q_desired(0) <= 0.0 || (kind == FormationKind::kLL && q_desired(1) <= 0.0))
    throw std::invalid_argument("desired distances must be > 0");
}
// The first two entries of an l-psi / l-l link's desired q (a graph link is
// refused by RequireLinkGeometry).
inline Eigen::Vector2d DesiredPair(const LinkContext& link) {
  if (link.kind == FormationKind::kGraph || link.desired.size() < 2) return Eigen::Vector2d::Zero();
  return link.desired.head<2>();
}

// Holds the last command when there is no fresh, usable sample of the first
// `needed` targets; returns true if it did. An acceleration-mode law holds
// its speeds (zero acceleration).
inline bool HoldIfNoFreshSample(const ControlInput& in, int needed, const ControllerState& state,
                                ControlOutput& out) {
  bool usable = in.measurement.num_targets >= needed;
  for (int i = 0; usable && i < needed; ++i) usable = in.measurement.targets[i].ok();
  // hold_no_sample while the newest sample is unusable or none has arrived
  // yet (fresh or not), hold between usable samples.
  if (!usable) {
    out.status = ControlStatus::kHoldNoSample;
  } else if (!in.measurement.fresh) {
    out.status = ControlStatus::kHold;
  } else {
    return false;
  }
  out.command = state.last_command;
  if (out.command.mode == Command::Mode::kAcceleration) out.command.a = out.command.b = 0.0;
  return true;
}
inline bool HoldIfNoFreshSample(const ControlInput& in, FormationKind kind, const ControllerState& state,
                                ControlOutput& out) {
  return HoldIfNoFreshSample(in, kind == FormationKind::kLPsi ? 1 : 2, state, out);
}

// Marks an output whose command is not finite (kNonFinite), so that no law
// reports ok with NaN or infinite outputs. Returns true if it did.
inline bool FlagNonFinite(ControlOutput& out) {
  if (std::isfinite(out.command.a) && std::isfinite(out.command.b)) return false;
  out.status = ControlStatus::kNonFinite;
  return true;
}

// The formation state and model matrix G as the follower measures them
// (l-psi and l-l).
struct MeasuredModel {
  Eigen::Vector2d q = Eigen::Vector2d::Zero();
  Eigen::Vector2d q_rate = Eigen::Vector2d::Zero();  // from the sensor's rate estimates
  bool rates_valid = false;
  Eigen::Matrix2d G = Eigen::Matrix2d::Identity();
  double range_min = 0.0;
  double singular_sine = 1.0;  // l-l: |sin(g2 - g1)|; l-psi: 1
};

inline MeasuredModel Measure(const RelativeMeasurement& meas, FormationKind kind, double d) {
  MeasuredModel m;
  const TargetObservation& a = meas.targets[0];
  if (kind == FormationKind::kLPsi) {
    const LPsiGeometry g = LPsiFromObservation(a);
    m.q = {g.l, g.psi};
    // psi = bearing + pi - rel_heading, so psi' = bearing' - rel_heading'.
    m.q_rate = {a.range_rate, a.bearing_rate - a.rel_heading_rate};
    m.rates_valid = a.rates_valid;
    m.G = g.l > 0.0 ? LPsiG(g, d) : Eigen::Matrix2d::Identity();
    m.range_min = g.l;
  } else {
    const TargetObservation& b = meas.targets[1];
    const LLGeometry g = LLFromObservations(a, b);
    m.q = {g.l13, g.l23};
    m.q_rate = {a.range_rate, b.range_rate};
    m.rates_valid = a.rates_valid && b.rates_valid;
    m.G = LLG(g, d);
    m.range_min = std::min(g.l13, g.l23);
    m.singular_sine = std::abs(std::sin(g.gamma2 - g.gamma1));
  }
  return m;
}

// The damped least-squares inverse G^T (G G^T + mu^2 I)^-1: bounded for
// every G, equal to G^-1 as mu -> 0.
inline Eigen::Matrix2d DampedInverse(const Eigen::Matrix2d& G, double mu) {
  return G.transpose() * (G * G.transpose() + mu * mu * Eigen::Matrix2d::Identity()).inverse();
}

// G^-1, or near the l-l singularity (|sin(g2 - g1)| < singular_sine) the
// damped inverse with mu = d * singular_sine.
struct Inverse {
  Eigen::Matrix2d G_inv;
  bool near_singular = false;
};
inline Inverse InvertG(const MeasuredModel& m, FormationKind kind, double d, double singular_sine) {
  Inverse r;
  if (kind == FormationKind::kLL && m.singular_sine < singular_sine) {
    r.G_inv = DampedInverse(m.G, d * singular_sine);
    r.near_singular = true;
  } else if (kind == FormationKind::kLPsi) {
    // Closed form, well defined for every l > 0 (det G = d / l).
    const double c = m.G(0, 0), s = m.G(0, 1) / d, l = m.q(0);
    r.G_inv << c, -l * s, s / d, l * c / d;
  } else {
    r.G_inv = m.G.inverse();
  }
  return r;
}

// A target's reference point C_j = P_j + d_j (cos th_j, sin th_j) relative
// to the follower's C, in the follower's body frame, from one observation and
// the target's own offset d_j (LinkContext::neighbour_d).
inline Eigen::Vector2d RelativePoint(const TargetObservation& target, double target_d) {
  return {target.range * std::cos(target.bearing) + target_d * std::cos(target.rel_heading),
          target.range * std::sin(target.bearing) + target_d * std::sin(target.rel_heading)};
}

// The body-frame velocity (x forward, y left) of the follower's point C that
// the command (v, w) gives: (v, d w). Its inverse maps a desired velocity of
// C to a command: v = u_x, w = u_y / d.
inline Command PointVelocityCommand(const Eigen::Vector2d& u_body, double d) {
  return {Command::Mode::kVelocity, u_body(0), u_body(1) / d};
}

}  // namespace formation
