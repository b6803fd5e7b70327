// Helpers shared by the formation laws; not part of the public interface.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <string>

#include "formation/controllers/controller.h"
#include "formation/core/format.h"
#include "formation/controllers/formation_model.h"

namespace formation::internal {

inline void RequireFinite(const char* field, double value) {
  if (!std::isfinite(value))
    throw std::invalid_argument(std::string(field) + " = " + FormatNumber(value) + ": expected a finite value");
}
inline void RequirePositive(const char* field, double value) {
  if (!(std::isfinite(value) && value > 0.0))
    throw std::invalid_argument(std::string(field) + " = " + FormatNumber(value) + ": expected a value > 0");
}

// What every law checks alike: its geometry thresholds, the sensor offset d
// and the desired formation (finite; distances > 0).
inline void RequireLinkGeometry(FormationKind kind, double min_range, double singular_sine,
                                const Eigen::Vector2d& q_desired, double d) {
  RequirePositive("min_range", min_range);
  RequirePositive("singular_sine", singular_sine);
  RequirePositive("d", d);
  RequireFinite("desired[0]", q_desired(0));
  RequireFinite("desired[1]", q_desired(1));
  if (q_desired(0) <= 0.0 || (kind == FormationKind::kLL && q_desired(1) <= 0.0))
    throw std::invalid_argument("desired distances must be > 0");
}

// Holds the last command when there is no fresh, usable sample; returns true
// if it did. An acceleration-mode law holds its speeds (zero acceleration).
// The status says which: hold_no_sample while the newest sample is unusable
// or none has arrived yet (fresh or not), hold between usable samples.
inline bool HoldIfNoFreshSample(const ControlInput& in, FormationKind kind, const ControllerState& state,
                                ControlOutput& out) {
  const int needed = kind == FormationKind::kLPsi ? 1 : 2;
  const bool usable = in.measurement.num_targets >= needed && in.measurement.targets[0].ok() &&
                      (needed == 1 || in.measurement.targets[1].ok());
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

// Marks an output whose command is not finite (kNonFinite), so that no law
// reports ok with NaN or infinite outputs. Returns true if it did.
inline bool FlagNonFinite(ControlOutput& out) {
  if (std::isfinite(out.command.a) && std::isfinite(out.command.b)) return false;
  out.status = ControlStatus::kNonFinite;
  return true;
}

// The formation state and model matrix G as the follower measures them.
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

// G^-1, or near the l-l singularity the damped least-squares inverse
// G^T (G G^T + mu^2 I)^-1 with mu = d * singular_sine, which stays bounded.
struct Inverse {
  Eigen::Matrix2d G_inv;
  bool near_singular = false;
};
inline Inverse InvertG(const MeasuredModel& m, FormationKind kind, double d, double singular_sine) {
  Inverse r;
  if (kind == FormationKind::kLL && m.singular_sine < singular_sine) {
    const double mu = d * singular_sine;
    r.G_inv = m.G.transpose() * (m.G * m.G.transpose() + mu * mu * Eigen::Matrix2d::Identity()).inverse();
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

}  // namespace formation::internal
