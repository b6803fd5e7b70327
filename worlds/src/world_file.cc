#include "formation/core/format.h"
#include "formation/worlds/world_file.h"

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "formation/robots/presets.h"
#include "internal/yaml_reader.h"

namespace formation {
namespace {

using internal::YamlReader;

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
  limits.v_max = r.Number("v_max", limits.v_max);
  limits.w_max = r.Number("w_max", limits.w_max);
  limits.a_max = r.Number("a_max", limits.a_max);
  limits.alpha_max = r.Number("alpha_max", limits.alpha_max);
  auto positive = [&](const char* key, double v) {
    if (!(v > 0.0)) r.Fail(key, "expected a value > 0, got " + FormatNumber(v));
  };
  positive("v_max", limits.v_max);
  positive("w_max", limits.w_max);
  positive("a_max", limits.a_max);
  positive("alpha_max", limits.alpha_max);
  r.Finish();
  return limits;
}

// A surface's keys; the ones it leaves out come from `s` (a patch's or a
// bump's from the ground's), except that a surface giving `friction` but not
// `lateral_friction` is isotropic.
SurfaceSpec ReadSurface(YamlReader& r, SurfaceSpec s = {}) {
  if (r.Has("friction")) s.lateral_friction.reset();
  s.friction = r.Number("friction", s.friction);
  if (r.Has("lateral_friction")) s.lateral_friction = r.Number("lateral_friction");
  s.rolling_friction = r.Number("rolling_friction", s.rolling_friction);
  s.spinning_friction = r.Number("spinning_friction", s.spinning_friction);
  s.restitution = r.Number("restitution", s.restitution);
  s.contact_stiffness = r.Number("contact_stiffness", s.contact_stiffness);
  s.contact_damping = r.Number("contact_damping", s.contact_damping);
  return s;
}

PhysicalRobotSpec ReadPhysical(YamlReader& r) {
  PhysicalRobotSpec p;
  p.urdf = r.String("urdf");
  if (auto payload = r.OptionalMap("payload")) {
    p.payload_mass = payload->Number("mass", 0.0);
    if (payload->Has("offset")) {
      const std::vector<double> o = payload->Numbers("offset", 3);
      p.payload_offset = {o[0], o[1], o[2]};
    }
    payload->Finish();
  }
  if (auto drive = r.OptionalMap("drive")) {
    if (drive->Has("wheel_radius")) p.wheel_radius = drive->Number("wheel_radius");
    if (drive->Has("track")) p.track = drive->Number("track");
    if (drive->Has("wheel_effort")) p.wheel_effort = drive->Number("wheel_effort");
    if (drive->Has("icr_expansion") && drive->Has("effective_track"))
      drive->Fail("effective_track", "give icr_expansion or effective_track, not both");
    if (drive->Has("icr_expansion")) p.icr_expansion = drive->Number("icr_expansion");
    if (drive->Has("effective_track")) p.effective_track = drive->Number("effective_track");
    drive->Finish();
  }
  p.caster_friction = r.Number("caster_friction", p.caster_friction);
  p.chassis_friction = r.Number("chassis_friction", p.chassis_friction);
  return p;
}

// Keys only a physics engine uses: an error on the kinematic engine rather
// than silently ignored.
void RequirePhysicsEngine(YamlReader& r, bool physics, std::initializer_list<const char*> keys) {
  if (physics) return;
  for (const char* key : keys)
    if (r.Has(key)) r.Fail(key, "only with engine: bullet (the kinematic engine has no contact physics)");
}

SensorChannels ReadChannels(YamlReader& sensor, const std::string& key) {
  SensorChannels c;
  if (auto r = sensor.OptionalMap(key)) {
    c.range = r->Number("range", 0.0);
    c.bearing = r->Number("bearing", 0.0);
    c.heading = r->Number("heading", 0.0);
    r->Finish();
  }
  return c;
}

SensorConfig ReadSensor(YamlReader& robot) {
  YamlReader r = robot.Map("sensor");
  SensorConfig c;
  c.rate_hz = r.Number("rate", c.rate_hz);
  c.latency = r.Number("latency", c.latency);
  c.noise_sigma = ReadChannels(r, "noise");
  c.bias = ReadChannels(r, "bias");
  c.range_max = r.Number("range_max", c.range_max);
  c.fov = r.Number("fov", c.fov);
  c.dropout_probability = r.Number("dropout", c.dropout_probability);
  c.rate_filter_tau = r.Number("rate_filter_tau", c.rate_filter_tau);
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
    spec = ConstantVelocitySpec{r.Number("v"), r.Number("w", 0.0)};
  } else if (type == "circle") {
    spec = CircleSpec{r.Number("v"), r.Number("radius")};
  } else if (type == "sinusoid") {
    spec = SinusoidSpec{r.Number("speed"), r.Number("amplitude"), r.Number("wavelength")};
  } else if (type == "piecewise") {
    PiecewiseSpec p;
    p.v0 = r.Number("v0", 0.0);
    p.w0 = r.Number("w0", 0.0);
    for (YamlReader& seg : r.List("segments")) {
      p.segments.push_back({seg.Number("duration"), seg.Number("a", 0.0), seg.Number("alpha", 0.0)});
      seg.Finish();
    }
    spec = p;
  } else if (type == "waypoints") {
    WaypointsSpec w;
    w.speed = r.Number("speed");
    w.heading_gain = r.Number("heading_gain", w.heading_gain);
    w.tolerance = r.Number("tolerance", w.tolerance);
    w.loop = r.Bool("loop", false);
    for (YamlReader& point : r.List("points")) {
      w.points.push_back({point.Number("x"), point.Number("y"), 0.0});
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
  const double l = r.Number("l"), psi = r.Number("psi");
  const double theta = r.Number("theta", p.theta);
  r.Finish();
  const double cx = p.x + l * std::cos(p.theta + psi), cy = p.y + l * std::sin(p.theta + psi);
  return {cx - d * std::cos(theta), cy - d * std::sin(theta), theta};
}

RobotSpec ReadRobot(YamlReader& r, const std::vector<RobotSpec>& earlier, bool physics) {
  RobotSpec robot;
  RequirePhysicsEngine(r, physics, {"urdf", "payload", "drive", "caster_friction", "chassis_friction"});
  if (physics) robot.physical = ReadPhysical(r);
  robot.line = r.line();
  robot.body.name = r.String("name");
  robot.body.limits = ReadLimits(r);
  robot.d = r.Number("d", 0.0);
  if (robot.d < 0.0) r.Fail("d", "expected a value >= 0, got " + FormatNumber(robot.d));
  const bool has_pose = r.Has("pose"), has_place = r.Has("place");
  if (has_pose == has_place) r.Fail("pose", "give exactly one of 'pose' ([x, y, theta]) or 'place'");
  if (has_pose) {
    const std::vector<double> pose = r.Numbers("pose", 3);  // [x, y, theta]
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
      d.force_x = dist->Number("force_x", 0.0);
      d.force_y = dist->Number("force_y", 0.0);
      d.torque = dist->Number("torque", 0.0);
      d.force_x_amplitude = dist->Number("force_x_amplitude", 0.0);
      d.force_y_amplitude = dist->Number("force_y_amplitude", 0.0);
      d.torque_amplitude = dist->Number("torque_amplitude", 0.0);
    } else {
      for (const char* key : {"force_x", "force_y", "torque", "force_x_amplitude", "force_y_amplitude",
                              "torque_amplitude"})
        if (dist->Has(key))
          dist->Fail(key, "a force is only available with engine: bullet (the kinematic engine has no masses); "
                          "on the kinematic engine use v, w, v_amplitude, w_amplitude (m/s, rad/s) or a, alpha, "
                          "a_amplitude, alpha_amplitude (m/s^2, rad/s^2)");
      d.v = dist->Number("v", 0.0);
      d.w = dist->Number("w", 0.0);
      d.v_amplitude = dist->Number("v_amplitude", 0.0);
      d.w_amplitude = dist->Number("w_amplitude", 0.0);
      d.a = dist->Number("a", 0.0);
      d.alpha = dist->Number("alpha", 0.0);
      d.a_amplitude = dist->Number("a_amplitude", 0.0);
      d.alpha_amplitude = dist->Number("alpha_amplitude", 0.0);
    }
    d.frequency = dist->Number("frequency", 0.0);
    if (d.frequency < 0.0) dist->Fail("frequency", "expected a value >= 0");
    dist->Finish();
  }
  if (r.Has("sensor")) robot.sensor = ReadSensor(r);
  if (r.Has("trajectory")) robot.trajectory = ReadTrajectory(r);
  const Eigen::Vector2d velocity = r.Pair("velocity", Eigen::Vector2d::Zero());
  robot.body.v0 = velocity(0);
  robot.body.w0 = velocity(1);
  return robot;
}

ControllerSpec ReadFirstOrder(YamlReader& r) {
  const std::string variant = r.String("variant", "lyapunov");
  FirstOrderVariant v{};
  if (variant == "published") v = FirstOrderVariant::kPublished;
  else if (variant == "lyapunov") v = FirstOrderVariant::kLyapunov;
  else r.Fail("variant", "unknown first_order variant '" + variant + "' (known: published, lyapunov)");
  FirstOrderGains g;
  g.lambda = r.Pair("lambda", g.lambda);
  g.gamma_bar0 = r.Pair("gamma_bar0", g.gamma_bar0);
  g.adaptation_rate = r.Number("adaptation_rate", g.adaptation_rate);
  g.min_range = r.Number("min_range", g.min_range);
  g.singular_sine = r.Number("singular_sine", g.singular_sine);
  g.gamma_bar_max = r.Number("gamma_bar_max", g.gamma_bar_max);
  return FirstOrderControllerSpec(v, g);
}

ControllerSpec ReadSecondOrder(YamlReader& r) {
  const std::string variant = r.String("variant", "mapped");
  SecondOrderVariant v{};
  if (variant == "published") v = SecondOrderVariant::kPublished;
  else if (variant == "mapped") v = SecondOrderVariant::kMapped;
  else r.Fail("variant", "unknown second_order variant '" + variant + "' (known: published, mapped)");
  SecondOrderGains g;
  g.k = r.Pair("k", g.k);
  g.lambda_r = r.Pair("lambda_r", g.lambda_r);
  g.k_eps = r.Number("k_eps", g.k_eps);
  g.eps0 = r.Number("eps0", g.eps0);
  g.gamma = r.Number("gamma", g.gamma);
  if (r.Has("theta_hat0")) {
    const std::vector<double> t = r.Numbers("theta_hat0", 3);
    g.theta_hat0 = {t[0], t[1], t[2]};
  }
  g.sigma = r.Number("sigma", g.sigma);
  g.min_range = r.Number("min_range", g.min_range);
  g.singular_sine = r.Number("singular_sine", g.singular_sine);
  return SecondOrderControllerSpec(v, g);
}

ControllerSpec ReadDesai(YamlReader& r) {
  DesaiGains g;
  g.lambda = r.Pair("lambda", g.lambda);
  g.min_range = r.Number("min_range", g.min_range);
  g.singular_sine = r.Number("singular_sine", g.singular_sine);
  return DesaiControllerSpec(g);
}

// Controllers by the name world files use.
struct ControllerEntry {
  const char* name;
  ControllerSpec (*read)(YamlReader&);
};
constexpr ControllerEntry kControllers[] = {
    {"first_order", ReadFirstOrder},
    {"second_order", ReadSecondOrder},
    {"desai", ReadDesai},
};

ControllerSpec ReadController(YamlReader& parent, FormationKind kind) {
  YamlReader r = parent.Map("controller");
  const std::string type = r.String("type");
  const ControllerEntry* entry = nullptr;
  std::string known;
  for (const ControllerEntry& e : kControllers) {
    if (type == e.name) entry = &e;
    known += (known.empty() ? "" : ", ") + std::string(e.name);
  }
  if (!entry) r.Fail("type", "unknown controller '" + type + "' (known: " + known + ")");
  ControllerSpec spec = entry->read(r);
  // Build once with placeholder geometry so bad gains fail here, with a line.
  try {
    (void)spec.Make(kind, Eigen::Vector2d{1.0, 1.0}, 1.0);
  } catch (const std::invalid_argument& e) {
    r.Fail("", e.what());
  }
  r.Finish();
  return spec;
}

AvoidSpec ReadAvoid(YamlReader& link, const ControllerSpec& link_controller) {
  YamlReader r = link.Map("avoid");
  AvoidSpec avoid;
  avoid.obstacles = r.StringList("obstacles");
  avoid.switching.trigger_range = r.Number("trigger_range");
  avoid.switching.release_range = r.Number("release_range");
  avoid.switching.min_dwell = r.Number("min_dwell", avoid.switching.min_dwell);
  try {
    ValidateSwitchingConfig(avoid.switching);
  } catch (const std::invalid_argument& e) {
    r.Fail("", e.what());
  }
  YamlReader desired = r.Map("desired");
  avoid.desired = {desired.Number("l13"), desired.Number("l23")};
  if (!(avoid.desired(0) > 0.0)) desired.Fail("l13", "expected a distance > 0");
  if (!(avoid.desired(1) > 0.0)) desired.Fail("l23", "expected a distance > 0");
  desired.Finish();
  avoid.controller = r.Has("controller") ? ReadController(r, FormationKind::kLL) : link_controller;
  r.Finish();
  return avoid;
}

LinkSpec ReadLink(YamlReader& r) {
  LinkSpec link;
  link.line = r.line();
  link.follower = r.String("follower");
  const bool one = r.Has("leader"), two = r.Has("leaders");
  if (one == two) r.Fail("leader", "give exactly one of 'leader' (l-psi) or 'leaders' (l-l, two names)");
  if (one) {
    link.leaders = {r.String("leader")};
    link.kind = FormationKind::kLPsi;
  } else {
    link.leaders = r.StringList("leaders");
    if (link.leaders.size() != 2) r.Fail("leaders", "expected exactly two leader names for l-l");
    link.kind = FormationKind::kLL;
  }
  YamlReader desired = r.Map("desired");
  if (link.kind == FormationKind::kLPsi) {
    link.desired = {desired.Number("l"), desired.Number("psi")};
    if (!(link.desired(0) > 0.0)) desired.Fail("l", "expected a distance > 0");
  } else {
    link.desired = {desired.Number("l13"), desired.Number("l23")};
    if (!(link.desired(0) > 0.0)) desired.Fail("l13", "expected a distance > 0");
    if (!(link.desired(1) > 0.0)) desired.Fail("l23", "expected a distance > 0");
  }
  desired.Finish();
  link.controller = ReadController(r, link.kind);
  if (r.Has("avoid")) link.avoid = ReadAvoid(r, link.controller);
  r.Finish();
  return link;
}

}  // namespace

