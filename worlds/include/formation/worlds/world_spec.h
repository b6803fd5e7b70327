// A scenario as data: what a world file says, after validation. Built by
// LoadWorldFile (or directly, by tests and benchmarks) and assembled into a
// running Simulation by the builder.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "formation/controllers/controller.h"
#include "formation/controllers/desai_law.h"
#include "formation/controllers/first_order_law.h"
#include "formation/controllers/law_registry.h"
#include "formation/controllers/second_order_law.h"
#include "formation/controllers/switching.h"
#include "formation/engine/bullet_engine.h"
#include "formation/engine/engine.h"
#include "formation/engine/relative_sensor.h"
#include "formation/engine/trajectory.h"

namespace formation {

using TrajectorySpec =
    std::variant<ConstantVelocitySpec, CircleSpec, SinusoidSpec, PiecewiseSpec, WaypointsSpec>;

// Physics-engine figures of a robot (engine: bullet).
struct PhysicalRobotSpec {
  std::string urdf;  // a shipped robot's name (turtlebot3_burger, turtlebot3_waffle_pi) or a URDF path
  double payload_mass = 0.0;  // kg
  std::array<double, 3> payload_offset = {0.0, 0.0, 0.05};  // m, in the root link frame
  // `drive:`, overriding what the URDF gives; its key_prefix and
  // key_location name the world's keys ("robots[1].drive.", "world.yaml:12").
  DriveOverrides drive;
  double caster_friction = 0.01;
  double chassis_friction = 0.5;
};

// A solid obstacle's shape (engine: bullet); its motion must then be
// constant (or none).
struct ObstacleShapeSpec {
  bool cylinder = true;
  std::array<double, 3> size = {0.2, 0.2, 0.3};  // box: full extents, m
  double height = 0.3;                           // cylinder, m (radius: RobotSpec::radius)
  double friction = 0.5;
};

struct RobotSpec {
  BodySpec body;
  double d = 0.0;                       // sensor/reference point offset, m
  std::optional<SensorConfig> sensor;   // mounted at C
  std::optional<TrajectorySpec> trajectory;
  bool obstacle = false;  // declared under `obstacles:` (a moving body, not a robot)
  double radius = 0.0;    // m, an obstacle's size (for views and clearance)
  std::optional<PhysicalRobotSpec> physical;  // robots on a physics engine
  ObstacleShapeSpec shape;                    // obstacles on a physics engine
  int line = 0;           // where the world file declares it (0: not from a file)
};

// The law of a link: a registered law's name and the gains its reader took
// from the world file (law_registry.h).
class ControllerSpec {
 public:
  ControllerSpec() = default;
  ControllerSpec(std::string type, std::shared_ptr<const LawConfig> config)
      : type_(std::move(type)), config_(std::move(config)) {}
  const std::string& type() const { return type_; }  // "first_order", "second_order", "desai", ...
  std::string variant() const { return config_ ? config_->variant() : ""; }  // "lyapunov", "mapped", "oracle", ...
  std::vector<std::string> AdaptiveNames() const { return config_ ? config_->AdaptiveNames() : std::vector<std::string>{}; }
  // Throws std::invalid_argument naming the field on a bad gain or a link the law cannot keep.
  std::unique_ptr<Controller> Make(const LinkContext& link) const;
  // The law's own config, when it is of type T (tests, reproductions).
  template <class T>
  const T* As() const {
    return dynamic_cast<const T*>(config_.get());
  }

