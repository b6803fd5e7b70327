// One Bullet world stepped on several threads (BulletWorldSpec::threads,
// internal/threaded_world.h): the same run, bit for bit, at 1, 2 and 4
// threads, on a scene that takes every parallel path (on several threads the
// solver batches are also cut finer than on one).
#include <gtest/gtest.h>

#include <bit>
#include <cstdio>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "formation/engine/bullet_engine.h"
#include "formation/robots/shipped.h"
#include "formation/robots/urdf.h"
#include "internal/threaded_world.h"

namespace formation {
namespace {

constexpr double kCell = 4.0;  // m between copies of the scene
constexpr int kCells = 4;
constexpr int kSteps = 2500;  // 2.5 s at 1 kHz

Command Vel(double v, double w) { return {Command::Mode::kVelocity, v, w}; }

struct Scene {
  BulletWorldSpec spec;
  std::vector<Command> commands;  // per robot
};

// kCells copies, side by side, of: two burgers driven head-on into each
// other (contacts between robots made during a narrowphase, islands that
// merge); two burgers driven past each other close enough for their parts
// to graze (contacts made and broken); a waffle_pi turning into a wall; a
// standing burger pushed by a moving box (a batch that touches a kinematic
// body); a skid steer on a patch with rolling friction (rows Bullet builds);
// a burger on a circle over a bump (an island of its own).
Scene MakeScene(int threads) {
  Scene s;
  s.spec.threads = threads;
  UrdfOptions urdf;
  urdf.load_visual_meshes = false;
  const auto skid_model = LoadRobotModel(ShippedRobotsDir() + "/skid_steer/urdf/skid_steer_4wd.urdf", urdf);
  auto add = [&](BulletRobotSpec r, Command c) {
    r.body.name = "r" + std::to_string(s.spec.robots.size());
    s.spec.robots.push_back(r);
    s.commands.push_back(c);
  };
  const double pi = std::numbers::pi;
  for (int c = 0; c < kCells; ++c) {
    const double x = kCell * c;
    add(TurtleBot3RobotSpec("", {x - 0.3, 0.0, 0.0}), Vel(0.2, 0.0));
    add(TurtleBot3RobotSpec("", {x + 0.3, 0.0, pi}), Vel(0.2, 0.0));
    add(TurtleBot3RobotSpec("", {x - 0.5, 0.6, 0.0}), Vel(0.2, 0.0));
    add(TurtleBot3RobotSpec("", {x + 0.5, 0.73, pi}), Vel(0.2, 0.0));
    add(TurtleBot3RobotSpec("", {x, -0.8, 0.0}, TurtleBot3Model::kWafflePi), Vel(0.2, 0.3));
    add(TurtleBot3RobotSpec("", {x + 1.0, -1.6, pi / 2}), Vel(0.0, 0.0));
    BulletRobotSpec skid;
    skid.model = skid_model;
    skid.body.initial = {x - 1.2, 1.4, 0.0};
    add(skid, Vel(0.2, 0.8));
    add(TurtleBot3RobotSpec("", {x - 1.2, -1.2, 0.0}), Vel(0.15, 0.5));

    ObstacleSpec wall;
    wall.name = "wall" + std::to_string(c);
    wall.size = {0.1, 0.6, 0.3};
    wall.pose = {x + 0.4, -0.6, 0.0};
    s.spec.obstacles.push_back(wall);
    ObstacleSpec box;
    box.name = "box" + std::to_string(c);
    box.size = {0.2, 0.4, 0.2};
    box.pose = {x + 0.5, -1.6, 0.0};
    box.velocity = {0.25, 0.0};
    s.spec.obstacles.push_back(box);
    FrictionPatch patch;
    patch.x_min = x - 1.6, patch.x_max = x - 0.8, patch.y_min = 1.0, patch.y_max = 1.8;
    patch.surface.rolling_friction = 0.002;
    s.spec.ground.patches.push_back(patch);
    BumpSpec bump;
    bump.name = "bump" + std::to_string(c);
    bump.pose = {x - 1.2, -0.6, 0.0};
    bump.length = 0.05;
    bump.width = 0.3;
    bump.height = 0.01;
    bump.ramp_length = 0.03;
    s.spec.bumps.push_back(bump);
  }
  return s;
}

struct Trace {
  std::vector<std::uint64_t> bits;  // every step's readings, as bit patterns
  internal::ThreadingCounts counts;
  std::vector<Pose2> last;
};

Trace Step(int threads) {
  const Scene scene = MakeScene(threads);
  BulletEngine e(scene.spec);
  for (int i = 0; i < e.num_bodies(); ++i) e.ApplyCommand(i, scene.commands[static_cast<std::size_t>(i)]);
  Trace run;
  auto put = [&run](double v) { run.bits.push_back(std::bit_cast<std::uint64_t>(v)); };
  for (int k = 0; k < kSteps; ++k) {
    e.Step();
    for (int i = 0; i < e.num_bodies(); ++i) {
      const BodyState s = e.State(i);
      put(s.pose.x), put(s.pose.y), put(s.pose.theta), put(s.v), put(s.w);
      const Pose3 root = e.RootPose(i);
      put(root.position.z()), put(root.rotation.w()), put(root.rotation.x());
      const Odometry o = e.ReadOdometry(i);
      put(o.v), put(o.w);
      for (int w = 0; w < e.num_wheels(i); ++w) {
        const WheelSlip slip = e.Slip(i, w);
        put(slip.rim_speed), put(slip.lateral_speed);
      }
    }
  }
  run.counts = internal::Counts(internal::EngineAccess::World(e));
  for (int i = 0; i < e.num_bodies(); ++i) run.last.push_back(e.State(i).pose);
  return run;
}

// The first reading where two runs differ, as "step k, robot i" text.
std::string FirstDifference(const Trace& a, const Trace& b) {
  const std::size_t per_step = a.bits.size() / kSteps;
  for (std::size_t j = 0; j < a.bits.size() && j < b.bits.size(); ++j)
    if (a.bits[j] != b.bits[j]) return "step " + std::to_string(j / per_step) + ", reading " + std::to_string(j % per_step);
  return a.bits.size() == b.bits.size() ? "none" : "lengths";
}

TEST(ThreadedStep, TheSameRunBitForBitAtOneTwoAndFourThreads) {
  const Trace one = Step(1);
  for (int threads : {2, 4}) {
    const Trace many = Step(threads);
    EXPECT_TRUE(one.bits == many.bits) << threads << " threads: first difference at " << FirstDifference(one, many);
    // Every parallel path was taken.
    EXPECT_EQ(many.counts.parallel_pair_passes, kSteps) << threads;
    EXPECT_GT(many.counts.manifolds_made, 0) << threads;
    EXPECT_GT(many.counts.reorders, 0) << threads;
    EXPECT_GT(many.counts.parallel_batches + many.counts.shared_batches, 2 * kSteps) << threads;  // batches a step
    EXPECT_GT(many.counts.parallel_batches, kSteps / 2) << threads;
    EXPECT_GT(many.counts.shared_batches, 0) << threads;
    EXPECT_GT(many.counts.fine_cuts, kSteps / 2) << threads;  // batches cut finer than one thread's
    std::printf("%d threads: %lld parallel narrowphases, %lld manifolds made and %lld released in them, %lld "
                "reorders; %lld batches solved in parallel, %lld on the calling thread; %lld steps cut finer\n",
                threads, many.counts.parallel_pair_passes, many.counts.manifolds_made, many.counts.manifolds_released,
                many.counts.reorders, many.counts.parallel_batches, many.counts.shared_batches, many.counts.fine_cuts);
  }
  EXPECT_EQ(one.counts.parallel_pair_passes, 0);
  EXPECT_EQ(one.counts.fine_cuts, 0);  // one thread: Bullet's own cut
  // The scene did what it says: the head-on pair met and stayed apart, the
  // box reached the standing burger.
  for (int c = 0; c < kCells; ++c) {
    const Pose2& a = one.last[static_cast<std::size_t>(8 * c)];
    const Pose2& b = one.last[static_cast<std::size_t>(8 * c + 1)];
    EXPECT_LT(a.x, b.x) << "cell " << c;
    EXPECT_LT(b.x - a.x, 0.25) << "cell " << c;
    EXPECT_GT(one.last[static_cast<std::size_t>(8 * c + 5)].x, kCell * c + 1.05) << "cell " << c;
  }
}

TEST(ThreadedStep, ThreadsOutOfRangeAreRefused) {
  BulletWorldSpec spec;
  spec.robots.push_back(TurtleBot3RobotSpec("r", {0, 0, 0}));
  for (int bad : {0, -1, BulletWorldSpec::kMaxThreads + 1}) {
    spec.threads = bad;
    try {
      BulletEngine e(spec);
      ADD_FAILURE() << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("threads = " + std::to_string(bad)), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace formation
