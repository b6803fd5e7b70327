// The Bullet physics engine: the same Engine interface as the kinematic
// engine, with every robot a btMultiBody (Featherstone) built from its URDF
// on a ground with friction patches, obstacles and bumps.
//
// - Bodies: each robot's links welded by fixed joints become one rigid body
//   (GroupRigidLinks); every movable joint is a multibody joint. Collision
//   shapes are the URDF's (boxes, cylinders, spheres; meshes as convex hulls,
//   simplified to at most 64 vertices); robots collide with each other, with
//   obstacles and bumps, never with themselves.
// - Drive: wheel joints (FindDrive) are driven by velocity motors
//   (btMultiBodyJointMotor) whose torque limit is the URDF effort limit or
//   DriveOverrides::wheel_effort. A command (v, w), or (v', w') integrated
//   into (v, w), is clipped by the robot's DriveLimits (as the kinematic
//   engine does) and turned into wheel speed targets
//   w_wheel = (v -+ w chi track / 2) / r, scaled down together when a wheel
//   would exceed its speed limit; chi is the drive's ICR expansion factor
//   (DriveModel::icr_expansion: 1 for a differential drive, Mandow's skid
//   steer model for several wheels a side, robots/drive.h).
// - Contact: a wheel on the ground or a bump uses that surface's friction
//   (Coulomb's mu and mu2, rolling, spinning), restitution and stiffness; a
//   caster uses the robot's caster_friction and any other robot part
//   chassis_friction. Robot-robot and robot-obstacle contacts multiply the
//   two parts' frictions (Bullet's rule). Friction is isotropic (the
//   Coulomb disc) or, for a wheel on a surface with lateral_friction, the
//   ellipse mu along the rolling direction, mu2 along the axle; each
//   contact's two friction rows lie in the wheel's (or the part's) frame
//   and are solved as one block, so the same scene at any heading gives the
//   same motion (internal/contact_solver.cc).
// - Disturbance: a robot's body.disturbance forces are pushed on its base
//   every step, before Bullet integrates (Bullet clears them after the
//   step): force_x along the base's heading (its x axis projected onto the
//   ground), force_y to its left, both horizontal, at the base's centre of
//   mass (the base body, payload included; not the wheels), and the torque
//   about the vertical. The sinusoidal part is evaluated at the middle of
//   the step, as the kinematic engine does for its speed terms.
// - Stepping: one fixed step (default 1 ms) per Step(); the control rate is
//   the caller's (Simulation's control_rate). Bullet draws no random numbers
//   unless randomize_solver_order is set, which the seed then seeds: a spec
//   always gives the same run, bit for bit.
// - Reading: State() is the ground truth of the axle centre
//   (DriveModel::axle_centre) projected onto the ground plane, its heading
//   the base's x axis projected onto the plane, (v, w) from the base's
//   velocity; ReadOdometry() is what wheel encoders report through the same
//   model, v = r (w_l + w_r) / 2, w = r (w_r - w_l) / (chi track) (means
//   over each side).
//
// - Settings: contact impulses, friction included, start from the last
//   step's (warm_start_contacts), and 4 solver iterations by default: over
//   10 s a TurtleBot3 at 0.2 m/s, 0.5 rad/s stays within 0.19 mm and
//   0.07 mrad of the unicycle arc, and through steps of the command within
//   0.21 mm and 0.87 mrad of the converged solver (BENCHMARKS.md, "Bullet
//   engine", "Solver settings", "Contact model"). The rows of contacts and wheel motors are
//   built from one inverse mass matrix per robot and step
//   (shared_inverse_mass; BENCHMARKS.md, "Row setup").
//
// Use (e.g. a world's robots on Bullet, in the world's order):
//   BulletWorldSpec spec;
//   for (const RobotSpec& r : world.robots) {
//     BulletRobotSpec b = TurtleBot3RobotSpec(r.body.name, r.body.initial);
//     b.body = r.body;                       // the world's limits and speeds
//     spec.robots.push_back(b);
//   }
//   spec.ground.patches.push_back({"ice", 1, -1, 3, 1, {.friction = 0.05}});
//   Simulation sim(world, std::make_unique<BulletEngine>(spec));
//   ... engine.Slip(robot, wheel) for slip figures.
// A robot from any URDF: BulletRobotSpec{.model = LoadRobotModel(path)}
// with DriveOverrides for what the URDF leaves out (often the effort limit).
//
// Bullet headers stay out of this file (it is built in double precision;
// users of this header need no Bullet defines).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "formation/engine/engine.h"
#include "formation/robots/drive.h"
#include "formation/robots/robot_model.h"
#include "formation/robots/shipped.h"