 private:
  std::string type_;
  std::shared_ptr<const LawConfig> config_;
};

// Leader-obstacle switching for one link (paper section 3.3).
struct AvoidSpec {
  std::vector<std::string> obstacles;  // bodies the follower's sensor watches
  SwitchingConfig switching;
  Eigen::Vector2d desired = Eigen::Vector2d::Zero();  // (l13 to the leader, l23 to the obstacle)
  ControllerSpec controller;                          // the l-l law used while avoiding
  LeaderObstacleTarget target() const { return {desired(0), desired(1)}; }
};

struct LinkSpec {
  std::string follower;
  // One leader (l-psi), two (l-l), or a graph link's neighbours (any number,
  // each seen by the follower's sensor, in this order).
  std::vector<std::string> leaders;
  FormationKind kind = FormationKind::kLPsi;
  Eigen::Vector2d desired = Eigen::Vector2d::Zero();  // (l, psi) or (l13, l23)
  std::vector<double> distances;  // graph links: desired distance C-to-C to each neighbour, m
  ControllerSpec controller;
  std::optional<AvoidSpec> avoid;
  int line = 0;
};

// `render:` in a world file: what `formation run --render` and `formation
// render` draw for this world unless their command-line flags say otherwise.
struct RenderSettings {
  std::optional<int> width, height;         // pixels
  std::optional<double> fps, speed;         // video frame rate; simulated s per video s
  std::optional<std::string> camera;        // follow | whole | chase
  std::optional<bool> video, plots;
  std::vector<double> snapshots;            // extra snapshot times, s
  std::optional<double> trail;              // trail length, s (0: whole paths)
};

// `metrics:` in a world file: how a run's summary judges settling and when a
// run counts as diverged (docs/world-files.md, "metrics").
struct MetricsSettings {
  // A component's settling band: the larger of settling_fraction x |its
  // initial error| and its tolerance.
  double settling_fraction = 0.02;
  // Absolute tolerance by quantity (l, psi, l13, l23), in the world's units.
  // A quantity not named here gets the follower's sensor's resolution:
  // 3 sigma of its noise plus |its bias| (psi: of bearing and heading
  // together), never below 0.1 % of the desired distance or 1 mrad.
  std::map<std::string, double> settling_tolerance;
  // Divergence bound by quantity: a |true error| above it stops the run as
  // diverged. Not named: no bound (a non-finite state or command still
  // stops the run).
  std::map<std::string, double> max_error;
  // A robot tilted further than this from upright (rad; physics engines)
  // stops the run as tipped over.
  double max_tilt = 1.0471975511965976;  // pi / 3
  int line = 0;  // where the world file's `metrics:` is (0: not given)
};

struct WorldSpec {
  std::string source = "<memory>";  // file the spec came from, for messages
  // The YAML text the spec was parsed from (empty for a spec built in
  // code): with seed and duration taken from the spec, it becomes the
  // run's DIR/world.yaml. Code that changes the spec in other ways must
  // change this text alike (or clear it).
  std::string document;
  std::string engine = "kinematic";
  // engine: bullet only.
  GroundSpec ground;
  std::vector<BumpSpec> bumps;
  int solver_iterations = 4;  // the Bullet engine's default (BulletWorldSpec)
  double contact_erp = 0.2;
  // Threads one Bullet step runs on (BulletWorldSpec::threads): how the run
  // is computed, not what it computes (any number gives the same run, bit
  // for bit), so it is set by the caller (formation run --threads), never
  // read from or written to a world file.
  int threads = 1;
  std::vector<std::string> package_path;  // roots or NAME=DIR, searched for package:// URIs
  std::vector<std::string> allowed_folders;  // further folders URDF resources may be read from
  std::vector<std::string> plugins;  // law plugins, as found (plugins.h); loaded when the world was read
  // Where the world's files (URDFs, meshes) may be read from, links resolved:
  // its own folder and the folders its user allowed (LoadOptions::allow_folders,
  // FORMATION_ALLOW_FOLDERS), besides robots/ and the environment's package
  // folders. Set by ParseWorld; empty (a spec built in code): anywhere.
  std::vector<std::string> read_roots;
  double time_step = 1e-3;    // s
  double duration = 10.0;     // s
  double control_rate = 0.0;  // Hz; 0: control at every engine step
  double log_rate = 100.0;    // Hz
  std::uint64_t seed = 1;
  std::vector<RobotSpec> robots;
  std::vector<LinkSpec> links;
  RenderSettings render;
  MetricsSettings metrics;
};

// What a valid world cannot do as it seems to, as "FILE:LINE: ..." lines
// (`formation check` prints them as warnings): a follower's sensor whose
// latency is not shorter than the run (it can never deliver a sample in
// time), or that loses every sample (dropout 1).
std::vector<std::string> WorldWarnings(const WorldSpec& world);

// A first-order controller spec (what a world file's `controller:` with
// type first_order gives); shared by tests and benchmarks.
ControllerSpec FirstOrderControllerSpec(FirstOrderVariant variant, const FirstOrderGains& gains);
ControllerSpec SecondOrderControllerSpec(SecondOrderVariant variant, const SecondOrderGains& gains);
ControllerSpec DesaiControllerSpec(const DesaiGains& gains);

}  // namespace formation
