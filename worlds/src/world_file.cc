#include "formation/core/format.h"
#include "formation/worlds/world_file.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <numbers>
#include <set>

#include "formation/robots/presets.h"
#include "formation/robots/shipped.h"
#include "formation/worlds/engines.h"
#include "formation/worlds/input.h"
#include "formation/worlds/plugins.h"
#include "internal/metrics_settings.h"
#include "internal/yaml_reader.h"

namespace formation {
namespace {

using internal::YamlReader;

// The valid range of every numeric key; docs/world-files.md lists each beside its key.
constexpr double kTwoPi = 2.0 * std::numbers::pi;
const Range kTimeStep{1e-6, 0.1};             // s
const Range kDuration{1e-6, 1e6};             // s
const Range kRate{1e-3, 1e6, true};           // Hz; 0: every engine step
const Range kLogRate{1e-3, 1e6};              // Hz
const Range kPosition{-1e6, 1e6};             // m
const Range kAngle{-1e3, 1e3};                // rad
const Range kSpeed{-1e4, 1e4};                // m/s, and rad/s for turning speeds
const Range kAcceleration{-1e6, 1e6};         // m/s^2, rad/s^2
const Range kSpeedLimit{1e-6, 1e4};           // m/s, rad/s
const Range kAccelerationLimit{1e-6, 1e6};    // m/s^2, rad/s^2
const Range kDistance{1e-6, 1e6};             // m, > 0
const Range kLength{0.0, 1e6};                // m, >= 0
const Range kOffset{kMinOffset, 100.0, true};  // m (d): 0, or at least kMinOffset
const Range kTime{0.0, 1e6};                  // s
const Range kTimeConstant{0.0, 1e3};          // s
const Range kRangeMax{1e-6, 1e7};             // m
const Range kNoiseAngle{0.0, kTwoPi};         // rad
const Range kBiasAngle{-kTwoPi, kTwoPi};      // rad
const Range kFov{1e-6, kTwoPi};               // rad
const Range kFraction{0.0, 1.0};
const Range kGain{1e-6, 1e6};                 // > 0
const Range kSignedGain{-1e6, 1e6};
const Range kNonNegativeGain{0.0, 1e6};
const Range kMinRange{1e-9, 1e6};             // m
const Range kFriction{0.0, 100.0};
const Range kFrictionLength{0.0, 1.0};        // m (rolling, spinning)
const Range kStiffness{0.0, 1e12};            // N/m, N s/m
const Range kSize{1e-6, 1e4};                 // m
const Range kMass{0.0, 1e4};                  // kg
const Range kPayloadOffset{-10.0, 10.0};      // m
const Range kWheelSize{1e-4, 100.0};          // m
const Range kEffort{1e-6, 1e6};               // N m
const Range kWheelSpeed{1e-6, 1e5};           // rad/s
const Range kIcrExpansion{1.0, 100.0};        // skid steer chi
const Range kForce{-1e6, 1e6};                // N, N m
const Range kFrequency{0.0, 1e6};             // Hz
const Range kRadius{-1e7, 1e7};               // m (a circle's: the sign turns)
const Range kWavelength{1e-3, 1e7};           // m
const Range kVideoFps{1.0, 240.0};            // Hz
const Range kVideoSpeed{1e-3, 1e3};
const IntRange kSolverIterations{1, 1000};
const IntRange kPixels{16, 8192};

// Lengths of lists, checked before they are read.
constexpr std::size_t kMaxBodies = 1000;       // robots, and obstacles
constexpr std::size_t kMaxListItems = 100000;  // waypoints, segments
constexpr std::size_t kMaxPatches = 10000;     // ground patches, bumps
constexpr std::size_t kMaxNames = 100;         // package_path, allowed_folders, avoid.obstacles, wheel and caster names
constexpr std::size_t kMaxSnapshots = 1000;

// What a robot's keys are checked against: the run's step and duration.
struct RunContext {
  double time_step = 1e-3;
  double duration = 10.0;
  // A rate a step can sample: at most one sample per engine step.
  void CheckRate(YamlReader& r, const char* key, double rate) const {
    if (rate > 0.0 && rate * time_step > 1.0 + 1e-9)
      r.Fail(key, FormatNumber(rate) + " Hz is faster than the engine steps (1 / time_step = " +
                      FormatNumber(1.0 / time_step) + " Hz)");
  }
};

DriveLimits ReadLimits(YamlReader& robot) {
  DriveLimits limits;
  if (!robot.Has("limits")) return limits;
  YamlReader r = robot.Map("limits");
  if (r.Has("preset")) {
    const std::string name = r.String("preset");
    auto preset = FindDrivePreset(name);
    if (!preset) r.Fail("preset", "unknown robot preset '" + name + "' (known: " + KnownDrivePresets() + ")");
    limits.v_max = preset->v_max;
    limits.w_max = preset->w_max;
  }
  limits.v_max = r.Number("v_max", limits.v_max, kSpeedLimit);
  limits.w_max = r.Number("w_max", limits.w_max, kSpeedLimit);
  limits.a_max = r.Number("a_max", limits.a_max, kAccelerationLimit);
  limits.alpha_max = r.Number("alpha_max", limits.alpha_max, kAccelerationLimit);
  r.Finish();
  return limits;
}

// A surface's keys; the ones it leaves out come from `s` (a patch's or a
// bump's from the ground's), except that a surface giving `friction` but not
// `lateral_friction` is isotropic.
SurfaceSpec ReadSurface(YamlReader& r, SurfaceSpec s = {}) {
  if (r.Has("friction")) s.lateral_friction.reset();
  s.friction = r.Number("friction", s.friction, kFriction);
  if (r.Has("lateral_friction")) s.lateral_friction = r.Number("lateral_friction", kFriction);
  s.rolling_friction = r.Number("rolling_friction", s.rolling_friction, kFrictionLength);
  s.spinning_friction = r.Number("spinning_friction", s.spinning_friction, kFrictionLength);
  s.restitution = r.Number("restitution", s.restitution, kFraction);
  s.contact_stiffness = r.Number("contact_stiffness", s.contact_stiffness, kStiffness);
  s.contact_damping = r.Number("contact_damping", s.contact_damping, kStiffness);
  return s;
}

PhysicalRobotSpec ReadPhysical(YamlReader& r) {
  PhysicalRobotSpec p;
  p.urdf = r.String("urdf");
  if (auto payload = r.OptionalMap("payload")) {
    p.payload_mass = payload->Number("mass", 0.0, kMass);
    if (payload->Has("offset")) {
      const std::vector<double> o = payload->Numbers("offset", {kPayloadOffset, kPayloadOffset, kPayloadOffset});
      p.payload_offset = {o[0], o[1], o[2]};
    }
    payload->Finish();
  }
  DriveOverrides& d = p.drive;
  d.key_prefix = r.path() + ".drive.";
  d.key_location = r.file() + ":" + std::to_string(r.line());
  if (auto drive = r.OptionalMap("drive")) {
    d.key_location = r.file() + ":" + std::to_string(drive->line());
    auto optional = [&](const char* key, const Range& range, std::optional<double>& out) {
      if (drive->Has(key)) out = drive->Number(key, range);
    };
    optional("wheel_radius", kWheelSize, d.wheel_radius);
    optional("track", kWheelSize, d.track);
    optional("wheel_effort", kEffort, d.wheel_effort);
    optional("wheel_speed_limit", kWheelSpeed, d.wheel_speed_limit);
    if (drive->Has("icr_expansion") && drive->Has("effective_track"))
      drive->Fail("effective_track", "give icr_expansion or effective_track, not both");
    optional("icr_expansion", kIcrExpansion, d.icr_expansion);
    optional("effective_track", kWheelSize, d.effective_track);
    for (auto [key, out] : {std::pair{"left_wheels", &d.left_wheels}, std::pair{"right_wheels", &d.right_wheels}}) {
      if (!drive->Has(key)) continue;
      *out = drive->StringList(key, kMaxNames);
      if (out->empty()) drive->Fail(key, "expected at least one joint name");
    }
    if (d.left_wheels.empty() != d.right_wheels.empty())
      drive->Fail(d.left_wheels.empty() ? "left_wheels" : "right_wheels",
                  "name the wheel joints of both sides (left_wheels and right_wheels), or neither");
    if (drive->Has("casters")) d.casters = drive->StringList("casters", kMaxNames);
    drive->Finish();
  }
  p.caster_friction = r.Number("caster_friction", p.caster_friction, kFriction);
  p.chassis_friction = r.Number("chassis_friction", p.chassis_friction, kFriction);
  return p;
}

// Keys only a physics engine uses: an error on the kinematic engine rather
// than silently ignored.
void RequirePhysicsEngine(YamlReader& r, bool physics, std::initializer_list<const char*> keys) {
  if (physics) return;
  for (const char* key : keys)
    if (r.Has(key)) r.Fail(key, "only with engine: bullet (the kinematic engine has no contact physics)");
}

// A sensor's noise (sigma >= 0) or bias (signed) per channel; a range noise
// or bias must stay below the sensor's range.
SensorChannels ReadChannels(YamlReader& sensor, const std::string& key, bool signed_values, double range_max) {
  SensorChannels c;
  if (auto r = sensor.OptionalMap(key)) {
    const double max_range = std::isfinite(range_max) ? range_max : 1e6;
    c.range = r->Number("range", 0.0, signed_values ? Range{-max_range, max_range} : Range{0.0, max_range});
    c.bearing = r->Number("bearing", 0.0, signed_values ? kBiasAngle : kNoiseAngle);
    c.heading = r->Number("heading", 0.0, signed_values ? kBiasAngle : kNoiseAngle);
    r->Finish();
  }
  return c;
}

SensorConfig ReadSensor(YamlReader& robot, const RunContext& run) {
  YamlReader r = robot.Map("sensor");
  SensorConfig c;
  c.rate_hz = r.Number("rate", c.rate_hz, kRate);
  run.CheckRate(r, "rate", c.rate_hz);
  c.latency = r.Number("latency", c.latency, kTimeConstant);
  if (c.latency >= run.duration)
    r.Fail("latency", FormatNumber(c.latency) + " s is not below the run's duration (" + FormatNumber(run.duration) +
                          " s): no sample would ever be delivered");
  c.range_max = r.Number("range_max", c.range_max, kRangeMax);
  c.noise_sigma = ReadChannels(r, "noise", false, c.range_max);
  c.bias = ReadChannels(r, "bias", true, c.range_max);
  c.fov = r.Number("fov", c.fov, kFov);
  c.dropout_probability = r.Number("dropout", c.dropout_probability, kFraction);
  c.rate_filter_tau = r.Number("rate_filter_tau", c.rate_filter_tau, kTimeConstant);
  try {
    ValidateSensorConfig(c);
  } catch (const std::invalid_argument& e) {
    r.Fail("", e.what());
  }
  r.Finish();
  return c;
}

TrajectorySpec ReadTrajectory(YamlReader& robot) {
  YamlReader r = robot.Map("trajectory");
  const std::string type = r.String("type");
  TrajectorySpec spec;
  if (type == "constant") {
    const double v = r.Number("v", kSpeed);
    spec = ConstantVelocitySpec{v, r.Number("w", 0.0, kSpeed)};
  } else if (type == "circle") {
    const double v = r.Number("v", kSpeed);
    spec = CircleSpec{v, r.Number("radius", kRadius)};
  } else if (type == "sinusoid") {
    const double speed = r.Number("speed", kSpeed);
    const double amplitude = r.Number("amplitude", kPosition);
    spec = SinusoidSpec{speed, amplitude, r.Number("wavelength", kWavelength)};
  } else if (type == "piecewise") {
    PiecewiseSpec p;
    p.v0 = r.Number("v0", 0.0, kSpeed);
    p.w0 = r.Number("w0", 0.0, kSpeed);
    for (YamlReader& seg : r.List("segments", kMaxListItems)) {
      const double duration = seg.Number("duration", kDuration);
      const double a = seg.Number("a", 0.0, kAcceleration);
      p.segments.push_back({duration, a, seg.Number("alpha", 0.0, kAcceleration)});
      seg.Finish();
    }
    spec = p;
  } else if (type == "waypoints") {
    WaypointsSpec w;
    w.speed = r.Number("speed", kSpeedLimit);
    w.heading_gain = r.Number("heading_gain", w.heading_gain, kGain);
    w.tolerance = r.Number("tolerance", w.tolerance, kDistance);
    w.loop = r.Bool("loop", false);
    for (YamlReader& point : r.List("points", kMaxListItems)) {
      const double x = point.Number("x", kPosition);
      w.points.push_back({x, point.Number("y", kPosition), 0.0});
      point.Finish();
    }
    spec = w;
  } else {
    r.Fail("type", "unknown trajectory '" + type + "' (known: constant, circle, sinusoid, piecewise, waypoints)");
  }
  try {
    std::visit([](const auto& s) { (void)MakeTrajectory(s); }, spec);
  } catch (const std::invalid_argument& e) {
    r.Fail("", e.what());
  }
  r.Finish();
  return spec;
}

// `place: {relative_to, l, psi, theta}`: the pose whose point C sits at
// P_ref + l (cos(th_ref + psi), sin(th_ref + psi)), heading theta (absolute;
// default the reference's heading). Written in formation coordinates, so a
// world can start a follower at a stated formation error.
Pose2 ReadPlacement(YamlReader& robot, const std::vector<RobotSpec>& earlier, double d) {
  YamlReader r = robot.Map("place");
  const std::string ref_name = r.String("relative_to");
  const RobotSpec* ref = nullptr;
  for (const RobotSpec& e : earlier)
    if (e.body.name == ref_name) ref = &e;
  if (!ref) r.Fail("relative_to", "unknown robot '" + ref_name + "' (it must be declared earlier)");
  const Pose2& p = ref->body.initial;
  const double l = r.Number("l", kLength), psi = r.Number("psi", kAngle);
  const double theta = r.Number("theta", p.theta, kAngle);
  r.Finish();
  const double cx = p.x + l * std::cos(p.theta + psi), cy = p.y + l * std::sin(p.theta + psi);
  return {cx - d * std::cos(theta), cy - d * std::sin(theta), theta};
}

RobotSpec ReadRobot(YamlReader& r, const std::vector<RobotSpec>& earlier, bool physics, const RunContext& run) {
  RobotSpec robot;
  RequirePhysicsEngine(r, physics, {"urdf", "payload", "drive", "caster_friction", "chassis_friction"});
  if (physics) robot.physical = ReadPhysical(r);
  robot.line = r.line();
  robot.body.name = r.String("name");
  robot.body.limits = ReadLimits(r);
  robot.d = r.Number("d", 0.0, kOffset);
  const bool has_pose = r.Has("pose"), has_place = r.Has("place");
  if (has_pose == has_place) r.Fail("pose", "give exactly one of 'pose' ([x, y, theta]) or 'place'");
  if (has_pose) {
    const std::vector<double> pose = r.Numbers("pose", {kPosition, kPosition, kAngle});  // [x, y, theta]
    robot.body.initial = {pose[0], pose[1], pose[2]};
  } else {
    robot.body.initial = ReadPlacement(r, earlier, robot.d);
  }
  if (auto dist = r.OptionalMap("disturbance")) {
    // Speed and acceleration terms on the kinematic engine, forces on a physics engine.
    Disturbance& d = robot.body.disturbance;
    if (physics) {
      for (const char* key : {"v", "w", "v_amplitude", "w_amplitude"})
        if (dist->Has(key))
          dist->Fail(key, "a speed term is not available on engine: bullet (velocity-servoed wheels have no force "
                          "equivalent of it); push the robot with force_x, force_y, torque (N, N m) and their "
                          "_amplitude instead");
      for (const char* key : {"a", "alpha", "a_amplitude", "alpha_amplitude"})
        if (dist->Has(key))
          dist->Fail(key, "an acceleration term is not available on engine: bullet (its robots have masses); push "
                          "the robot with force_x, force_y, torque (N, N m) and their _amplitude instead");
      d.force_x = dist->Number("force_x", 0.0, kForce);
      d.force_y = dist->Number("force_y", 0.0, kForce);
      d.torque = dist->Number("torque", 0.0, kForce);
      d.force_x_amplitude = dist->Number("force_x_amplitude", 0.0, kForce);
      d.force_y_amplitude = dist->Number("force_y_amplitude", 0.0, kForce);
      d.torque_amplitude = dist->Number("torque_amplitude", 0.0, kForce);
    } else {
      for (const char* key : {"force_x", "force_y", "torque", "force_x_amplitude", "force_y_amplitude",
                              "torque_amplitude"})
        if (dist->Has(key))
          dist->Fail(key, "a force is only available with engine: bullet (the kinematic engine has no masses); "
                          "on the kinematic engine use v, w, v_amplitude, w_amplitude (m/s, rad/s) or a, alpha, "
                          "a_amplitude, alpha_amplitude (m/s^2, rad/s^2)");
      d.v = dist->Number("v", 0.0, kSpeed);
      d.w = dist->Number("w", 0.0, kSpeed);
      d.v_amplitude = dist->Number("v_amplitude", 0.0, kSpeed);
      d.w_amplitude = dist->Number("w_amplitude", 0.0, kSpeed);
      d.a = dist->Number("a", 0.0, kAcceleration);
      d.alpha = dist->Number("alpha", 0.0, kAcceleration);
      d.a_amplitude = dist->Number("a_amplitude", 0.0, kAcceleration);
      d.alpha_amplitude = dist->Number("alpha_amplitude", 0.0, kAcceleration);
    }
    d.frequency = dist->Number("frequency", 0.0, kFrequency);
    if (d.frequency * run.time_step > 0.5)
      dist->Fail("frequency", FormatNumber(d.frequency) + " Hz is above what the engine steps can sample (0.5 / "
                              "time_step = " + FormatNumber(0.5 / run.time_step) + " Hz)");
    dist->Finish();
  }
  if (r.Has("sensor")) robot.sensor = ReadSensor(r, run);
  if (r.Has("trajectory")) robot.trajectory = ReadTrajectory(r);
  const Eigen::Vector2d velocity = r.Pair("velocity", Eigen::Vector2d::Zero(), kSpeed);
  robot.body.v0 = velocity(0);
  robot.body.w0 = velocity(1);
  return robot;
}

// A law's `controller:` keys, read through the strict reader.
class LawKeysReader final : public LawKeys {
 public:
  explicit LawKeysReader(YamlReader& r) : r_(r) {}
  bool Has(const std::string& key) const override { return r_.Has(key); }
  double Number(const std::string& key, double fallback, const KeyRange& range) override {
    return r_.Number(key, fallback, ToRange(range));
  }
  Eigen::Vector2d Pair(const std::string& key, const Eigen::Vector2d& fallback, const KeyRange& range) override {
    return r_.Pair(key, fallback, ToRange(range));
  }
  std::vector<double> Numbers(const std::string& key, std::size_t count, const KeyRange& range) override {
    if (count > kMaxListItems) r_.Fail(key, "a law asked for more than " + std::to_string(kMaxListItems) + " numbers");
    const std::vector<Range> ranges(count, ToRange(range));
    return r_.Numbers(key, std::span<const Range>(ranges));
  }
  std::string String(const std::string& key, const std::string& fallback) override { return r_.String(key, fallback); }
  bool Bool(const std::string& key, bool fallback) override { return r_.Bool(key, fallback); }
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const override { r_.Fail(key, what); }

