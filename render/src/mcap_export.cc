#include "formation/render/mcap_export.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string_view>

#include "formation/render/mesh_loader.h"
#include "formation/render/render_error.h"
#include "internal/scene_bounds.h"

namespace formation::render {
namespace internal {
// The foxglove schemas' JSON Schema texts (render/foxglove/schemas/, compiled in).
extern const std::string_view kFoxgloveFrameTransformSchema;
extern const std::string_view kFoxglovePoseInFrameSchema;
extern const std::string_view kFoxgloveSceneUpdateSchema;
}  // namespace internal

namespace {

using nlohmann::json;
constexpr double kPi = 3.14159265358979323846;

// Six significant digits: geometry and colours need no more, and the file stays small.
double Short(double v) {
  if (!std::isfinite(v) || v == 0.0) return v == 0.0 ? 0.0 : v;
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return std::strtod(b, nullptr);
}

std::uint64_t Nanoseconds(double t) { return t <= 0.0 ? 0 : static_cast<std::uint64_t>(std::llround(t * 1e9)); }

json Time(double t) {
  const std::uint64_t ns = Nanoseconds(t);
  return {{"sec", ns / 1000000000ull}, {"nsec", ns % 1000000000ull}};
}

json Vector(double x, double y, double z) { return {{"x", Short(x)}, {"y", Short(y)}, {"z", Short(z)}}; }

json Yaw(double theta) {
  return {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(0.5 * theta)}, {"w", std::cos(0.5 * theta)}};
}

json Pose(double x, double y, double z, double theta = 0.0) {
  return {{"position", Vector(x, y, z)}, {"orientation", Yaw(theta)}};
}

json Pose(const Eigen::Isometry3d& m) {
  const Eigen::Quaterniond q(m.rotation());
  return {{"position", Vector(m.translation().x(), m.translation().y(), m.translation().z())},
          {"orientation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}}};
}

json Rgba(const Colour& c, float alpha = -1.0f) {
  return {{"r", Short(c.r)}, {"g", Short(c.g)}, {"b", Short(c.b)}, {"a", Short(alpha >= 0.0f ? alpha : c.a)}};
}

std::string FrameOf(const std::string& robot) { return robot + "/base_footprint"; }

// A SceneEntity with every primitive list present (the schema requires them).
json Entity(double t, const std::string& frame, const std::string& id, bool frame_locked) {
  json e;
  e["timestamp"] = Time(t);
  e["frame_id"] = frame;
  e["id"] = id;
  e["lifetime"] = {{"sec", 0}, {"nsec", 0}};
  e["frame_locked"] = frame_locked;
  e["metadata"] = json::array();
  for (const char* k : {"arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"})
    e[k] = json::array();
  return e;
}

json Line(int type, const std::vector<json>& points, const Colour& colour, double thickness_px) {
  return {{"type", type},         {"pose", Pose(0, 0, 0)},     {"thickness", thickness_px},
          {"scale_invariant", true}, {"points", points},        {"color", Rgba(colour)},
          {"colors", json::array()}, {"indices", json::array()}};
}

json Triangles(const json& pose, json points, const Colour& colour, json colours, json indices) {
  return {{"pose", pose}, {"points", std::move(points)}, {"color", Rgba(colour)}, {"colors", std::move(colours)},
          {"indices", std::move(indices)}};
}

// ---- Scalar topics -------------------------------------------------------

// One JSON topic: the log columns it carries, each at its place in the nested message.
struct ScalarTopic {
  std::string topic, title;
  struct Field {
    int column;
    std::vector<std::string> path;  // nested keys
  };
  std::vector<Field> fields;
};

std::vector<std::string> Split(std::string_view s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = s.find('.', start);
    out.emplace_back(s.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
    if (dot == std::string_view::npos) return out;
    start = dot + 1;
  }
}

bool IsWheel(std::string_view s) {
  if (s.size() < 6 || s.substr(0, 5) != "wheel") return false;
  return std::all_of(s.begin() + 5, s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// Columns by topic: /R/state, /R/wheels, /R/disturbance, /F/link, /log.
std::vector<ScalarTopic> ScalarTopics(const RunLog& log, const std::vector<std::string>& robots) {
  std::map<std::string, ScalarTopic> by_topic;
  std::vector<std::string> order;
  auto add = [&](const std::string& topic, const std::string& title, int column, std::vector<std::string> path) {
    auto [it, fresh] = by_topic.try_emplace(topic);
    if (fresh) {
      it->second.topic = topic;
      it->second.title = title;
      order.push_back(topic);
    }
    it->second.fields.push_back({column, std::move(path)});
  };
  static const std::set<std::string> kState = {"x", "y", "theta", "v", "w"};
  for (std::size_t c = 1; c < log.columns.size(); ++c) {
    const std::string& name = log.columns[c].name;
    std::string robot;
    for (const std::string& r : robots)
      if (name.size() > r.size() + 1 && name.compare(0, r.size() + 1, r + ".") == 0 && r.size() > robot.size())
        robot = r;
    const int column = static_cast<int>(c);
    if (robot.empty()) {
      add("/log", "formation.log", column, Split(name));
      continue;
    }
    std::vector<std::string> path = Split(std::string_view(name).substr(robot.size() + 1));
    if (path.size() == 1 && kState.count(path[0])) {
      add("/" + robot + "/state", "formation.RobotState", column, path);
    } else if (path.size() >= 2 && IsWheel(path[0])) {
      add("/" + robot + "/wheels", "formation.WheelSlip", column, path);
    } else if (path.size() >= 2 && path[0] == "disturbance") {
      add("/" + robot + "/disturbance", "formation.Disturbance", column, {path.begin() + 1, path.end()});
    } else {
      add("/" + robot + "/link", "formation.Link", column, path);
    }
  }
  std::vector<ScalarTopic> out;
  for (const std::string& t : order) out.push_back(std::move(by_topic[t]));
  return out;
}

json& At(json& root, const std::vector<std::string>& path) {
  json* node = &root;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    json& child = (*node)["properties"][path[i]];
    if (child.is_null()) child = {{"type", "object"}, {"properties", json::object()}};
    node = &child;
  }
  return (*node)["properties"][path.back()];
}

// The JSON Schema of a topic's messages, from the log's column table (units and meanings when it has them).
std::string TopicSchema(const RunLog& log, const ScalarTopic& topic) {
  json s = {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
            {"title", topic.title},
            {"type", "object"},
            {"properties", {{"t", {{"type", "number"}, {"description", "simulated time [s]"}}}}},
            {"required", {"t"}}};
  for (const ScalarTopic::Field& f : topic.fields) {
    const RunLog::Column& c = log.columns[f.column];
    json property = {{"type", c.is_text ? "string" : "number"}};
    std::string d = c.description.empty() ? "log.csv column " + c.name : c.description + " (log.csv " + c.name + ")";
    if (!c.unit.empty()) d += " [" + c.unit + "]";
    property["description"] = d;
    At(s, f.path) = property;
  }
  return s.dump();
}

json TopicMessage(const RunLog& log, const ScalarTopic& topic, std::size_t row, double t) {
  json m = {{"t", t}};
  for (const ScalarTopic::Field& f : topic.fields) {
    const RunLog::Column& c = log.columns[f.column];
    json* node = &m;
    for (std::size_t i = 0; i + 1 < f.path.size(); ++i) node = &(*node)[f.path[i]];
    if (c.is_text) {
      (*node)[f.path.back()] = c.text[row];
    } else if (std::isfinite(c.numbers[row])) {
      (*node)[f.path.back()] = c.numbers[row];
    }  // blank (not yet measured) or not finite: left out
  }
  return m;
}

// ---- Scene ---------------------------------------------------------------

struct MeshCache {
  std::map<const TriangleMesh*, std::shared_ptr<const TriangleMesh>> simplified;
  std::vector<std::shared_ptr<const TriangleMesh>> keep;
};

// A mesh robot's parts as triangle lists in its frame, within `budget` triangles.
void MeshPrimitives(const MeshShape& shape, const Colour& body, std::size_t budget, MeshCache& cache, json& out) {
  std::size_t total = 0;
  for (const MeshPart& p : shape.parts)
    if (p.mesh) total += p.mesh->triangle_count();
  for (const MeshPart& p : shape.parts) {
    if (!p.mesh || p.mesh->indices.empty()) continue;
    std::shared_ptr<const TriangleMesh> mesh = p.mesh;
    const std::size_t share = total ? std::max<std::size_t>(budget * mesh->triangle_count() / total, 64) : budget;
    if (budget > 0 && mesh->triangle_count() > share) {
      auto& s = cache.simplified[p.mesh.get()];
      if (!s) s = std::make_shared<const TriangleMesh>(SimplifyMesh(*p.mesh, share));
      mesh = s;
    }
    json points = json::array(), colours = json::array(), indices = json::array();
    const bool coloured = !p.use_body_colour && mesh->colours.size() == mesh->positions.size();
    for (std::size_t i = 0; i < mesh->vertex_count(); ++i) {
      points.push_back(Vector(mesh->positions[3 * i], mesh->positions[3 * i + 1], mesh->positions[3 * i + 2]));
      if (coloured) {
        const float* c = &mesh->colours[3 * i];
        colours.push_back(Rgba({c[0], c[1], c[2], 1.0f}));
      }
    }
    for (std::uint32_t k : mesh->indices) indices.push_back(k);
    out["triangles"].push_back(
        Triangles(Pose(p.origin), std::move(points), p.use_body_colour ? body : p.colour, std::move(colours),
                  std::move(indices)));
  }
}

// A disc robot: an upright cylinder with a light arrowhead on top along x.
void DiscPrimitives(const SimpleShape& s, const Colour& body, json& out) {
  const double r = s.radius, h = s.height > 0.0 ? s.height : 0.5 * s.radius;
  out["cylinders"].push_back({{"pose", Pose(0, 0, 0.5 * h)},
                              {"size", Vector(2 * r, 2 * r, h)},
                              {"bottom_scale", 1.0},
                              {"top_scale", 1.0},
                              {"color", Rgba(body)}});
  const double z = h * 1.01;
  const Colour light{body.r + (1 - body.r) * 0.75f, body.g + (1 - body.g) * 0.75f, body.b + (1 - body.b) * 0.75f, 1};
  json points = {Vector(0.8 * r, 0, z), Vector(-0.5 * r, 0.52 * r, z), Vector(-0.22 * r, 0, z),
                 Vector(0.8 * r, 0, z), Vector(-0.22 * r, 0, z),      Vector(-0.5 * r, -0.52 * r, z)};
  out["triangles"].push_back(Triangles(Pose(0, 0, 0), std::move(points), light, json::array(), json::array()));
}

// A sensor's field of view from its apex (in the robot's frame): a faint
// fill (a band inside the rim for a full circle, as in the pictures) and its outline.
void SensorPrimitives(const SensorWedge& s, const Pose2& apex, const Colour& colour, double z, json& out) {
  const bool full = s.fov >= 2 * kPi - 1e-9;
  const double span = full ? 2 * kPi : s.fov;
  const int n = std::max(8, static_cast<int>(std::ceil(96 * span / (2 * kPi))));
  const double c = std::cos(apex.theta), sn = std::sin(apex.theta);
  auto point = [&](double a, double r) {
    const double lx = r * std::cos(a), ly = r * std::sin(a);
    return Vector(apex.x + c * lx - sn * ly, apex.y + sn * lx + c * ly, z);
  };
  std::vector<json> outline;
  json fill = json::array();
  if (!full) outline.push_back(point(0, 0));
  for (int i = 0; i <= n; ++i) outline.push_back(point(-span / 2 + span * i / n, s.range));
  if (!full) outline.push_back(point(0, 0));
  for (int i = 0; i < n; ++i) {
    const double a0 = -span / 2 + span * i / n, a1 = -span / 2 + span * (i + 1) / n;
    if (full) {
      for (const json& p : {point(a0, 0.85 * s.range), point(a0, s.range), point(a1, s.range),
                            point(a0, 0.85 * s.range), point(a1, s.range), point(a1, 0.85 * s.range)})
        fill.push_back(p);
    } else {
      for (const json& p : {point(0, 0), point(a0, s.range), point(a1, s.range)}) fill.push_back(p);
    }
  }
  Colour faint = colour, rim = colour;
  faint.a = 0.12f;
  rim.a = 0.6f;
  out["triangles"].push_back(Triangles(Pose(0, 0, 0), std::move(fill), faint, json::array(), json::array()));
  out["lines"].push_back(Line(0, outline, rim, 1.3));
}

json LegendRole(const RenderScene& scene, const std::string& name) {
  for (const LegendEntry& e : scene.legend)
    if (e.symbol == LegendEntry::Symbol::kBody && (e.label == name || e.label.rfind(name + ": ", 0) == 0))
      return e.label;
  return name;
}

json StaticScene(const LogScene& scenes, const RenderScene& scene, std::size_t budget, MeshCache& cache) {
  const double t = scenes.t_begin();
  const double lift = 0.01 * scenes.robot_radius();
  json entities = json::array();
  for (const Body& b : scene.bodies) {
    json e = Entity(t, FrameOf(b.name), "robot/" + b.name, true);
    e["metadata"].push_back({{"key", "role"}, {"value", LegendRole(scene, b.name)}});
    if (const auto* mesh = std::get_if<MeshShape>(&b.shape)) {
      MeshPrimitives(*mesh, b.colour, budget, cache, e);
    } else {
      DiscPrimitives(std::get<SimpleShape>(b.shape), b.colour, e);
    }
    e["texts"].push_back({{"pose", Pose(0, 0, internal::BodyTop(b) + 2.0 * lift + 0.3 * scenes.robot_radius())},
                          {"billboard", true},
                          {"font_size", 14.0},
                          {"scale_invariant", true},
                          {"color", Rgba({0.1f, 0.1f, 0.12f, 1.0f})},
                          {"text", b.name}});
    entities.push_back(std::move(e));
  }
  for (const SensorWedge& s : scene.sensors) {
    const auto body = std::find_if(scene.bodies.begin(), scene.bodies.end(), [&](const Body& b) { return b.name == s.body; });
    if (body == scene.bodies.end()) continue;
    // The apex in the robot's frame.
    const double dx = s.apex.x - body->pose.x, dy = s.apex.y - body->pose.y;
    const double c = std::cos(body->pose.theta), sn = std::sin(body->pose.theta);
    const Pose2 apex{c * dx + sn * dy, -sn * dx + c * dy, s.apex.theta - body->pose.theta};
    json e = Entity(t, FrameOf(s.body), "sensor/" + s.body, true);
    e["metadata"].push_back({{"key", "what"}, {"value", "sensor range and field of view"}});
    SensorPrimitives(s, apex, s.colour, 2.0 * lift, e);
    entities.push_back(std::move(e));
  }
  // Obstacles, in their own frames (scene order is the world's obstacle order).
  std::size_t k = 0;
  for (int i = 0; i < scenes.num_robots() && k < scene.obstacles.size(); ++i) {
    if (!scenes.is_obstacle(i)) continue;
    const Obstacle& o = scene.obstacles[k++];
    json e = Entity(t, FrameOf(scenes.robot_name(i)), "obstacle/" + scenes.robot_name(i), true);
    if (o.kind == Obstacle::Kind::kBox) {
      e["cubes"].push_back({{"pose", Pose(0, 0, 0.5 * o.height)}, {"size", Vector(o.size_x, o.size_y, o.height)},
                            {"color", Rgba(o.colour)}});
    } else {
      e["cylinders"].push_back({{"pose", Pose(0, 0, 0.5 * o.height)},
                                {"size", Vector(2 * o.radius, 2 * o.radius, o.height)},
                                {"bottom_scale", 1.0},
                                {"top_scale", 1.0},
                                {"color", Rgba(o.colour)}});
    }
    entities.push_back(std::move(e));
  }
  if (!scene.patches.empty()) {
    json e = Entity(t, "world", "patches", false);
    std::size_t p = 0;
    for (const LegendEntry& l : scene.legend)
      if (l.symbol == LegendEntry::Symbol::kPatch && p < scene.patches.size())
        e["metadata"].push_back({{"key", "patch" + std::to_string(p++)}, {"value", l.label}});
    for (const GroundPatch& g : scene.patches)
      e["cubes"].push_back({{"pose", Pose(0.5 * (g.x_min + g.x_max), 0.5 * (g.y_min + g.y_max), 0.5 * lift)},
                            {"size", Vector(g.x_max - g.x_min, g.y_max - g.y_min, lift)},
                            {"color", Rgba(g.colour)}});
    entities.push_back(std::move(e));
  }
  return {{"deletions", json::array()}, {"entities", std::move(entities)}};
}

json DynamicScene(const RenderScene& scene, double t, double radius, std::set<std::string>& ghosts_shown) {
  const double lift = 0.01 * radius;
  json entities = json::array(), deletions = json::array();
  for (const Trail& trail : scene.trails) {
    if (trail.points.size() < 2) continue;
    // Every point a quarter of a robot's radius on from the last kept one, and the last.
    std::vector<json> points;
    Point2 last = trail.points.front();
    points.push_back(Vector(last.x, last.y, 3.0 * lift));
    for (std::size_t i = 1; i < trail.points.size(); ++i) {
      const Point2& p = trail.points[i];
      if (i + 1 == trail.points.size() || std::hypot(p.x - last.x, p.y - last.y) >= 0.25 * radius) {
        points.push_back(Vector(p.x, p.y, 3.0 * lift));
        last = p;
      }
    }
    json e = Entity(t, "world", "trail/" + trail.body, false);
    e["lines"].push_back(Line(0, points, trail.colour, trail.width_px));
    entities.push_back(std::move(e));
  }
  std::set<std::string> now;
  for (const Ghost& g : scene.ghosts) {
    now.insert(g.body);
    json e = Entity(t, "world", "desired/" + g.body, false);
    e["metadata"].push_back({{"key", "what"}, {"value", "desired position of " + g.body + "'s point C"}});
    e["cylinders"].push_back({{"pose", Pose(g.position.x, g.position.y, 4.0 * lift)},
                              {"size", Vector(2 * g.radius, 2 * g.radius, lift)},
                              {"bottom_scale", 1.0},
                              {"top_scale", 1.0},
                              {"color", Rgba(g.colour, 0.3f)}});
    const double a = 0.55 * g.radius, z = 5.0 * lift;
    e["lines"].push_back(Line(2,
                              {Vector(g.position.x - a, g.position.y, z), Vector(g.position.x + a, g.position.y, z),
                               Vector(g.position.x, g.position.y - a, z), Vector(g.position.x, g.position.y + a, z)},
                              g.colour, 1.5));
    entities.push_back(std::move(e));
  }
  for (const std::string& name : ghosts_shown)
    if (!now.count(name)) deletions.push_back({{"timestamp", Time(t)}, {"type", 0}, {"id", "desired/" + name}});
  ghosts_shown = now;
  return {{"deletions", std::move(deletions)}, {"entities", std::move(entities)}};
}

}  // namespace

McapExportResult ExportMcap(const RunLog& log, const WorldSpec* world, const std::string& path,
                            const ReplayOptions& looks, const McapExportOptions& options) {
  if (!(options.scene_rate > 0.0) || !std::isfinite(options.scene_rate))
    throw RenderError("MCAP scene rate must be > 0");
  const LogScene scenes(log, world, looks);
  std::vector<std::string> robots;
  for (int i = 0; i < scenes.num_robots(); ++i) robots.push_back(scenes.robot_name(i));
  const std::vector<double>& t = log.t();

  std::error_code ec;
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  McapWriter w(path, options.file);
  McapExportResult result;
  result.path = path;
  auto channel = [&](std::uint16_t schema, const std::string& topic) {
    result.topics.push_back(topic);
    return w.AddChannel(schema, topic, "json");
  };
  const auto tf_schema = w.AddSchema("foxglove.FrameTransform", "jsonschema",
                                     std::string(internal::kFoxgloveFrameTransformSchema));
  const auto pose_schema =
      w.AddSchema("foxglove.PoseInFrame", "jsonschema", std::string(internal::kFoxglovePoseInFrameSchema));
  const auto scene_schema =
      w.AddSchema("foxglove.SceneUpdate", "jsonschema", std::string(internal::kFoxgloveSceneUpdateSchema));
  const auto tf = channel(tf_schema, "/tf");
  std::vector<std::uint16_t> poses;
  for (const std::string& r : robots) poses.push_back(channel(pose_schema, "/" + r + "/pose"));
  const auto scene_static = channel(scene_schema, "/scene/static");
  const auto scene_dynamic = channel(scene_schema, "/scene/dynamic");
  const std::vector<ScalarTopic> topics = ScalarTopics(log, robots);
  std::vector<std::uint16_t> topic_channels;
  for (const ScalarTopic& topic : topics) {
    const std::string name = "formation" + topic.topic;  // e.g. formation/r2/link
    topic_channels.push_back(channel(w.AddSchema(name, "jsonschema", TopicSchema(log, topic)), topic.topic));
  }
  // Names, not paths: the same run gives the same bytes wherever its folder is.
  std::map<std::string, std::string> metadata = {
      {"log", std::filesystem::path(log.source).filename().string()},
      {"frames", "world: the ground, z up; R/base_footprint: robot R's axle centre on the ground, x forward"},
      {"length_unit", log.Unit(robots.empty() ? "" : robots.front() + ".x", "m")}};
  if (world) metadata["world"] = std::filesystem::path(world->source).filename().string();
  w.AddMetadata("formation", metadata);

  MeshCache cache;
  {
    const RenderScene first = scenes.At(scenes.t_begin());
    w.Write(scene_static, Nanoseconds(scenes.t_begin()),
            StaticScene(scenes, first, options.robot_triangles, cache).dump());
  }
  std::set<std::string> ghosts_shown;
  // A dynamic scene at the first row at or past each multiple of 1 / scene_rate
  // from the start: at most one a row, whatever the times are.
  const double scene_step = 1.0 / options.scene_rate;
  double next_scene = scenes.t_begin();
  for (std::size_t row = 0; row < log.rows; ++row) {
    const std::uint64_t time = Nanoseconds(t[row]);
    for (std::size_t i = 0; i < robots.size(); ++i) {
      const Pose2 p = scenes.PoseAt(static_cast<int>(i), t[row]);
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.theta)) continue;
      const json tf_message = {{"timestamp", Time(t[row])},
                               {"parent_frame_id", "world"},
                               {"child_frame_id", FrameOf(robots[i])},
                               {"translation", {{"x", p.x}, {"y", p.y}, {"z", 0.0}}},
                               {"rotation", Yaw(p.theta)}};
      w.Write(tf, time, tf_message.dump());
      const json pose = {{"timestamp", Time(t[row])},
                         {"frame_id", "world"},
                         {"pose", {{"position", {{"x", p.x}, {"y", p.y}, {"z", 0.0}}}, {"orientation", Yaw(p.theta)}}}};
      w.Write(poses[i], time, pose.dump());
    }
    for (std::size_t k = 0; k < topics.size(); ++k)
      w.Write(topic_channels[k], time, TopicMessage(log, topics[k], row, t[row]).dump());
    if (t[row] >= next_scene - 1e-9 || row + 1 == log.rows) {
      w.Write(scene_dynamic, time, DynamicScene(scenes.At(t[row]), t[row], scenes.robot_radius(), ghosts_shown).dump());
      const double steps = std::floor((t[row] + 1e-9 - scenes.t_begin()) / scene_step) + 1.0;
      next_scene = std::max(next_scene, scenes.t_begin() + steps * scene_step);
    }
  }
  w.Close();
  result.messages = w.message_count();
  return result;
}

std::string FoxgloveLayout(const RunLog& log, const WorldSpec* world, const ReplayOptions& looks) {
  const LogScene scenes(log, world, looks);
  json config = json::object();
  const std::string three_d = "3D!formation";
  const double span = std::max(scenes.follow_span(), 4.0 * scenes.robot_radius());
  json topics = json::object();
  topics["/scene/static"] = {{"visible", true}};
  topics["/scene/dynamic"] = {{"visible", true}};
  for (int i = 0; i < scenes.num_robots(); ++i) topics["/" + scenes.robot_name(i) + "/pose"] = {{"visible", false}};
  config[three_d] = {
      {"foxglovePanelTitle", "formation (top-down)"},
      {"cameraState",
       {{"perspective", false},
        {"distance", 1.6 * span},
        {"phi", 0.0},
        {"thetaOffset", 0.0},
        {"targetOffset", {0.0, 0.0, 0.0}},
        {"target", {0.0, 0.0, 0.0}},
        {"targetOrientation", {0.0, 0.0, 0.0, 1.0}},
        {"fovy", 45.0},
        {"near", 0.001 * span},
        {"far", 1000.0 * span}}},
      {"followMode", "follow-position"},
      {"followTf", scenes.num_robots() ? FrameOf(scenes.robot_name(scenes.leader())) : "world"},
      {"scene", {{"enableStats", false}, {"backgroundColor", "#f0f0eb"}, {"transforms", {{"showLabel", false}, {"axisScale", 0.5 * scenes.robot_radius()}}}}},
      {"transforms", json::object()},
      {"topics", topics},
      {"layers",
       {{"grid",
         {{"visible", true},
          {"frameLocked", true},
          {"label", "Grid"},
          {"instanceId", "grid"},
          {"layerId", "foxglove.Grid"},
          {"frameId", "world"},
          {"size", 10.0 * span},
          {"divisions", 50},
          {"lineWidth", 1},
          {"color", "#c7c7c2"},
          {"position", {0.0, 0.0, 0.0}},
          {"rotation", {0.0, 0.0, 0.0}}}}}}};
  // One plot per link and error component: ground truth and measured.
  std::vector<std::string> plots;
  for (const RunLog::Column& c : log.columns) {
    const std::string& n = c.name;
    const std::string suffix = "_err_true";
    if (n.size() <= suffix.size() || n.compare(n.size() - suffix.size(), suffix.size(), suffix) != 0) continue;
    const std::size_t dot = n.find('.');
    if (dot == std::string::npos) continue;
    const std::string follower = n.substr(0, dot);
    const std::string q = n.substr(dot + 1, n.size() - suffix.size() - dot - 1);  // e.g. l, psi, avoid.l13
    const std::string id = "Plot!" + follower + "_" + q;
    const std::string unit = c.unit.empty() ? "" : " [" + c.unit + "]";
    config[id] = {{"foxglovePanelTitle", follower + ": " + q + " error" + unit},
                  {"paths",
                   {{{"value", "/" + follower + "/link." + q + "_err_true"},
                     {"enabled", true},
                     {"timestampMethod", "receiveTime"},
                     {"label", q + " error (ground truth)"}},
                    {{"value", "/" + follower + "/link." + q + "_err"},
                     {"enabled", true},
                     {"timestampMethod", "receiveTime"},
                     {"label", q + " error (measured)"}}}},
                  {"showXAxisLabels", true},
                  {"showYAxisLabels", true},
                  {"showLegend", true},
                  {"legendDisplay", "floating"},
                  {"isSynced", true},
                  {"xAxisVal", "timestamp"}};
    plots.push_back(id);
  }
  // The plots stacked in a column, beside the 3D view.
  std::function<json(std::size_t, std::size_t)> stack = [&](std::size_t a, std::size_t b) -> json {
    if (b - a == 1) return plots[a];
    const std::size_t mid = a + (b - a) / 2;
    return {{"first", stack(a, mid)},
            {"second", stack(mid, b)},
            {"direction", "column"},
            {"splitPercentage", 100.0 * static_cast<double>(mid - a) / static_cast<double>(b - a)}};
  };
  json layout = three_d;
  if (!plots.empty()) layout = {{"first", three_d}, {"second", stack(0, plots.size())}, {"direction", "row"}, {"splitPercentage", 55.0}};
  const json doc = {{"configById", config},
                    {"globalVariables", json::object()},
                    {"userNodes", json::object()},
                    {"playbackConfig", {{"speed", 1.0}}},
                    {"layout", layout}};
  return doc.dump(2) + "\n";
}

}  // namespace formation::render
