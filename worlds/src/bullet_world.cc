#include "formation/worlds/bullet_world.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "formation/engine/bullet_engine.h"
#include "formation/robots/shipped.h"
#include "formation/robots/urdf.h"
#include "formation/worlds/engines.h"
#include "formation/worlds/robot_files.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

// The world's bodies over a BulletEngine: robots first (engine bodies), then
// obstacles (the engine's solid obstacles, moving at constant velocity).
class BulletWorldEngine final : public Engine {
 public:
  BulletWorldEngine(const BulletWorldSpec& spec, std::vector<std::string> robot_names)
      : engine_(spec), robot_names_(std::move(robot_names)) {
    for (int r = 0; r < engine_.num_bodies(); ++r)
      for (int k = 0; k < engine_.num_wheels(r); ++k) {
        const std::string prefix = robot_names_[r] + ".wheel" + std::to_string(k);
        const std::string wheel = robot_names_[r] + "'s wheel " + std::to_string(k);
        channels_.push_back({prefix + ".slip_ratio", "1",
                             wheel + ": (commanded rim speed - ground-truth wheel-centre speed) / the larger of the two"});
        channels_.push_back({prefix + ".lateral_slip", "m/s", wheel + ": ground-truth speed of the wheel centre across the wheel"});
      }
    for (int r = 0; r < engine_.num_bodies(); ++r)
      if (spec.robots[r].body.disturbance.has_forces()) {
        pushed_.push_back(r);
        const std::string on = " pushed on " + robot_names_[r] + "'s base over the last step, body frame";
        channels_.push_back({robot_names_[r] + ".disturbance.force_x", "N", "disturbance force along the heading" + on});
        channels_.push_back({robot_names_[r] + ".disturbance.force_y", "N", "disturbance force to the left" + on});
        channels_.push_back({robot_names_[r] + ".disturbance.torque", "N m", "disturbance torque about the vertical" + on});
      }
  }

  int num_bodies() const override { return engine_.num_bodies() + engine_.num_obstacles(); }
  double time() const override { return engine_.time(); }
  double time_step() const override { return engine_.time_step(); }
  void ApplyCommand(int body, const Command& command) override {
    if (body < engine_.num_bodies()) engine_.ApplyCommand(body, command);  // obstacles keep their velocity
  }
  void Step() override { engine_.Step(); }
  BodyState State(int body) const override {
    if (body < engine_.num_bodies()) return engine_.State(body);
    const ObstacleState o = engine_.Obstacle(body - engine_.num_bodies());
    return {o.pose, std::hypot(o.vx, o.vy), o.yaw_rate};
  }
  Odometry ReadOdometry(int body) const override {
    if (body < engine_.num_bodies()) return engine_.ReadOdometry(body);
    const BodyState s = State(body);
    return {s.v, s.w};
  }
  bool Saturated(int body) const override { return body < engine_.num_bodies() && engine_.Saturated(body); }
  std::vector<EngineChannel> Channels() const override { return channels_; }
  double Tilt(int body) const override {
    if (body >= engine_.num_bodies()) return 0.0;  // obstacles do not tip
    const Eigen::Vector3d up = engine_.RootPose(body).rotation * Eigen::Vector3d::UnitZ();
    return std::acos(std::clamp(up.z(), -1.0, 1.0));
  }
  void ReadChannels(std::vector<double>& values) const override {
    values.clear();
    values.reserve(channels_.size());
    for (int r = 0; r < engine_.num_bodies(); ++r)
      for (int k = 0; k < engine_.num_wheels(r); ++k) {  // no per-robot vector: this runs every tick
        const WheelSlip slip = engine_.Slip(r, k);
        values.push_back(slip.slip_ratio);
        values.push_back(slip.lateral_speed);
      }
    for (int r : pushed_) {
      const DisturbanceForce f = engine_.AppliedDisturbance(r);
      values.insert(values.end(), {f.force_x, f.force_y, f.torque});
    }
  }