 private:
  static Range ToRange(const KeyRange& k) { return {k.lo, k.hi, k.zero}; }
  YamlReader& r_;
};

// A placeholder link of the kind, to build a law once while reading it so
// that bad gains fail with the line of their `controller:` map.
LinkContext PlaceholderLink(FormationKind kind, int targets) {
  LinkContext link;
  link.kind = kind;
  link.d = 1.0;
  if (kind == FormationKind::kGraph) {
    link.desired = FormationVector::Ones(targets);
    link.neighbour_d.assign(static_cast<std::size_t>(targets), 0.0);
  } else {
    link.desired = Eigen::Vector2d{1.0, 1.0};
  }
  return link;
}

namespace fs = std::filesystem;

// `path` absolute, its symbolic links resolved as far as it exists.
std::string RealPath(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::absolute(path.empty() ? "." : path, ec);
  const fs::path real = fs::weakly_canonical(p, ec);
  return (ec ? p : real).lexically_normal().string();
}

// Whether the real path `path` is `folder` or lies below it (both real).
bool InsideFolder(const std::string& path, const std::string& folder) {
  const fs::path p(path), f(folder);
  auto fi = f.begin(), pi = p.begin();
  for (; fi != f.end() && pi != p.end() && *fi == *pi; ++fi, ++pi) {
  }
  return fi == f.end() || (std::next(fi) == f.end() && fi->empty());
}

// The world's folder, then the user's: LoadOptions::allow_folders and
// FORMATION_ALLOW_FOLDERS (WorldSpec::read_roots).
std::vector<std::string> ReadRoots(const std::string& source_name, const LoadOptions& options) {
  std::vector<std::string> roots;
  auto add = [&roots](const std::string& folder) {
    if (folder.empty()) return;
    const std::string real = RealPath(folder);
    if (std::find(roots.begin(), roots.end(), real) == roots.end()) roots.push_back(real);
  };
  add(RealPath(fs::path(source_name).parent_path().string()));
  for (const std::string& folder : options.allow_folders) add(folder);
  if (const char* env = std::getenv(kAllowFoldersVariable)) {
    const std::string dirs = env;
    for (std::size_t start = 0; start <= dirs.size();) {
      const std::size_t end = std::min(dirs.find(':', start), dirs.size());
      add(dirs.substr(start, end - start));
      start = end + 1;
    }
  }
  return roots;
}

// A folder `allowed_folders` or `package_path` names must lie inside the
// world's folder, a folder the user allowed, or robots/: a world file cannot
// widen what it may read.
void CheckFolderKey(YamlReader& r, const char* key, const std::string& entry, const std::string& folder,
                    const WorldSpec& w) {
  const fs::path given(folder);
  const std::string real =
      RealPath(given.is_absolute() ? folder : (fs::path(w.read_roots.front()) / given).string());
  for (const std::string& root : w.read_roots)
    if (InsideFolder(real, root)) return;
  try {
    if (InsideFolder(real, RealPath(ShippedRobotsDir()))) return;
  } catch (const std::exception&) {
    // no shipped data installed
  }
  r.Fail(key, "'" + entry + "' names " + real + ", outside the world file's folder " + w.read_roots.front() +
                  ": a world file may only name folders inside its own; to read from there, pass --allow-folder " +
                  real + " (or add it to " + kAllowFoldersVariable + ")");
}

// How a pass over the file treats `plugins:` (ParseWorld).
enum class PluginStage {
  kSkip,     // LoadOptions::load_plugins off: found or not, nothing is loaded; unknown laws kept by name
  kResolve,  // each found and allowed, nothing loaded; unknown laws kept by name if there are plugins
  kLoad,     // each found, allowed and loaded; every law read
};

// Whether laws not registered are kept by name (LoadOptions::load_plugins off).
struct LawContextOptions {
  bool opaque_unknown = false;
};

ControllerSpec ReadController(YamlReader& parent, FormationKind kind, int targets, const LawContextOptions& laws) {
  YamlReader r = parent.Map("controller");
  const std::string type = r.String("type");
  const LawInfo* law = FindLaw(type);
  if (!law && laws.opaque_unknown) return ControllerSpec(type, nullptr);
  if (!law)
    r.Fail("type", "unknown controller '" + type + "' (known: " + KnownLaws() +
                       "; a law from a plugin needs the plugin under 'plugins:')");
  LawKeysReader keys(r);
  std::shared_ptr<const LawConfig> config;
  try {
    config = law->read(keys);
  } catch (const WorldError&) {
    throw;
  } catch (const std::exception& e) {
    r.Fail("", "law '" + type + "': " + e.what());
  }
  if (!config) r.Fail("type", "law '" + type + "' read no configuration");
  ControllerSpec spec(type, std::move(config));
  try {
    (void)spec.Make(PlaceholderLink(kind, targets));
  } catch (const WorldError&) {
    throw;
  } catch (const std::exception& e) {
    r.Fail("", e.what());
  }
  r.Finish();
  return spec;
}

AvoidSpec ReadAvoid(YamlReader& link, const ControllerSpec& link_controller, const LawContextOptions& laws) {
  YamlReader r = link.Map("avoid");
  AvoidSpec avoid;
  avoid.obstacles = r.StringList("obstacles", kMaxNames);
  avoid.switching.trigger_range = r.Number("trigger_range", kDistance);
  avoid.switching.release_range = r.Number("release_range", kDistance);
  avoid.switching.min_dwell = r.Number("min_dwell", avoid.switching.min_dwell, kTimeConstant);
  YamlReader desired = r.Map("desired");
  const double l13 = desired.Number("l13", kDistance);
  avoid.desired = {l13, desired.Number("l23", kDistance)};
  desired.Finish();
  // Default: 0.1 % of l13 + l23, the formation's scale whatever the world's unit. Small: while the
  // distance is past l13 + l23 the l-l law chases a target that does not exist, into the singularity.
  const double margin = r.Number("feasibility_margin", 1e-3 * (avoid.desired(0) + avoid.desired(1)), kLength);
  if (!(margin < avoid.desired.minCoeff()))
    r.Fail("feasibility_margin", "expected a value < min(l13, l23) = " + FormatNumber(avoid.desired.minCoeff()) +
                                     " (no distance would be feasible by the margin), got " + FormatNumber(margin));
  avoid.switching.feasibility_margin = margin;
  try {
    ValidateSwitchingConfig(avoid.switching, avoid.target());
  } catch (const std::invalid_argument& e) {
    r.Fail("", e.what());
  }
  avoid.controller = r.Has("controller") ? ReadController(r, FormationKind::kLL, 2, laws) : link_controller;
  r.Finish();
  return avoid;
}

LinkSpec ReadLink(YamlReader& r, const LawContextOptions& laws) {
  LinkSpec link;
  link.line = r.line();
  link.follower = r.String("follower");
  const int given = int(r.Has("leader")) + int(r.Has("leaders")) + int(r.Has("neighbours"));
  if (given != 1)
    r.Fail("leader", "give exactly one of 'leader' (l-psi), 'leaders' (l-l, two names) or 'neighbours' (a graph link)");
  if (r.Has("leader")) {
    link.leaders = {r.String("leader")};
    link.kind = FormationKind::kLPsi;
  } else if (r.Has("leaders")) {
    link.leaders = r.StringList("leaders", 2);
    if (link.leaders.size() != 2) r.Fail("leaders", "expected exactly two leader names for l-l");
    link.kind = FormationKind::kLL;
  } else {
    link.leaders = r.StringList("neighbours", RelativeMeasurement::kMaxTargets);
    if (link.leaders.empty()) r.Fail("neighbours", "expected at least one neighbour");
    link.kind = FormationKind::kGraph;
  }
  YamlReader desired = r.Map("desired");
  if (link.kind == FormationKind::kLPsi) {
    const double l = desired.Number("l", kDistance);
    link.desired = {l, desired.Number("psi", kAngle)};
  } else if (link.kind == FormationKind::kLL) {
    const double l13 = desired.Number("l13", kDistance);
    link.desired = {l13, desired.Number("l23", kDistance)};
  } else {
    // One distance per neighbour, or one for all of them.
    link.distances = desired.NumberList("distances", kDistance, RelativeMeasurement::kMaxTargets);
    if (link.distances.size() == 1) link.distances.resize(link.leaders.size(), link.distances[0]);
    if (link.distances.size() != link.leaders.size())
      desired.Fail("distances", "expected one distance per neighbour (" + std::to_string(link.leaders.size()) +
                                    "), or one for all, got " + std::to_string(link.distances.size()));
  }
  desired.Finish();
  link.controller = ReadController(r, link.kind, static_cast<int>(link.leaders.size()), laws);
  if (r.Has("avoid")) link.avoid = ReadAvoid(r, link.controller, laws);
  r.Finish();
  return link;
}

}  // namespace

std::int64_t RunSteps(const WorldSpec& world) {
  if (!(world.time_step > 0.0) || !(world.duration > 0.0)) return 0;
  const double steps = world.duration / world.time_step;
  if (!(steps < 9e18)) return std::numeric_limits<std::int64_t>::max();
  return std::llround(steps);
}

std::string WorkText(const WorldSpec& world) {
  const std::int64_t steps = RunSteps(world);
  const std::size_t bodies = world.robots.size();
  return std::to_string(steps) + " engine steps (" + PlainNumberText(world.duration) + " s at " +
         PlainNumberText(world.time_step) + " s) x " + std::to_string(bodies) + " bodies = " +
         std::to_string(steps * static_cast<std::int64_t>(bodies)) + " body-steps";
}

void CheckRunLength(const WorldSpec& world, const LoadOptions& options, const std::string& where) {
  if (RunSteps(world) > kLargeRunSteps && !options.allow_large)
    throw WorldError(where + "a large run: " + WorkText(world) + ", more than " + std::to_string(kLargeRunSteps) +
                     " steps; shorten duration, lengthen time_step, or pass --allow-large to run it anyway");
}

void SetDuration(WorldSpec& world, double duration, const LoadOptions& options) {
  if (!std::isfinite(duration) || !kDuration.Contains(duration))
    throw WorldError("--duration: expected a value in " + kDuration.Text() + " s, got " + FormatNumber(duration));
  for (const RobotSpec& robot : world.robots)
    if (robot.sensor && robot.sensor->latency >= duration)
      throw WorldError("--duration " + FormatNumber(duration) + ": not above the sensor latency of robot '" +
                       robot.body.name + "' (" + FormatNumber(robot.sensor->latency) + " s)");
  WorldSpec shorter = world;
  shorter.duration = duration;
  CheckRunLength(shorter, options, "--duration: ");
  world.duration = duration;
}

namespace {

WorldSpec ParseWorldPass(const std::string& yaml_text, const std::string& source_name, const LoadOptions& options,
                         PluginStage stage) {
  CheckYamlText(yaml_text, source_name);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw WorldError(source_name + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  if (!root || root.IsNull()) throw WorldError(source_name + ": the file is empty");
  YamlReader r(root, source_name, "");
  WorldSpec w;
  w.source = source_name;
  w.document = yaml_text;
  w.read_roots = ReadRoots(source_name, options);
  w.engine = r.String("engine", w.engine);
  if (!IsKnownEngine(w.engine)) r.Fail("engine", "unknown engine '" + w.engine + "' (known: " + KnownEngines() + ")");
  const bool physics = w.engine == "bullet";
  RequirePhysicsEngine(r, physics, {"ground", "bumps", "physics", "package_path", "allowed_folders"});
  if (physics) {
    if (auto ground = r.OptionalMap("ground")) {
      w.ground.surface = ReadSurface(*ground);
      if (ground->Has("patches")) {
        for (YamlReader& patch : ground->List("patches", kMaxPatches)) {
          FrictionPatch p;
          p.name = patch.String("name", "patch" + std::to_string(w.ground.patches.size()));
          p.x_min = patch.Number("x_min", kPosition);
          p.y_min = patch.Number("y_min", kPosition);
          p.x_max = patch.Number("x_max", kPosition);
          p.y_max = patch.Number("y_max", kPosition);
          p.surface = ReadSurface(patch, w.ground.surface);
          patch.Finish();
          w.ground.patches.push_back(p);
        }
      }
      ground->Finish();
    }
    if (r.Has("bumps")) {
      for (YamlReader& bump : r.List("bumps", kMaxPatches)) {
        BumpSpec b;
        b.name = bump.String("name", "bump" + std::to_string(w.bumps.size()));
        const std::vector<double> pose = bump.Numbers("pose", {kPosition, kPosition, kAngle});
        b.pose = {pose[0], pose[1], pose[2]};
        b.length = bump.Number("length", b.length, kSize);
        b.width = bump.Number("width", b.width, kSize);
        b.height = bump.Number("height", b.height, kSize);
        b.ramp_length = bump.Number("ramp_length", b.ramp_length, Range{0.0, kSize.hi});
        b.surface = ReadSurface(bump, w.ground.surface);
        bump.Finish();
        w.bumps.push_back(b);
      }
    }
    if (auto p = r.OptionalMap("physics")) {
      w.solver_iterations = static_cast<int>(p->Integer("solver_iterations", w.solver_iterations, kSolverIterations));
      w.contact_erp = p->Number("contact_erp", w.contact_erp, kFraction);
      p->Finish();
    }
    if (r.Has("package_path")) w.package_path = r.StringList("package_path", kMaxNames);
    if (r.Has("allowed_folders")) w.allowed_folders = r.StringList("allowed_folders", kMaxNames);
    if (options.confine_keys) {
      for (const std::string& entry : w.package_path) {
        const auto eq = entry.find('=');
        CheckFolderKey(r, "package_path", entry, eq == std::string::npos ? entry : entry.substr(eq + 1), w);
      }
      for (const std::string& entry : w.allowed_folders) CheckFolderKey(r, "allowed_folders", entry, entry, w);
    }
  }
  w.time_step = r.Number("time_step", w.time_step, kTimeStep);
  w.duration = r.Number("duration", kDuration);
  if (w.duration < w.time_step)
    r.Fail("duration", FormatNumber(w.duration) + " s is shorter than one time_step (" + FormatNumber(w.time_step) +
                           " s)");
  const RunContext run{w.time_step, w.duration};
  w.control_rate = r.Number("control_rate", w.control_rate, kRate);
  run.CheckRate(r, "control_rate", w.control_rate);
  w.log_rate = r.Number("log_rate", w.log_rate, kLogRate);
  if (r.Has("log_rate")) run.CheckRate(r, "log_rate", w.log_rate);
  w.seed = r.Unsigned("seed", w.seed);
  if (auto view = r.OptionalMap("render")) {
    RenderSettings& v = w.render;
    if (view->Has("width")) v.width = static_cast<int>(view->Integer("width", 0, kPixels));
    if (view->Has("height")) v.height = static_cast<int>(view->Integer("height", 0, kPixels));
    if (view->Has("fps")) v.fps = view->Number("fps", kVideoFps);
    if (view->Has("speed")) v.speed = view->Number("speed", kVideoSpeed);
    if (view->Has("camera")) {
      v.camera = view->String("camera");
      if (*v.camera != "follow" && *v.camera != "whole" && *v.camera != "chase")
        view->Fail("camera", "unknown camera '" + *v.camera + "' (known: follow, whole, chase)");
    }
    if (view->Has("video")) v.video = view->Bool("video", true);
    if (view->Has("plots")) v.plots = view->Bool("plots", true);
    if (view->Has("snapshots")) v.snapshots = view->NumberList("snapshots", kTime, kMaxSnapshots);
    if (view->Has("trail")) v.trail = view->Number("trail", kTime);
    view->Finish();
  }

  std::vector<YamlReader> robot_readers = r.List("robots", kMaxBodies);
  for (YamlReader& robot : robot_readers) {
    RobotSpec spec = ReadRobot(robot, w.robots, physics, run);
    robot.Finish();
    w.robots.push_back(std::move(spec));
  }
  if (r.Has("obstacles")) {
    for (YamlReader& o : r.List("obstacles", kMaxBodies)) {
      RobotSpec spec;
      spec.line = o.line();
      spec.obstacle = true;
      spec.body.name = o.String("name");
      const std::vector<double> pose = o.Numbers("pose", {kPosition, kPosition, kAngle});
      spec.body.initial = {pose[0], pose[1], pose[2]};
      spec.radius = o.Number("radius", 0.0, kLength);
      RequirePhysicsEngine(o, physics, {"shape"});
      if (auto shape = o.OptionalMap("shape")) {
        const std::string type = shape->String("type", "cylinder");
        if (type != "cylinder" && type != "box") shape->Fail("type", "unknown shape '" + type + "' (known: cylinder, box)");
        spec.shape.cylinder = type == "cylinder";
        if (shape->Has("size")) {
          const std::vector<double> size = shape->Numbers("size", {kSize, kSize, kSize});
          spec.shape.size = {size[0], size[1], size[2]};
        }
        spec.shape.height = shape->Number("height", spec.shape.height, kSize);
        spec.shape.friction = shape->Number("friction", spec.shape.friction, kFriction);
        shape->Finish();
      }
      if (o.Has("trajectory")) spec.trajectory = ReadTrajectory(o);
      o.Finish();
      w.robots.push_back(std::move(spec));
    }
  }
  if (w.robots.size() > kMaxBodies)
    r.Fail("obstacles", "at most " + std::to_string(kMaxBodies) + " robots and obstacles together, got " +
                            std::to_string(w.robots.size()));
  if (r.Has("plugins")) {
    const std::string base = std::filesystem::path(source_name).parent_path().string();
    for (const std::string& entry : r.StringList("plugins", kMaxNames)) {
      std::vector<std::string> tried;
      bool on_search_path = false;
      const std::string path = FindPlugin(entry, base, &tried, &on_search_path);
      if (stage == PluginStage::kSkip) {
        if (!path.empty()) w.plugins.push_back(path);
        continue;
      }
      if (path.empty()) {
        std::string places;
        for (const std::string& t : tried) places += (places.empty() ? "" : ", ") + t;
        r.Fail("plugins", "plugin '" + entry + "' not found (looked at " + places +
                              "); build it, or give its path relative to the world file's folder, or set " +
                              kPluginPathVariable);
      }
      // A library the user put on FORMATION_PLUGIN_PATH is theirs; any other
      // is named by the file alone, and needs their leave.
      if (!on_search_path) {
        const std::string real = RealPath(path);
        if (!fs::path(entry).is_absolute() && !InsideFolder(real, RealPath(base)))
          r.Fail("plugins", "plugin '" + entry + "' is " + real + ", outside the world file's folder " +
                                RealPath(base) + ": a relative entry must stay inside it (give an absolute path "
                                "with --allow-plugins, or put the library in a folder of " + kPluginPathVariable + ")");
        if (!options.allow_plugins)
          r.Fail("plugins", "would load plugin " + real + ", native code the world file names: pass "
                            "--allow-plugins to load it (or put it in a folder of " + kPluginPathVariable + ")");
      }
      if (stage == PluginStage::kLoad) {
        try {
          LoadPlugin(path);
        } catch (const std::runtime_error& e) {
          r.Fail("plugins", e.what());
        }
      }
      w.plugins.push_back(path);
    }
  }
  const LawContextOptions laws{stage == PluginStage::kSkip || (stage == PluginStage::kResolve && !w.plugins.empty())};
  if (r.Has("formation"))
    for (YamlReader& link : r.List("formation", kMaxBodies)) w.links.push_back(ReadLink(link, laws));
  // A follower's point C is ahead of its axle: its law divides by d (w = u_y / d).
  for (const LinkSpec& link : w.links)
    for (std::size_t i = 0; i < robot_readers.size(); ++i)
      if (w.robots[i].body.name == link.follower && !(w.robots[i].d >= kMinOffset))
        robot_readers[i].Fail("d", "robot '" + link.follower + "' follows a formation link (line " +
                                       std::to_string(link.line) + ") and needs d >= " + FormatNumber(kMinOffset) +
                                       " m, got " + FormatNumber(w.robots[i].d));
  if (auto metrics = r.OptionalMap("metrics")) w.metrics = internal::ReadMetrics(*metrics);
  r.Finish();
  ValidateWorld(w);
  const int length_line = r.Has("duration") ? root["duration"].Mark().line + 1 : r.line();
  CheckRunLength(w, options, source_name + ":" + std::to_string(length_line) + ": duration: ");
  return w;
}

}  // namespace

// The whole file is read and checked before any library is loaded: a world
// with plugins is read twice, first with their laws kept by name, then,
// once every library is found and allowed, with them loaded.
WorldSpec ParseWorld(const std::string& yaml_text, const std::string& source_name, const LoadOptions& options) {
  if (!options.load_plugins) return ParseWorldPass(yaml_text, source_name, options, PluginStage::kSkip);
  WorldSpec w = ParseWorldPass(yaml_text, source_name, options, PluginStage::kResolve);
  if (w.plugins.empty() || options.check_plugins_only) return w;
  return ParseWorldPass(yaml_text, source_name, options, PluginStage::kLoad);
}

WorldSpec LoadWorldFile(const std::string& path, const LoadOptions& options) {
  return ParseWorld(ReadInputFile(path, "world file"), path, options);
}

std::vector<std::string> ReadFoldersOf(const std::string& source_name, const LoadOptions& options) {
  return ReadRoots(source_name, options);
}

bool InsideReadFolders(const std::string& path, const std::vector<std::string>& folders) {
  const std::string real = RealPath(path);
  return std::any_of(folders.begin(), folders.end(),
                     [&](const std::string& folder) { return InsideFolder(real, RealPath(folder)); });
}

}  // namespace formation
