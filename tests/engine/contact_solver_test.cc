// The engine's contact model (internal/contact_solver.cc): friction in each
// wheel's frame, limited to the Coulomb disc (or ellipse), and what follows
// from it: the same physics at every heading.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "formation/core/geometry.h"
#include "formation/engine/bullet_engine.h"
#include "formation/engine/kinematic_engine.h"
#include "formation/robots/shipped.h"
#include "formation/robots/urdf.h"
#include "internal/coulomb.h"

namespace formation {
namespace {

constexpr double kDt = 1e-3;

Command Vel(double v, double w) { return {Command::Mode::kVelocity, v, w}; }

std::shared_ptr<const RobotModel> SkidSteer(const char* file) {
  UrdfOptions o;
  o.load_visual_meshes = false;
  return LoadRobotModel(ShippedRobotsDir() + "/skid_steer/urdf/" + file, o);
}

enum class Robot { kBurger, kSkid4 };

BulletRobotSpec RobotAt(Robot robot, const Pose2& pose) {
  BulletRobotSpec r;
  if (robot == Robot::kBurger) {
    r = TurtleBot3RobotSpec("r", pose);
  } else {
    r.body.name = "r";
    r.body.initial = pose;
    r.model = SkidSteer("skid_steer_4wd.urdf");
  }
  r.body.limits.v_max = r.body.limits.w_max = 10.0;
  return r;
}

// The scene's one robot started at `start` rotated by `angle` about the
// vertical through the origin and moved by `shift`, driven at (v, w) for
// `seconds`; its poses rotated and moved back.
std::vector<Pose2> RunRotated(Robot robot, const Pose2& start, double angle, const Eigen::Vector2d& shift, double v,
                              double w, double seconds, bool shared_inverse_mass = true,
                              const SurfaceSpec& ground = {}) {
  const Eigen::Rotation2Dd rot(angle);
  const Eigen::Vector2d p = rot * Eigen::Vector2d(start.x, start.y) + shift;
  BulletWorldSpec spec;
  spec.shared_inverse_mass = shared_inverse_mass;
  spec.ground.surface = ground;
  spec.robots.push_back(RobotAt(robot, {p.x(), p.y(), start.theta + angle}));
  BulletEngine e(spec);
  e.ApplyCommand(0, Vel(v, w));
  std::vector<Pose2> back;
  const long long steps = std::llround(seconds / kDt);
  for (long long k = 0; k < steps; ++k) {
    e.Step();
    const Pose2 s = e.State(0).pose;
    const Eigen::Vector2d q = rot.inverse() * (Eigen::Vector2d(s.x, s.y) - shift);
    back.push_back({q.x(), q.y(), WrapAngle(s.theta - angle)});
  }
  return back;
}

struct Deviation {
  double position = 0.0, heading = 0.0;
};
Deviation Largest(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  Deviation d;
  for (std::size_t k = 0; k < a.size(); ++k) {
    d.position = std::max(d.position, std::hypot(a[k].x - b[k].x, a[k].y - b[k].y));
    d.heading = std::max(d.heading, std::abs(WrapAngle(a[k].theta - b[k].theta)));
  }
  return d;
}

struct Motion {
  const char* name;
  double v, w;
};

// The same scene turned about the vertical by 0.3, pi/4 and 2 rad and moved
// by (3.7, -2.1) m gives the same 10 s trajectories, turned and moved back,
// as the scene itself: driving straight, on a circle and spinning in place,
// from rest; and on the circle with Bullet's row setup (shared_inverse_mass
// off) and on a surface with lateral_friction (the ellipse). Measured: at most 3e-12 m and 1e-13 rad apart for the burger, 1e-11 m
// and 3e-13 rad for the 4-wheel skid steer: rounding, amplified over 10 000
// steps. Bound: 1e-9 m and 1e-9 rad. The old solver's world-fixed friction
// rows gave up to 7 mm and 7 mrad for the burger, 1.3 m and 0.68 rad for the
// skid steer on its circle.
void ExpectTheSameTurnedBack(Robot robot) {
  const Pose2 start{0.3, -0.2, 0.1};
  const bool burger = robot == Robot::kBurger;
  const Motion motions[] = {
      {"straight", burger ? 0.2 : 0.5, 0.0}, {"circle", burger ? 0.2 : 0.4, 0.5}, {"spin", 0.0, 1.0}};
  for (const Motion& m : motions) {
    const std::vector<Pose2> reference = RunRotated(robot, start, 0.0, {0, 0}, m.v, m.w, 10.0);
    for (const double angle : {0.3, std::numbers::pi / 4, 2.0}) {
      const Deviation d = Largest(reference, RunRotated(robot, start, angle, {3.7, -2.1}, m.v, m.w, 10.0));
      EXPECT_LT(d.position, 1e-9) << m.name << " turned by " << angle;
      EXPECT_LT(d.heading, 1e-9) << m.name << " turned by " << angle;
    }
  }
  // Bullet's own row setup, with the same friction frames.
  const std::vector<Pose2> reference = RunRotated(robot, start, 0.0, {0, 0}, motions[1].v, 0.5, 10.0, false);
  const Deviation d = Largest(reference, RunRotated(robot, start, 2.0, {3.7, -2.1}, motions[1].v, 0.5, 10.0, false));
  EXPECT_LT(d.position, 1e-9) << "with Bullet's rows";
  EXPECT_LT(d.heading, 1e-9) << "with Bullet's rows";
  // An anisotropic surface (the ellipse mu = 0.8 along the wheels, mu2 = 0.3
  // across): its frame turns with the wheels.
  SurfaceSpec grooved;
  grooved.friction = 0.8;
  grooved.lateral_friction = 0.3;
  const std::vector<Pose2> ellipse = RunRotated(robot, start, 0.0, {0, 0}, motions[1].v, 0.5, 10.0, true, grooved);
  const Deviation e =
      Largest(ellipse, RunRotated(robot, start, std::numbers::pi / 4, {3.7, -2.1}, motions[1].v, 0.5, 10.0, true, grooved));
  EXPECT_LT(e.position, 1e-9) << "on the ellipse";
  EXPECT_LT(e.heading, 1e-9) << "on the ellipse";
}

TEST(ContactSolver, TheSameSceneTurnedGivesTheSameTrajectoriesTurnedBackForABurger) {
  ExpectTheSameTurnedBack(Robot::kBurger);
}

TEST(ContactSolver, TheSameSceneTurnedGivesTheSameTrajectoriesTurnedBackForASkidSteer) {
  ExpectTheSameTurnedBack(Robot::kSkid4);
}

// A stopped burger (its motors hold the wheels still) on mu = 0.05, pushed
// by 2 N, slides as one block. Coulomb's disc resists with mu N whichever
// way it slides: with the caster's 0.01 taking a twentieth of the load,
// 0.47 N, so a = 1.52 m/s^2, between (F - mu m g) / m = 1.51 and
// (F - 0.9 mu m g) / m = 1.56, and the same at every heading and for every
// direction of the push (measured within 1e-3 of each other over the
// directions, 1e-9 over the headings). The old world-fixed rows, which
// stepped the friction off the slip, let it slide along the world's
// diagonal at 1.65 m/s^2 (0.71 mu N).
TEST(ContactSolver, SlidingFrictionIsTheCoulombDiscAtEveryHeading) {
  for (const double along : {0.0, std::numbers::pi / 4, -std::numbers::pi / 4, 2.5}) {
    double first = 0.0;
    for (const double heading : {0.0, std::numbers::pi / 4, 0.3, 2.0}) {
      BulletWorldSpec spec;
      spec.ground.surface.friction = 0.05;
      BulletRobotSpec r = TurtleBot3RobotSpec("r", {0, 0, heading});
      r.body.disturbance.force_x = 2.0 * std::cos(along);
      r.body.disturbance.force_y = 2.0 * std::sin(along);
      spec.robots.push_back(r);
      BulletEngine e(spec);
      e.ApplyCommand(0, Vel(0.0, 0.0));
      auto at = [&](double t) {
        while (e.time() < t - 0.5 * kDt) e.Step();
        return Eigen::Vector2d(e.State(0).pose.x, e.State(0).pose.y);
      };
      const double h = 0.2;
      const Eigen::Vector2d p0 = at(0.1), p1 = at(0.1 + h), p2 = at(0.1 + 2 * h);
      const Eigen::Vector2d dir(std::cos(heading + along), std::sin(heading + along));
      const double a = (p2 - 2.0 * p1 + p0).dot(dir) / (h * h);
      const double m = e.mass(0), g = e.spec().gravity;
      EXPECT_GT(a, (2.0 - 0.05 * m * g) / m) << "heading " << heading << ", force at " << along;
      EXPECT_LT(a, (2.0 - 0.9 * 0.05 * m * g) / m) << "heading " << heading << ", force at " << along;
      if (heading == 0.0) first = a;
      EXPECT_NEAR(a, first, 1e-9) << "heading " << heading << ", force at " << along;
    }
  }
}

// A surface with friction (mu) 0.1 and lateral_friction (mu2) 0.05: a
// stopped burger (motors holding its wheels) pushed by 2 N across its
// heading slides against mu2 N at its wheels, pushed by 1.2 N along it (less
// tips it onto its chassis) against mu N, at any heading. Accelerations
// between (F - mu_i m g) / m and F / m (the caster's 0.01 takes a little of
// the load); on an isotropic 0.05 it slides across the same way, and along
// it three times as fast.
TEST(ContactSolver, LateralFrictionActsAcrossTheWheelsOnly) {
  for (const double heading : {0.0, 0.3, 2.0}) {
    for (const bool across : {true, false}) {
      for (const bool isotropic : {false, true}) {
        BulletWorldSpec spec;
        spec.ground.surface.friction = isotropic ? 0.05 : 0.1;
        spec.ground.surface.lateral_friction = 0.05;
        BulletRobotSpec r = TurtleBot3RobotSpec("r", {0, 0, heading});
        (across ? r.body.disturbance.force_y : r.body.disturbance.force_x) = across ? 2.0 : 1.2;
        spec.robots.push_back(r);
        BulletEngine e(spec);
        e.ApplyCommand(0, Vel(0.0, 0.0));
        auto at = [&](double t) {
          while (e.time() < t - 0.5 * kDt) e.Step();
          return Eigen::Vector2d(e.State(0).pose.x, e.State(0).pose.y);
        };
        const double h = 0.1;
        const Eigen::Vector2d p0 = at(0.1), p1 = at(0.1 + h), p2 = at(0.1 + 2 * h);
        const double phi = heading + (across ? std::numbers::pi / 2 : 0.0);
        const double a = (p2 - 2.0 * p1 + p0).dot(Eigen::Vector2d(std::cos(phi), std::sin(phi))) / (h * h);
        const double m = e.mass(0), g = e.spec().gravity;
        const double force = across ? 2.0 : 1.2, mu = across ? 0.05 : spec.ground.surface.friction;
        EXPECT_GT(a, 0.98 * (force - mu * m * g) / m) << heading << (across ? " across" : " along");
        EXPECT_LT(a, force / m) << heading << (across ? " across" : " along");
        if (!across && !isotropic) EXPECT_LT(a, (force - 0.07 * m * g) / m);  // the wheels grip with mu, not mu2
      }
    }
  }
}

// ---- the 2-D block ------------------------------------------------------------

double Objective(const Eigen::Matrix2d& K, const Eigen::Vector2d& b, const Eigen::Vector2d& l) {
  return 0.5 * l.dot(K * l) + b.dot(l);
}

// For random contacts (K symmetric positive definite, up to 100:1 between
// its eigenvalues; slips b; limits a disc or an ellipse up to 20:1): inside
// the ellipse the impulse stops the slip; on it, the slip left points
// against the ellipse's outward normal (maximal dissipation), and no point
// of the ellipse does better on the objective (checked against 720 points
// of its boundary and the impulse scaled inwards).
TEST(CoulombImpulse, StopsTheSlipOrMeetsTheEllipseWhereTheSlipOpposesIt) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0), logu(-1.0, 1.0);
  int inside = 0, boundary = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const double angle = 3.0 * u(rng);
    const Eigen::Matrix2d R = Eigen::Rotation2Dd(angle).toRotationMatrix();
    const Eigen::Matrix2d K = R * Eigen::Vector2d(std::pow(10.0, logu(rng)), std::pow(10.0, logu(rng))).asDiagonal() *
                              R.transpose();
    const Eigen::Vector2d b(u(rng), u(rng));
    const double a1 = std::pow(10.0, logu(rng)) * 0.3;
    const double a2 = trial % 2 ? a1 : a1 * std::pow(20.0, u(rng));
    const Eigen::Vector2d l = internal::CoulombImpulse(K, b, a1, a2);
    const Eigen::Vector2d slip = K * l + b;
    const double e = (l(0) / a1) * (l(0) / a1) + (l(1) / a2) * (l(1) / a2);
    ASSERT_LE(e, 1.0 + 1e-12);
    if (e < 1.0 - 1e-9) {
      ++inside;
      EXPECT_LT(slip.norm(), 1e-12 * (1.0 + b.norm())) << trial;
      continue;
    }
    ++boundary;
    const Eigen::Vector2d normal(l(0) / (a1 * a1), l(1) / (a2 * a2));
    EXPECT_LT(std::abs(slip.x() * normal.y() - slip.y() * normal.x()), 1e-9 * slip.norm() * normal.norm()) << trial;
    EXPECT_LE(slip.dot(normal), 1e-12) << trial;
    const double best = Objective(K, b, l);
    for (int k = 0; k < 720; ++k) {
      const double t = 2.0 * std::numbers::pi * k / 720.0;
      EXPECT_GE(Objective(K, b, {a1 * std::cos(t), a2 * std::sin(t)}), best - 1e-12) << trial;
    }
    EXPECT_GE(Objective(K, b, 0.99 * l), best - 1e-12) << trial;
  }
  EXPECT_GT(inside, 100);
  EXPECT_GT(boundary, 100);
}

