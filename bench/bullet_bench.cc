// The Bullet engine at scale: robot steps per second and real-time factor
// for 1, 10, 100 and 1000 TurtleBot3 burgers at 1 kHz; the same bodies
// stepped by bare Bullet (no testbed code around the step: no contact
// callback, no overlap filter, no limits or motor updates); the ratio of
// the two measured in one run, interleaved; and the accuracy against the
// unicycle model that picked the solver settings. Results: BENCHMARKS.md.
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "formation/engine/bullet_engine.h"
#include "formation/engine/kinematic_engine.h"
#include "grid_scene.h"
#include "internal/bullet_robot.h"
#include "internal/mass_matrix.h"

namespace formation {
namespace {

using bench::Driving;
using bench::Grid;
using bench::Interleave;
using bench::SetRates;

// Bullet's own btMultiBodyDynamicsWorld, as shipped (its island callback
// scans all constraints per island), with the engine's solver settings.
internal::WorldParts StockWorld(const BulletWorldSpec& spec) {
  internal::WorldParts p;
  p.config = std::make_unique<btDefaultCollisionConfiguration>();
  p.dispatcher = std::make_unique<btCollisionDispatcher>(p.config.get());
  p.broadphase = std::make_unique<btDbvtBroadphase>();
  p.solver = std::make_unique<btMultiBodyConstraintSolver>();
  p.world = std::make_unique<btMultiBodyDynamicsWorld>(p.dispatcher.get(), p.broadphase.get(), p.solver.get(),
                                                       p.config.get());
  p.world->setGravity(btVector3(0, 0, -spec.gravity));
  p.world->getSolverInfo().m_numIterations = spec.solver_iterations;
  p.world->getSolverInfo().m_erp2 = spec.contact_erp;
  p.world->getSolverInfo().m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;
  if (spec.warm_start_contacts) {
    p.world->getSolverInfo().m_solverMode |= SOLVER_USE_ARTICULATED_WARMSTARTING;
    p.world->getSolverInfo().m_articulatedWarmstartingFactor = 1.0;
  }
  p.world->getSimulationIslandManager()->setSplitIslands(true);  // unsplit, it skips every motor
  return p;
}

// The same robots in a world built and stepped with Bullet's API only.
class BareWorld {
 public:
  explicit BareWorld(const BulletWorldSpec& spec, bool stock = false)
      : parts_(stock ? StockWorld(spec) : internal::MakeWorld(spec)) {
    ground_ = internal::MakeGround(&plane_);
    parts_.world->addCollisionObject(ground_.get(), internal::kTerrainGroup, internal::kTerrainMask);
    const BulletRobotSpec& r0 = spec.robots.front();
    tmpl_ = internal::BuildRobotTemplate(r0.model, FindDrive(*r0.model, r0.drive), 0.0,
                                         Eigen::Vector3d(0, 0, 0.05), r0.body.name);
    // No contact callback here: a collider's own friction applies. The base
    // (caster and chassis) gets the caster's, as the engine gives casters.
    internal::ColliderTag tag;
    tag.chassis_friction = r0.caster_friction;
    for (const BulletRobotSpec& r : spec.robots) {
      robots_.push_back(internal::AddRobot(*parts_.world, *tmpl_, r.body.initial, 0.0, 0.0, spec.time_step, tag));
      const DriveModel& d = tmpl_->drive;
      for (std::size_t k = 0; k < d.wheels.size(); ++k)
        robots_.back().wheel_motors[k]->setVelocityTarget(
            d.wheels[k].forward_sign * d.RimSpeed(d.wheels[k], bench::kV, bench::kW) / d.wheels[k].radius);
    }
    dt_ = spec.time_step;
  }
  ~BareWorld() {
    for (internal::RobotInstance& r : robots_) internal::RemoveRobot(*parts_.world, r);
    parts_.world->removeCollisionObject(ground_.get());
  }
  void Step() { parts_.world->stepSimulation(dt_, 0, dt_); }
  double x(int i) const { return robots_[i].mb->getBasePos().x(); }
  // Contact points in the world's manifolds, per robot.
  double ContactsPerRobot() const {
    btDispatcher* d = parts_.world->getDispatcher();
    int points = 0;
    for (int i = 0; i < d->getNumManifolds(); ++i) points += d->getManifoldByIndexInternal(i)->getNumContacts();
    return static_cast<double>(points) / static_cast<double>(robots_.size());
  }

