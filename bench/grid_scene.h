// What the Bullet and MuJoCo benchmarks share: their scene (TurtleBot3
// burgers on a square grid, far apart, each driving a circle), the rate
// counters, the accuracy test against the unicycle arc, and (interleave.h)
// the interleaved timing that measures a ratio of two steppers in one run.
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "formation/core/geometry.h"
#include "formation/engine/bullet_engine.h"
#include "formation/engine/kinematic_engine.h"
#include "interleave.h"

namespace formation::bench {

constexpr double kV = 0.1;        // m/s: every robot drives a circle of radius kV / kW
constexpr double kW = 0.5;        // rad/s
constexpr double kSpacing = 1.0;  // m between grid cells: robots never meet

// n positions on a square grid kSpacing apart, all heading along x.
inline std::vector<Pose2> GridPoses(int n) {
  const int side = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  std::vector<Pose2> poses;
  for (int i = 0; i < n; ++i) poses.push_back({kSpacing * (i % side), kSpacing * (i / side), 0.0});
  return poses;
}

// n burgers on the grid, with the engine's default solver settings.
inline BulletWorldSpec Grid(int n, bool split_islands = true) {
  BulletWorldSpec spec;
  spec.split_islands = split_islands;
  const std::vector<Pose2> poses = GridPoses(n);
  for (int i = 0; i < n; ++i) spec.robots.push_back(TurtleBot3RobotSpec("r" + std::to_string(i), poses[i]));
  return spec;
}

// The engine with every robot commanded onto its circle.
inline std::unique_ptr<BulletEngine> Driving(const BulletWorldSpec& spec) {
  auto e = std::make_unique<BulletEngine>(spec);
  for (int i = 0; i < e->num_bodies(); ++i) e->ApplyCommand(i, {Command::Mode::kVelocity, kV, kW});
  return e;
}

// One iteration = one step of n robots of dt seconds.
inline void SetRates(benchmark::State& state, int n, double dt) {
  state.SetItemsProcessed(state.iterations() * n);  // robot steps
  state.counters["robot_steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * n, benchmark::Counter::kIsRate);
  state.counters["real_time_factor"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * dt, benchmark::Counter::kIsRate);
  state.counters["robots"] = n;
}

// The largest position and heading errors of a pose from the exact unicycle
// arc at (v, w), over `steps` steps of dt from the origin: step() advances
// the simulation one step, pose() reads the axle-centre pose.
struct ArcError {
  double position = 0.0;  // m
  double heading = 0.0;   // rad
};
template <class Step, class Pose>
ArcError ArcErrors(Step&& step, Pose&& pose, double v, double w, double dt, int steps) {
  Pose2 ref;
  ArcError err;
  for (int k = 0; k < steps; ++k) {
    step();
    ref = IntegrateUnicycle(ref, v, w, dt);
    const Pose2 p = pose();
    err.position = std::max(err.position, std::hypot(p.x - ref.x, p.y - ref.y));
    err.heading = std::max(err.heading, std::abs(WrapAngle(p.theta - ref.theta)));
  }
  return err;
}

}  // namespace formation::bench