WorldSpec ParseWorld(const std::string& yaml_text, const std::string& source_name) {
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
  w.engine = r.String("engine", w.engine);
  if (w.engine != "kinematic" && w.engine != "bullet")
    r.Fail("engine", "unknown engine '" + w.engine + "' (known: kinematic, bullet)");
  const bool physics = w.engine == "bullet";
  RequirePhysicsEngine(r, physics, {"ground", "bumps", "physics", "package_path"});
  if (physics) {
    if (auto ground = r.OptionalMap("ground")) {
      w.ground.surface = ReadSurface(*ground);
      if (ground->Has("patches")) {
        for (YamlReader& patch : ground->List("patches")) {
          FrictionPatch p;
          p.name = patch.String("name", "patch" + std::to_string(w.ground.patches.size()));
          p.x_min = patch.Number("x_min");
          p.y_min = patch.Number("y_min");
          p.x_max = patch.Number("x_max");
          p.y_max = patch.Number("y_max");
          p.surface = ReadSurface(patch, w.ground.surface);
          patch.Finish();
          w.ground.patches.push_back(p);
        }
      }
      ground->Finish();
    }
    if (r.Has("bumps")) {
      for (YamlReader& bump : r.List("bumps")) {
        BumpSpec b;
        b.name = bump.String("name", "bump" + std::to_string(w.bumps.size()));
        const std::vector<double> pose = bump.Numbers("pose", 3);
        b.pose = {pose[0], pose[1], pose[2]};
        b.length = bump.Number("length", b.length);
        b.width = bump.Number("width", b.width);
        b.height = bump.Number("height", b.height);
        b.ramp_length = bump.Number("ramp_length", b.ramp_length);
        b.surface = ReadSurface(bump, w.ground.surface);
        bump.Finish();
        w.bumps.push_back(b);
      }
    }
    if (auto p = r.OptionalMap("physics")) {
      w.solver_iterations = static_cast<int>(p->Unsigned("solver_iterations", static_cast<std::uint64_t>(w.solver_iterations)));
      w.contact_erp = p->Number("contact_erp", w.contact_erp);
      p->Finish();
    }
    if (r.Has("package_path")) w.package_path = r.StringList("package_path");
  }
  w.time_step = r.Number("time_step", w.time_step);
  if (!(w.time_step > 0.0)) r.Fail("time_step", "expected a value > 0");
  w.duration = r.Number("duration");
  if (!(w.duration > 0.0)) r.Fail("duration", "expected a value > 0");
  w.control_rate = r.Number("control_rate", w.control_rate);
  if (w.control_rate < 0.0) r.Fail("control_rate", "expected a value >= 0");
  w.log_rate = r.Number("log_rate", w.log_rate);
  if (!(w.log_rate > 0.0)) r.Fail("log_rate", "expected a value > 0");
  w.seed = r.Unsigned("seed", w.seed);
  if (auto view = r.OptionalMap("render")) {
    RenderSettings& v = w.render;
    auto pixels = [&](const char* key, std::optional<int>& out) {
      if (!view->Has(key)) return;
      const double x = view->Number(key);
      if (x < 16 || x > 8192 || x != std::floor(x)) view->Fail(key, "expected a whole number of pixels in [16, 8192]");
      out = static_cast<int>(x);
    };
    pixels("width", v.width);
    pixels("height", v.height);
    for (auto [key, out] : {std::pair{"fps", &v.fps}, std::pair{"speed", &v.speed}}) {
      if (!view->Has(key)) continue;
      *out = view->Number(key);
      if (!(**out > 0.0)) view->Fail(key, "expected a value > 0");
    }
    if (view->Has("camera")) {
      v.camera = view->String("camera");
      if (*v.camera != "follow" && *v.camera != "whole" && *v.camera != "chase")
        view->Fail("camera", "unknown camera '" + *v.camera + "' (known: follow, whole, chase)");
    }
    if (view->Has("video")) v.video = view->Bool("video", true);
    if (view->Has("plots")) v.plots = view->Bool("plots", true);
    if (view->Has("snapshots")) {
      for (const std::string& t : view->StringList("snapshots")) {
        auto value = internal::ParseNumberOrPi(t);
        if (!value || *value < 0.0) view->Fail("snapshots", "expected times >= 0, got '" + t + "'");
        v.snapshots.push_back(*value);
      }
    }
    if (view->Has("trail")) {
      v.trail = view->Number("trail");
      if (*v.trail < 0.0) view->Fail("trail", "expected a value >= 0");
    }
    view->Finish();
  }

  for (YamlReader& robot : r.List("robots")) {
    RobotSpec spec = ReadRobot(robot, w.robots, physics);
    robot.Finish();
    w.robots.push_back(std::move(spec));
  }
  if (r.Has("obstacles")) {
    for (YamlReader& o : r.List("obstacles")) {
      RobotSpec spec;
      spec.line = o.line();
      spec.obstacle = true;
      spec.body.name = o.String("name");
      const std::vector<double> pose = o.Numbers("pose", 3);
      spec.body.initial = {pose[0], pose[1], pose[2]};
      spec.radius = o.Number("radius", 0.0);
      if (spec.radius < 0.0) o.Fail("radius", "expected a value >= 0");
      RequirePhysicsEngine(o, physics, {"shape"});
      if (auto shape = o.OptionalMap("shape")) {
        const std::string type = shape->String("type", "cylinder");
        if (type != "cylinder" && type != "box") shape->Fail("type", "unknown shape '" + type + "' (known: cylinder, box)");
        spec.shape.cylinder = type == "cylinder";
        if (shape->Has("size")) {
          const std::vector<double> size = shape->Numbers("size", 3);
          spec.shape.size = {size[0], size[1], size[2]};
        }
        spec.shape.height = shape->Number("height", spec.shape.height);
        spec.shape.friction = shape->Number("friction", spec.shape.friction);
        shape->Finish();
      }
      if (o.Has("trajectory")) spec.trajectory = ReadTrajectory(o);
      o.Finish();
      w.robots.push_back(std::move(spec));
    }
  }
  if (r.Has("formation"))
    for (YamlReader& link : r.List("formation")) w.links.push_back(ReadLink(link));
  r.Finish();
  ValidateWorld(w);
  return w;
}

WorldSpec LoadWorldFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw WorldError(path + ": cannot open the world file");
  std::stringstream text;
  text << in.rdbuf();
  return ParseWorld(text.str(), path);
}

}  // namespace formation