 private:
  internal::WorldParts parts_;
  btStaticPlaneShape plane_{btVector3(0, 0, 1), 0};
  std::unique_ptr<btCollisionObject> ground_;
  std::shared_ptr<internal::RobotTemplate> tmpl_;
  std::vector<internal::RobotInstance> robots_;
  double dt_ = 1e-3;
};

// One iteration: BulletEngine::Step() for n robots (limits, motor targets,
// kinematic obstacles, one Bullet step with the testbed's contact callback
// and overlap filter).
void BM_BulletEngineStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  auto e = Driving(Grid(n));
  for (int k = 0; k < 200; ++k) e->Step();  // settle, reach speed
  for (auto _ : state) e->Step();
  if (!std::isfinite(e->State(0).pose.x)) state.SkipWithError("non-finite pose");
  SetRates(state, n, e->time_step());
}
BENCHMARK(BM_BulletEngineStep)->Arg(1)->Arg(10)->Arg(100)->Arg(1000)->Repetitions(5)->ReportAggregatesOnly(true);

// The same on `threads` threads (BulletWorldSpec::threads), in wall time.
void BM_BulletEngineStepThreads(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  BulletWorldSpec spec = Grid(n);
  spec.threads = static_cast<int>(state.range(1));
  auto e = Driving(spec);
  for (int k = 0; k < 200; ++k) e->Step();
  for (auto _ : state) e->Step();
  SetRates(state, n, e->time_step());
  state.counters["threads"] = spec.threads;
}
BENCHMARK(BM_BulletEngineStepThreads)
    ->Args({100, 1})->Args({100, 2})->Args({1000, 1})->Args({1000, 2})
    ->UseRealTime()->Repetitions(5)->ReportAggregatesOnly(true);

// One iteration: btMultiBodyDynamicsWorld::stepSimulation for the same n
// robots built with the same shapes, masses and solver settings, and no
// testbed code around the step.
void BM_BareBulletStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  BareWorld bare(Grid(n));
  for (int k = 0; k < 200; ++k) bare.Step();
  for (auto _ : state) bare.Step();
  if (!std::isfinite(bare.x(0))) state.SkipWithError("non-finite pose");
  SetRates(state, n, 1e-3);
  state.counters["contacts_per_robot"] = bare.ContactsPerRobot();
}
BENCHMARK(BM_BareBulletStep)->Arg(1)->Arg(10)->Arg(100)->Arg(1000)->Repetitions(5)->ReportAggregatesOnly(true);

// The same with Bullet's stock world class (BM_BareBulletStep uses the
// engine's world class, whose only change is the island callback).
void BM_StockBulletStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  BareWorld bare(Grid(n), /*stock=*/true);
  for (int k = 0; k < 200; ++k) bare.Step();
  for (auto _ : state) bare.Step();
  if (!std::isfinite(bare.x(0))) state.SkipWithError("non-finite pose");
  SetRates(state, n, 1e-3);
}
BENCHMARK(BM_StockBulletStep)->Arg(1)->Arg(100)->Arg(1000)->Repetitions(3)->ReportAggregatesOnly(true);

// The engine against a world of Bullet's API only, in one run: blocks of
// steps alternate between the engine and that world (same robots, same
// motion), so machine noise hits both alike. Blocks of ~20 ms engine time
// (10 steps at 1000 robots, where a step already streams the whole world
// through the caches). Reported time is the engine's; `ratio` (median over
// blocks) and `ratio`_total (of the totals) are engine / other time.
void EngineAgainst(benchmark::State& state, bool stock, const char* ratio, const char* other) {
  const int n = static_cast<int>(state.range(0));
  const int block = std::max(10, 2000 / n);
  auto e = Driving(Grid(n));
  BareWorld bare(Grid(n), stock);
  for (int k = 0; k < 200; ++k) {
    e->Step();
    bare.Step();
  }
  const bench::Interleaved t = Interleave(state, block, [&] { e->Step(); }, [&] { bare.Step(); });
  bench::SetInterleaved(state, t, block, n, ratio, "engine", other);
}

// The engine's own overhead: against bare Bullet, the engine's world and
// solver classes without the testbed's code around the step.
void BM_EngineOverBare(benchmark::State& state) { EngineAgainst(state, false, "overhead_ratio", "bare"); }
BENCHMARK(BM_EngineOverBare)
    ->Arg(1)->Arg(10)->Arg(100)->Arg(1000)
    ->UseManualTime()->MinTime(2.0)->Repetitions(5)->ReportAggregatesOnly(true);

// Against what a user would otherwise run: stock Bullet
// (btMultiBodyDynamicsWorld, btMultiBodyConstraintSolver) on the same robots
// with the same solver settings. engine_over_stock below 1: the engine is faster.
void BM_EngineOverStock(benchmark::State& state) { EngineAgainst(state, true, "engine_over_stock", "stock"); }
BENCHMARK(BM_EngineOverStock)
    ->Arg(1)->Arg(10)->Arg(100)->Arg(1000)
    ->UseManualTime()->MinTime(2.0)->Repetitions(5)->ReportAggregatesOnly(true);

