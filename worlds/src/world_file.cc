#include "formation/controllers/format.h"
#include "formation/worlds/world_file.h"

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

RobotSpec ReadRobot(YamlReader& r) {
  RobotSpec robot;
  robot.line = r.line();
  robot.body.name = r.String("name");
  const std::vector<double> pose = r.Numbers("pose", 3);  // [x, y, theta]
  robot.body.initial = {pose[0], pose[1], pose[2]};
  robot.body.limits = ReadLimits(r);
  robot.d = r.Number("d", 0.0);
  if (robot.d < 0.0) r.Fail("d", "expected a value >= 0, got " + FormatNumber(robot.d));
  if (r.Has("sensor")) robot.sensor = ReadSensor(r);
  if (r.Has("trajectory")) robot.trajectory = ReadTrajectory(r);
  const Eigen::Vector2d velocity = r.Pair("velocity", Eigen::Vector2d::Zero());
  robot.body.v0 = velocity(0);
  robot.body.w0 = velocity(1);
  return robot;
}

ControllerSpec ReadController(YamlReader& link) {
  YamlReader r = link.Map("controller");
  const std::string type = r.String("type");
  ControllerSpec spec;
  if (type == "first_order") {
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
    spec = FirstOrderControllerSpec(v, g);
    // Build once with placeholder geometry so bad gains fail here, with a line.
    try {
      (void)spec.make(FormationKind::kLPsi, Eigen::Vector2d{1.0, 0.0}, 1.0);
    } catch (const std::invalid_argument& e) {
      r.Fail("", e.what());
    }
  } else {
    r.Fail("type", "unknown controller '" + type + "' (known: first_order)");
  }
  r.Finish();
  return spec;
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
  link.controller = ReadController(r);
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
  if (w.engine != "kinematic") r.Fail("engine", "unknown engine '" + w.engine + "' (known: kinematic)");
  w.time_step = r.Number("time_step", w.time_step);
  if (!(w.time_step > 0.0)) r.Fail("time_step", "expected a value > 0");
  w.duration = r.Number("duration");
  if (!(w.duration > 0.0)) r.Fail("duration", "expected a value > 0");
  w.control_rate = r.Number("control_rate", w.control_rate);
  if (w.control_rate < 0.0) r.Fail("control_rate", "expected a value >= 0");
  w.log_rate = r.Number("log_rate", w.log_rate);
  if (!(w.log_rate > 0.0)) r.Fail("log_rate", "expected a value > 0");
  w.seed = r.Unsigned("seed", w.seed);

  for (YamlReader& robot : r.List("robots")) {
    RobotSpec spec = ReadRobot(robot);
    robot.Finish();
    w.robots.push_back(std::move(spec));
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