// On a disc the answer does not depend on the basis: the same contact in
// turned axes gives the same impulse, turned.
TEST(CoulombImpulse, OnADiscTheAnswerTurnsWithTheBasis) {
  const Eigen::Matrix2d K = (Eigen::Matrix2d() << 60.0, 3.0, 3.0, 1.2).finished();  // a wheel: light along x
  const Eigen::Vector2d b(0.3, -0.8);
  const Eigen::Vector2d l = internal::CoulombImpulse(K, b, 0.05, 0.05);
  EXPECT_NEAR(l.norm(), 0.05, 1e-15);
  for (const double angle : {0.3, std::numbers::pi / 4, 2.0}) {
    const Eigen::Matrix2d R = Eigen::Rotation2Dd(angle).toRotationMatrix();
    const Eigen::Vector2d turned = internal::CoulombImpulse(R * K * R.transpose(), R * b, 0.05, 0.05);
    EXPECT_LT((turned - R * l).norm(), 1e-15) << angle;
  }
  EXPECT_EQ(internal::CoulombImpulse(K, b, 0.0, 0.0), Eigen::Vector2d::Zero());
  // A limit of 0 frees that direction: the other is a clamped row.
  const Eigen::Vector2d one = internal::CoulombImpulse(K, b, 0.0, 0.05);
  EXPECT_EQ(one(0), 0.0);
  EXPECT_NEAR(one(1), 0.05, 1e-15);  // -b_y / K_yy = 0.67, clamped
}

}  // namespace
}  // namespace formation