// One world on several threads (BulletWorldSpec::threads) against one, in
// one run: blocks of steps alternate between an engine on one thread and
// the same robots on `threads` (wall time; the same motion, bit for bit).
// speedup is the median over blocks of the one-thread time / the threaded
// time; many_real_time_factor the threaded engine's simulated seconds per
// wall second.
void BM_ThreadsSpeedup(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const int block = std::max(10, 2000 / n);
  BulletWorldSpec one = Grid(n), many = Grid(n);
  many.threads = threads;
  auto a = Driving(one), b = Driving(many);
  for (int k = 0; k < 200; ++k) {
    a->Step();
    b->Step();
  }
  const bench::Interleaved t = Interleave(state, block, [&] { a->Step(); }, [&] { b->Step(); });
  bench::SetInterleaved(state, t, block, n, "speedup", "one", "many");
  state.counters["threads"] = threads;
  state.counters["many_real_time_factor"] =
      static_cast<double>(state.iterations()) * block * a->time_step() / t.b_seconds;
  if (a->State(n - 1).pose.x != b->State(n - 1).pose.x) state.SkipWithError("the threaded run differs");
}
BENCHMARK(BM_ThreadsSpeedup)
    ->Args({10, 2})->Args({100, 2})->Args({1000, 2})
    ->UseManualTime()->MinTime(2.0)->Repetitions(5)->ReportAggregatesOnly(true);

// The engine's row setup (one inverse mass matrix per robot and step,
// internal/contact_solver.cc) against Bullet's (an articulated-body pass per
// row), interleaved as above: speedup is the median over blocks of Bullet's
// time / the shared inverse's, and max_pose_difference_m the largest
// distance between the two runs' robots at the end (the same rows to
// rounding, so nearly the same motion).
void BM_SharedInverseMass(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int block = std::max(10, 2000 / n);
  BulletWorldSpec per_row_spec = Grid(n);
  per_row_spec.shared_inverse_mass = false;
  auto shared = Driving(Grid(n));
  auto per_row = Driving(per_row_spec);
  for (int k = 0; k < 200; ++k) {
    shared->Step();
    per_row->Step();
  }
  const bench::Interleaved t = Interleave(state, block, [&] { per_row->Step(); }, [&] { shared->Step(); });
  double diff = 0.0;
  for (int i = 0; i < n; ++i) {
    const Pose2 a = shared->State(i).pose, b = per_row->State(i).pose;
    diff = std::max(diff, std::hypot(a.x - b.x, a.y - b.y));
  }
  bench::SetInterleaved(state, t, block, n, "speedup", "per_row", "shared");
  state.counters["max_pose_difference_m"] = diff;
}
BENCHMARK(BM_SharedInverseMass)
    ->Arg(1)->Arg(10)->Arg(100)->Arg(1000)
    ->UseManualTime()->MinTime(2.0)->Repetitions(3)->ReportAggregatesOnly(true);

