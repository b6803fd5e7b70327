// The gradient distance-based law: its command is the descent direction of
// the distance potential (checked against finite differences), through the
// point-C map; it refuses links it cannot keep and holds without a full sample.
#include "formation/controllers/distance_gradient_law.h"

#include <gtest/gtest.h>

#include <cmath>

#include "formation/controllers/law_api.h"

namespace formation {
namespace {

// Observation of a neighbour whose point C_j sits at `c_j` (world frame) with
// heading th_j and offset d_j, from a follower with C_i at `c_i`, heading th_i.
TargetObservation Observe(const Eigen::Vector2d& c_i, double th_i, const Eigen::Vector2d& c_j, double th_j,
                          double d_j) {
  const Eigen::Vector2d p_j = c_j - d_j * Eigen::Vector2d(std::cos(th_j), std::sin(th_j));
  const Eigen::Vector2d r = p_j - c_i;
  TargetObservation o;
  o.status = SampleStatus::kOk;
  o.range = r.norm();
  o.bearing = WrapAngle(std::atan2(r.y(), r.x()) - th_i);
  o.rel_heading = WrapAngle(th_j - th_i);
  return o;
}

TEST(DistanceGradientLaw, CommandIsTheDescentOfTheDistancePotential) {
  const double d = 0.05, th = 0.7, k = 0.4;
  const Eigen::Vector2d c_i(0.1, -0.2);
  const Eigen::Vector2d c_j[3] = {{1.3, 0.1}, {0.4, 1.1}, {-0.9, 0.5}};
  const double th_j[3] = {0.2, -1.4, 2.9}, d_j[3] = {0.05, 0.0, 0.08}, want[3] = {1.0, 1.2, 0.9};

  LinkContext link;
  link.kind = FormationKind::kGraph;
  link.d = d;
  link.desired = Eigen::Vector3d(want[0], want[1], want[2]);
  link.neighbour_d = {d_j[0], d_j[1], d_j[2]};
  DistanceGradientGains gains;
  gains.k = k;
  const auto law = DistanceGradientConfig(gains).Make(link);

  ControlInput in;
  in.measurement.fresh = true;
  in.measurement.num_targets = 3;
  for (int j = 0; j < 3; ++j) in.measurement.targets[j] = Observe(c_i, th, c_j[j], th_j[j], d_j[j]);
  ControllerState state = law->InitialState();
  const ControlOutput out = law->Update(in, state);
  ASSERT_EQ(out.status, ControlStatus::kOk);
  ASSERT_EQ(out.q.size(), 3);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(out.q(j), (c_j[j] - c_i).norm(), 1e-12);

  // phi(C_i) = k/4 sum (|C_j - C_i|^2 - d_ij^2)^2; the point C moves at -grad phi.
  auto phi = [&](const Eigen::Vector2d& c) {
    double s = 0.0;
    for (int j = 0; j < 3; ++j) s += std::pow((c_j[j] - c).squaredNorm() - want[j] * want[j], 2);
    return 0.25 * k * s;
  };
  const double h = 1e-6;
  const Eigen::Vector2d grad((phi(c_i + Eigen::Vector2d(h, 0)) - phi(c_i - Eigen::Vector2d(h, 0))) / (2 * h),
                             (phi(c_i + Eigen::Vector2d(0, h)) - phi(c_i - Eigen::Vector2d(0, h))) / (2 * h));
  // C' in the world frame from (v, w): R(th) (v, d w).
  const Eigen::Vector2d body(out.command.a, d * out.command.b);
  const Eigen::Vector2d world = Eigen::Rotation2Dd(th) * body;
  EXPECT_NEAR(world.x(), -grad.x(), 1e-6);
  EXPECT_NEAR(world.y(), -grad.y(), 1e-6);
  EXPECT_GT(world.norm(), 0.1);  // the check is not of a zero vector
}

TEST(DistanceGradientLaw, SpeedIsCappedAndMissingNeighboursHold) {
  LinkContext link;
  link.kind = FormationKind::kGraph;
  link.d = 0.05;
  link.desired = Eigen::Vector2d(1.0, 1.0);
  link.neighbour_d = {0.0, 0.0};
  DistanceGradientGains gains;
  gains.k = 10.0;
  gains.max_speed = 0.1;
  const auto law = DistanceGradientConfig(gains).Make(link);
  ControlInput in;
  in.measurement.fresh = true;
  in.measurement.num_targets = 2;
  in.measurement.targets[0] = Observe({0, 0}, 0.0, {3, 0}, 0.0, 0.0);
  in.measurement.targets[1] = Observe({0, 0}, 0.0, {0, 2}, 0.0, 0.0);
  ControllerState state = law->InitialState();
  ControlOutput out = law->Update(in, state);
  EXPECT_NEAR(std::hypot(out.command.a, 0.05 * out.command.b), 0.1, 1e-12);
  in.measurement.targets[1].status = SampleStatus::kDropout;
  out = law->Update(in, state);
  EXPECT_EQ(out.status, ControlStatus::kHoldNoSample);
}

TEST(DistanceGradientLaw, RefusesPairLinksAndBadGains) {
  LinkContext pair;
  pair.kind = FormationKind::kLPsi;
  pair.d = 0.05;
  pair.desired = Eigen::Vector2d(0.5, 1.0);
  EXPECT_THROW(DistanceGradientConfig({}).Make(pair), std::invalid_argument);
  LinkContext graph;
  graph.kind = FormationKind::kGraph;
  graph.d = 0.05;
  graph.desired = Eigen::Vector2d(1.0, -1.0);
  graph.neighbour_d = {0.0, 0.0};
  EXPECT_THROW(DistanceGradientConfig({}).Make(graph), std::invalid_argument);
  DistanceGradientGains bad;
  bad.k = 0.0;
  graph.desired = Eigen::Vector2d(1.0, 1.0);
  EXPECT_THROW(DistanceGradientConfig(bad).Make(graph), std::invalid_argument);
}

}  // namespace
}  // namespace formation