namespace formation {

namespace internal {
struct EngineAccess;
}

// How a surface touches a wheel.
// Friction is Coulomb's, isotropic by default: a sliding contact is resisted
// with friction x its normal force against the slip, whichever way it
// slides. For a wheel, lateral_friction (ODE and Gazebo's mu2) may differ
// from friction (mu): then friction is mu along the wheel's rolling
// direction, mu2 along its axle, and the limit an ellipse.
struct SurfaceSpec {
  double friction = 1.0;                  // Coulomb coefficient (mu), >= 0
  std::optional<double> lateral_friction;  // mu2 across a wheel's rolling direction, >= 0; unset: friction
  double rolling_friction = 0.0;   // m: resisting torque = rolling_friction * normal force, >= 0
  double spinning_friction = 0.0;  // m: torsional, about the contact normal, >= 0
  double restitution = 0.0;        // [0, 1]
  // Contact spring, N/m; 0: rigid contact (Bullet's constraint with ERP).
  double contact_stiffness = 0.0;  // >= 0
  double contact_damping = 0.0;    // N s/m, >= 0; used with contact_stiffness > 0
};

// An axis-aligned rectangle of the ground with its own surface. Where
// patches overlap, the one listed last applies.
struct FrictionPatch {
  std::string name;
  double x_min = 0.0, y_min = 0.0, x_max = 0.0, y_max = 0.0;  // m, min < max
  SurfaceSpec surface;
};

struct GroundSpec {
  SurfaceSpec surface;                // everywhere outside the patches
  std::vector<FrictionPatch> patches;
};

enum class ObstacleShape { kBox, kCylinder };

// A box or an upright cylinder standing on the ground. With a non-zero
// velocity or yaw_rate it is kinematic: it moves at that velocity whatever
// it hits, and pushes robots aside.
struct ObstacleSpec {
  std::string name;
  ObstacleShape shape = ObstacleShape::kBox;
  std::array<double, 3> size = {0.2, 0.2, 0.3};  // kBox: full extents x, y, z (m), each > 0
  double radius = 0.1;                           // kCylinder, m, > 0
  double height = 0.3;                           // kCylinder, m, > 0
  Pose2 pose;                                    // footprint centre (m) and yaw (rad) at t = 0
  std::array<double, 2> velocity = {0.0, 0.0};   // m/s, world frame
  double yaw_rate = 0.0;                         // rad/s
  double friction = 0.5;                         // >= 0 (multiplied by the robot part's)
  double restitution = 0.0;                      // [0, 1]
  bool moving() const { return velocity[0] != 0.0 || velocity[1] != 0.0 || yaw_rate != 0.0; }
};

// A low static obstacle robots drive over: a box (ramp_length 0) or a
// trapezoidal ramp rising over ramp_length, flat over length, falling over
// ramp_length, along its local x axis.
struct BumpSpec {
  std::string name;
  Pose2 pose;                // centre of the footprint (m), yaw (rad)
  double length = 0.1;       // m, flat top along local x, > 0
  double width = 1.0;        // m, along local y, > 0
  double height = 0.01;      // m, > 0
  double ramp_length = 0.0;  // m, >= 0
  SurfaceSpec surface;       // for the wheels on it
};

struct BulletRobotSpec {
  // Name, initial axle-centre pose and speeds, limits, and the disturbance:
  // its forces and torque act on the base (above); its speed terms (v, w,
  // v_amplitude, w_amplitude) are rejected (a speed offset has no force
  // equivalent on velocity-servoed wheels).
  BodySpec body;
  std::shared_ptr<const RobotModel> model;    // required (LoadRobotModel)
  DriveOverrides drive;                       // wheel choice and figures (FindDrive)
  double payload_mass = 0.0;                  // kg, >= 0, added to the base
  std::array<double, 3> payload_offset = {0.0, 0.0, 0.05};  // m, payload centre in the root link frame
  double caster_friction = 0.01;              // >= 0, casters against any surface (they roll)
  double chassis_friction = 0.5;              // >= 0, other non-wheel parts
};

struct BulletWorldSpec {
  static constexpr int kMaxThreads = 256;
  double time_step = 1e-3;  // s, > 0 (1 kHz)
  std::uint64_t seed = 1;   // seeds the solver's order randomisation (only used with randomize_solver_order)
  double gravity = 9.81;    // m/s^2, > 0, along -z
  int solver_iterations = 4;            // > 0 (BENCHMARKS.md, "Solver settings")
  double contact_erp = 0.2;             // (0, 1]: fraction of a penetration corrected per step
  // Start each step's contact impulses from the last step's (Bullet's
  // articulated warm starting, factor 1): fewer iterations for the same
  // accuracy. Off: Bullet's default, every step from zero.
  bool warm_start_contacts = true;
  // Solve islands (groups of touching bodies) in batches of about 128
  // constraint rows instead of the whole world at once: the same dynamics,
  // better cache use with many robots. (The engine replaces Bullet 3.24's
  // island callback, which skipped every motor unsplit and scanned all
  // constraints per island split; see internal/threaded_world.cc.)
  bool split_islands = true;
  // Build each step's contact and motor rows from one inverse mass matrix
  // per robot instead of Bullet's articulated-body pass per row: the same
  // rows to rounding, steps about 1.3x as fast (internal/contact_solver.cc).
  bool shared_inverse_mass = true;
  bool randomize_solver_order = false;  // Bullet's SOLVER_RANDMIZE_ORDER
  // Threads one step runs on: robots' dynamics, contact points and the
  // solver's batches of islands (robots that do not touch) in parallel. The
  // run is the same, bit for bit, for any number (internal/threaded_world.h);
  // with randomize_solver_order the batches are solved on one thread.
  int threads = 1;  // in [1, kMaxThreads]
  GroundSpec ground;
  std::vector<ObstacleSpec> obstacles;
  std::vector<BumpSpec> bumps;
  std::vector<BulletRobotSpec> robots;  // the engine's bodies, in this order
};

// A shipped TurtleBot3 (robots/turtlebot3): its URDF, loaded once per
// process without visual meshes and shared; TurtleBot3DriveOverrides(); the
// preset's v_max and w_max (0.22 m/s, 2.84 rad/s for the burger; 0.26 m/s,
// 1.82 rad/s for the waffle_pi) as limits. Throws RobotError if the files
// are missing.
BulletRobotSpec TurtleBot3RobotSpec(const std::string& name, const Pose2& pose,
                                    TurtleBot3Model model = TurtleBot3Model::kBurger);

// Throws std::invalid_argument naming the field and its value when a value
// is out of range, e.g. "robots[1] 'r2': payload_mass = -1: expected a
// finite value >= 0". BulletEngine's constructor calls it.
void ValidateBulletWorld(const BulletWorldSpec& spec);

// Slip of one wheel at the current state. Speeds are along the wheel's
// heading (the direction a positive rim speed drives it) unless lateral.
struct WheelSlip {
  double commanded_rim_speed = 0.0;  // m/s, motor target speed * radius
  double rim_speed = 0.0;            // m/s, measured joint speed * radius
  double longitudinal_speed = 0.0;   // m/s, ground-truth speed of the wheel centre along the heading
  double lateral_speed = 0.0;        // m/s, ground-truth speed of the wheel centre across it (lateral slip)
  // (commanded_rim_speed - longitudinal_speed) / max(|commanded_rim_speed|,
  // |longitudinal_speed|); 0 when both are below 1 mm/s. 0: rolling as
  // commanded; 1: spinning in place; -1: dragged while commanded to stop.
  double slip_ratio = 0.0;
  double rim_slip_ratio = 0.0;  // the same with the measured rim speed
};

// The disturbance pushed on a robot's base over the last step, in its body
// frame (x along the heading, y to the left).
struct DisturbanceForce {
  double force_x = 0.0;  // N
  double force_y = 0.0;  // N
  double torque = 0.0;   // N m, about the vertical
};

// Pose and velocity of an obstacle.
struct ObstacleState {
  Pose2 pose;
  double vx = 0.0, vy = 0.0, yaw_rate = 0.0;
};

class BulletEngine final : public Engine {
 public:
  // Validates the spec (std::invalid_argument), finds each robot's drive
  // (RobotError from FindDrive) and builds the world. Throws RobotError
  // when a robot cannot be built: a wheel without an effort limit, a moving
  // link without mass, an unsupported joint type.
  explicit BulletEngine(const BulletWorldSpec& spec);
  ~BulletEngine() override;
  BulletEngine(const BulletEngine&) = delete;
  BulletEngine& operator=(const BulletEngine&) = delete;