// Accuracy against the unicycle model: a burger rolling at (0.2 m/s,
// 0.5 rad/s) from the start, 10 s; errors of the axle-centre pose from the
// exact arc. Args: solver iterations, contact warm starting (0 or 1).
void BM_UnicycleAccuracy(benchmark::State& state) {
  const int iterations = static_cast<int>(state.range(0));
  bench::ArcError err;
  for (auto _ : state) {
    BulletWorldSpec spec;
    spec.solver_iterations = iterations;
    spec.warm_start_contacts = state.range(1) != 0;
    BulletRobotSpec r = TurtleBot3RobotSpec("r", {});
    r.body.v0 = 0.2;
    r.body.w0 = 0.5;
    spec.robots.push_back(r);
    BulletEngine e(spec);
    e.ApplyCommand(0, {Command::Mode::kVelocity, 0.2, 0.5});
    err = bench::ArcErrors([&] { e.Step(); }, [&] { return e.State(0).pose; }, 0.2, 0.5, e.time_step(), 10000);
  }
  state.counters["max_position_error_mm"] = err.position * 1e3;
  state.counters["max_heading_error_mrad"] = err.heading * 1e3;
  state.counters["steps_per_s"] = benchmark::Counter(10000.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_UnicycleAccuracy)
    ->ArgsProduct({{1, 2, 3, 4, 5, 7, 10, 20, 50}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// Accuracy in transients: a burger from rest through steps of the command
// (drive, turn both ways, turn in place, stop; 10 s), against the same run
// with 100 iterations (the solver converged). This is the solver's own error
// where warm starting helps least. Args: solver iterations, warm starting.
void BM_TransientAccuracy(benchmark::State& state) {
  auto run = [](int iterations, bool warm) {
    BulletWorldSpec spec;
    spec.solver_iterations = iterations;
    spec.warm_start_contacts = warm;
    spec.robots.push_back(TurtleBot3RobotSpec("r", {}));
    BulletEngine e(spec);
    std::vector<Pose2> path;
    for (int k = 0; k < 10000; ++k) {
      const double t = k * 1e-3;
      const double v = t < 2 ? 0.2 : t < 4 ? 0.2 : t < 6 ? 0.1 : 0.0;
      const double w = t < 2 ? 0.0 : t < 4 ? 1.0 : t < 6 ? -1.5 : t < 8 ? 2.0 : 0.0;
      e.ApplyCommand(0, {Command::Mode::kVelocity, v, w});
      e.Step();
      path.push_back(e.State(0).pose);
    }
    return path;
  };
  static const std::vector<Pose2> reference = run(100, true);
  double pos_err = 0.0, heading_err = 0.0;
  for (auto _ : state) {
    const std::vector<Pose2> path = run(static_cast<int>(state.range(0)), state.range(1) != 0);
    pos_err = heading_err = 0.0;
    for (std::size_t k = 0; k < path.size(); ++k) {
      pos_err = std::max(pos_err, std::hypot(path[k].x - reference[k].x, path[k].y - reference[k].y));
      heading_err = std::max(heading_err, std::abs(WrapAngle(path[k].theta - reference[k].theta)));
    }
  }
  state.counters["max_position_error_mm"] = pos_err * 1e3;
  state.counters["max_heading_error_mrad"] = heading_err * 1e3;
}
BENCHMARK(BM_TransientAccuracy)
    ->ArgsProduct({{1, 2, 3, 4, 5, 7, 10, 20}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// Cost per robot with island splitting off: the whole world in one solver
// batch (BulletWorldSpec::split_islands = false).
void BM_BulletEngineStepOneBatch(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  auto e = Driving(Grid(n, /*split_islands=*/false));
  for (int k = 0; k < 200; ++k) e->Step();
  for (auto _ : state) e->Step();
  SetRates(state, n, e->time_step());
}
BENCHMARK(BM_BulletEngineStepOneBatch)->Arg(1)->Arg(100)->Arg(1000)->Repetitions(3)->ReportAggregatesOnly(true);

// What one robot's rows need per step, M^-1 of a burger (n = 8), formed
// and inverted with InvertSpd (arg 0, the engine's) or Eigen's LLT (arg 1,
// its object reused), against what a row costs with Bullet's solver: one
// articulated-body solve (arg 2), 11 rows a burger.
void BM_MassInverse(benchmark::State& state) {
  const int method = static_cast<int>(state.range(0));
  internal::WorldParts world = internal::MakeWorld(BulletWorldSpec{});
  btStaticPlaneShape plane(btVector3(0, 0, 1), 0);
  auto ground = internal::MakeGround(&plane);
  world.world->addCollisionObject(ground.get(), internal::kTerrainGroup, internal::kTerrainMask);
  const BulletRobotSpec r = TurtleBot3RobotSpec("r", {});
  auto tmpl = internal::BuildRobotTemplate(r.model, FindDrive(*r.model, r.drive), 0.0, Eigen::Vector3d::Zero(), "r");
  internal::RobotInstance robot = internal::AddRobot(*world.world, *tmpl, {}, 0.1, 0.3, 1e-3, internal::ColliderTag{});
  for (int k = 0; k < 100; ++k) world.world->stepSimulation(1e-3, 0, 1e-3);
  const btMultiBody& mb = *robot.mb;
  const int n = 6 + mb.getNumDofs();
  internal::MassScratch scratch;
  Eigen::MatrixXd mass(n, n), inverse(n, n);
  Eigen::LLT<Eigen::MatrixXd> llt(n);
  btAlignedObjectArray<btScalar> sr;
  btAlignedObjectArray<btVector3> sv;
  const Eigen::VectorXd unit = Eigen::VectorXd::Unit(n, 6);
  Eigen::VectorXd delta(n);
  for (auto _ : state) {
    if (method == 2) {
      mb.calcAccelerationDeltasMultiDof(unit.data(), delta.data(), sr, sv);
    } else {
      internal::MassMatrix(mb, scratch, mass.data());
      if (method == 0) {
        internal::InvertSpd(mass.data(), n, inverse.data());
      } else {
        llt.compute(mass);
        inverse.setIdentity();
        llt.solveInPlace(inverse);
      }
    }
    benchmark::DoNotOptimize(inverse.data());
    benchmark::DoNotOptimize(delta.data());
  }
  static const char* const kLabels[] = {"M^-1 by InvertSpd", "M^-1 by Eigen's LLT", "Bullet, one row"};
  state.SetLabel(kLabels[method]);
  internal::RemoveRobot(*world.world, robot);
  world.world->removeCollisionObject(ground.get());
}
BENCHMARK(BM_MassInverse)->DenseRange(0, 2)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace
}  // namespace formation

BENCHMARK_MAIN();