 private:
  BulletEngine engine_;
  std::vector<std::string> robot_names_;
  std::vector<EngineChannel> channels_;
  std::vector<int> pushed_;  // robots with a disturbance force, logged after the slip channels
};


}  // namespace

std::unique_ptr<Engine> MakeBulletWorldEngine(const WorldSpec& world) {
  auto fail = [&](int line, const std::string& what) {
    throw WorldError(world.source + (line > 0 ? ":" + std::to_string(line) : "") + ": " + what);
  };
  BulletWorldSpec spec;
  spec.time_step = world.time_step;
  spec.seed = world.seed;
  spec.solver_iterations = world.solver_iterations;
  spec.contact_erp = world.contact_erp;
  spec.threads = world.threads;
  spec.ground = world.ground;
  spec.bumps = world.bumps;

  const UrdfOptions urdf = WorldUrdfOptions(world);
  std::map<std::string, std::shared_ptr<const RobotModel>> models;  // one load per URDF

  std::vector<std::string> names;
  bool seen_obstacle = false;
  for (const RobotSpec& r : world.robots) {
    if (r.obstacle) {
      seen_obstacle = true;
      ObstacleSpec o;
      o.name = r.body.name;
      o.pose = r.body.initial;
      o.shape = r.shape.cylinder ? ObstacleShape::kCylinder : ObstacleShape::kBox;
      o.radius = r.radius > 0.0 ? r.radius : 0.1;
      o.height = r.shape.height;
      o.size = r.shape.size;
      o.friction = r.shape.friction;
      if (r.trajectory) {
        const auto* constant = std::get_if<ConstantVelocitySpec>(&*r.trajectory);
        if (!constant || constant->w != 0.0)
          fail(r.line, "obstacle '" + r.body.name +
                           "': on engine: bullet an obstacle moves straight at constant speed "
                           "(trajectory: {type: constant, v: ..., w: 0})");
        o.velocity = {constant->v * std::cos(r.body.initial.theta), constant->v * std::sin(r.body.initial.theta)};
      }
      spec.obstacles.push_back(o);
      continue;
    }
    if (seen_obstacle) fail(r.line, "robots must be listed before obstacles");
    if (!r.physical || r.physical->urdf.empty())
      fail(r.line, "robot '" + r.body.name + "': engine: bullet needs a 'urdf' (e.g. turtlebot3_burger)");
    const PhysicalRobotSpec& p = *r.physical;
    const std::size_t index = names.size();  // robots come first: the index in world.robots
    BulletRobotSpec robot;
    if (const auto shipped = FindShippedRobot(p.urdf)) {
      robot = TurtleBot3RobotSpec(r.body.name, r.body.initial, *shipped);
    } else {
      const std::string path = WorldUrdfPath(world, index);
      auto& model = models[path];
      if (!model) model = LoadRobotModel(path, urdf);
      robot.model = model;
    }
    ReportRobotWarnings(*robot.model);
    robot.body = r.body;  // name, pose, speeds, limits and disturbance as the world says
    robot.drive = WorldDriveOverrides(world, index, robot.drive);
    // What the engine will need, checked here so that messages name the world's keys.
    CheckPhysicalDrive(*robot.model, FindDrive(*robot.model, robot.drive), robot.drive);
    robot.payload_mass = p.payload_mass;
    robot.payload_offset = p.payload_offset;
    robot.caster_friction = p.caster_friction;
    robot.chassis_friction = p.chassis_friction;
    spec.robots.push_back(std::move(robot));
    names.push_back(r.body.name);
  }
  try {
    return std::make_unique<BulletWorldEngine>(spec, std::move(names));
  } catch (const std::invalid_argument& e) {
    throw WorldError(world.source + ": " + e.what());
  }
}

void RegisterBulletEngine() { RegisterEngine("bullet", MakeBulletWorldEngine); }

}  // namespace formation