  int num_bodies() const override;
  double time() const override;
  double time_step() const override;
  void ApplyCommand(int body, const Command& command) override;
  void Step() override;
  BodyState State(int body) const override;
  Odometry ReadOdometry(int body) const override;
  bool Saturated(int body) const override;

  // The spec the engine was built from.
  const BulletWorldSpec& spec() const;
  const DriveModel& drive(int body) const;
  const RobotModel& model(int body) const;
  // Total mass of the robot, payload included, kg.
  double mass(int body) const;

  // Slip of wheel `wheel` (index into drive(body).wheels) of robot `body`.
  int num_wheels(int body) const;
  WheelSlip Slip(int body, int wheel) const;
  std::vector<WheelSlip> Slips(int body) const;
  // The speeds the drive is currently tracking after limits (m/s, rad/s).
  Odometry Reference(int body) const;
  // The disturbance applied over the last step (zero before the first).
  DisturbanceForce AppliedDisturbance(int body) const;

  // 3-D ground truth: the root link's frame, and any URDF link's frame, in
  // the world (for rendering and tests).
  Pose3 RootPose(int body) const;
  Pose3 LinkPose(int body, int link) const;

  int num_obstacles() const;
  ObstacleState Obstacle(int obstacle) const;

 private:
  friend struct internal::EngineAccess;  // the engine's own tests reach its Bullet world through it
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace formation
