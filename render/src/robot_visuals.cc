#include "formation/render/robot_visuals.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>

#include "formation/render/render_error.h"
#include "formation/robots/robot_model.h"  // RobotError
#include "formation/robots/shipped.h"


namespace formation::render {
namespace {

constexpr double kPi = std::numbers::pi;

bool HasBurger(const std::filesystem::path& dir) {
  std::error_code ec;
  return std::filesystem::is_regular_file(dir / "meshes/bases/burger_base.stl", ec);
}

Eigen::Isometry3d At(double x, double y, double z) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.translation() = Eigen::Vector3d(x, y, z);
  return m;
}

}  // namespace

std::string FindTurtlebot3Dir() {
  if (const char* env = std::getenv("FORMATION_TURTLEBOT3_DIR"); env && *env && HasBurger(env)) return env;
  try {
    const std::filesystem::path shipped = std::filesystem::path(ShippedRobotsDir()) / "turtlebot3";
    if (HasBurger(shipped)) return shipped.string();
  } catch (const RobotError&) {
  }
  return "";
}

std::vector<MeshPart> Turtlebot3BurgerVisual(const std::string& dir, const MeshLoadOptions& options) {
  const std::filesystem::path root(dir);
  // turtlebot3_burger.urdf: base_footprint -> base_link is +0.010 in z; the
  // wheel joints' rpy (-1.57, 0, 0) and the tyre visuals' (1.57, 0, 0) cancel.
  // The triangle budget (options.max_triangles) is for the whole robot.
  struct Piece {
    const char* file;
    Eigen::Isometry3d origin;
    Colour colour;
    bool body_colour;
    double share;
  };
  const Colour dark{0.3f, 0.3f, 0.3f, 1.0f};
  const Piece pieces[] = {
      {"meshes/bases/burger_base.stl", At(-0.032, 0.0, 0.010), {0.4f, 0.4f, 0.4f, 1.0f}, true, 0.5},
      {"meshes/wheels/left_tire.stl", At(0.0, 0.080, 0.033), dark, false, 0.125},
      {"meshes/wheels/right_tire.stl", At(0.0, -0.080, 0.033), dark, false, 0.125},
      {"meshes/sensors/lds.stl", At(-0.032, 0.0, 0.182), dark, false, 0.25},
  };
  std::vector<MeshPart> parts;
  for (const Piece& p : pieces) {
    MeshLoadOptions o = options;
    if (options.max_triangles > 0)
      o.max_triangles = std::max<std::size_t>(64, static_cast<std::size_t>(p.share * options.max_triangles));
    MeshPart part;
    part.mesh = std::make_shared<const TriangleMesh>(LoadMeshFile((root / p.file).string(), o));
    part.origin = p.origin;
    part.colour = p.colour;
    part.use_body_colour = p.body_colour;
    parts.push_back(std::move(part));
  }
  return parts;
}

std::vector<MeshPart> UrdfVisual(const RobotModel& model, const DriveModel& drive, std::size_t max_triangles) {
  // Root frame -> body frame: the axle centre to the origin, its wheels' lowest point to z = 0.
  double ground = drive.axle_centre.z();
  for (const WheelInfo& w : drive.wheels) ground = std::min(ground, w.centre.z() - w.radius);
  const Eigen::Vector3d shift{-drive.axle_centre.x(), -drive.axle_centre.y(), -ground};
  std::size_t total = 0;
  for (const Link& link : model.links())
    for (const Visual& v : link.visuals)
      if (v.geometry.type == GeometryType::kMesh && v.geometry.mesh) total += v.geometry.mesh->num_triangles();
  std::vector<MeshPart> parts;
  for (std::size_t l = 0; l < model.links().size(); ++l) {
    const Pose3 link_pose = model.rest_poses()[l];
    for (const Visual& v : model.links()[l].visuals) {
      TriangleMesh mesh;
      const Geometry& g = v.geometry;
      switch (g.type) {
        case GeometryType::kBox: mesh = BoxMesh(g.box_size.x(), g.box_size.y(), g.box_size.z()); break;
        case GeometryType::kCylinder: mesh = CylinderMesh(g.radius, g.length); break;
        case GeometryType::kSphere: mesh = SphereMesh(g.radius); break;
        case GeometryType::kMesh: {
          if (!g.mesh) continue;  // not loaded: nothing to draw
          mesh.positions = g.mesh->positions;
          mesh.normals = g.mesh->normals;
          mesh.indices = g.mesh->indices;
          const std::size_t budget = total ? max_triangles * g.mesh->num_triangles() / total : max_triangles;
          if (max_triangles > 0 && mesh.triangle_count() > std::max<std::size_t>(budget, 64))
            mesh = SimplifyMesh(mesh, std::max<std::size_t>(budget, 64));
          break;
        }
      }
      const Pose3 pose = link_pose * v.origin;
      MeshPart part;
      part.mesh = std::make_shared<const TriangleMesh>(std::move(mesh));
      part.origin = Eigen::Translation3d(pose.position + shift) * pose.rotation;
      part.colour = {v.color.r, v.color.g, v.color.b, v.color.a};
      // Parts without a URDF colour take the body's, so that robots tell apart.
      part.use_body_colour = !v.has_color;
      parts.push_back(std::move(part));
    }
  }
  return parts;
}

RenderScene ThreeRobotScene(const BodyShape& shape, double t) {
  // The leader r1 drives a circle of radius 1.5 at 0.15 m/s; r2 keeps
  // (l, psi) = (0.5, 2 pi / 3), r3 (0.5, -2 pi / 3), both 5 cm short of it.
  constexpr double radius = 1.5, v = 0.15, d = 0.05;
  auto leader = [&](double tt) {
    const double a = v * tt / radius;
    return Pose2{radius * std::sin(a), radius - radius * std::cos(a), a};
  };
  auto follower = [&](double tt, double psi, double lag) {
    const Pose2 p = leader(tt);
    const double l = 0.5 - lag;
    const double cx = p.x + l * std::cos(p.theta + psi), cy = p.y + l * std::sin(p.theta + psi);
    return Pose2{cx - d * std::cos(p.theta), cy - d * std::sin(p.theta), p.theta};
  };
  const double psis[3] = {0.0, 2 * kPi / 3, -2 * kPi / 3};
  RenderScene scene;
  scene.title = "three TurtleBot3 burgers (benchmark scene)";
  scene.time = t;
  for (int i = 0; i < 3; ++i) {
    auto pose_at = [&](double tt) { return i == 0 ? leader(tt) : follower(tt, psis[i], 0.05); };
    Body b;
    b.name = "r" + std::to_string(i + 1);
    b.pose = pose_at(t);
    b.colour = PaletteColour(i);
    b.shape = shape;
    b.reference_offset = i == 0 ? 0.0 : d;
    scene.bodies.push_back(b);
    Trail trail{b.name, b.colour, {}, 2.5f};
    for (double tt = 0.0; tt < t; tt += 0.05) trail.points.push_back({pose_at(tt).x, pose_at(tt).y});
    trail.points.push_back({b.pose.x, b.pose.y});
    scene.trails.push_back(std::move(trail));
    if (i > 0) {
      const Pose2 p = leader(t);
      scene.ghosts.push_back({b.name, b.colour,
                              {p.x + 0.5 * std::cos(p.theta + psis[i]), p.y + 0.5 * std::sin(p.theta + psis[i])}, 0.04});
      scene.sensors.push_back({b.name, b.colour,
                               {b.pose.x + d * std::cos(b.pose.theta), b.pose.y + d * std::sin(b.pose.theta), b.pose.theta},
                               1.2, 2.0});
    }
    scene.legend.push_back({LegendEntry::Symbol::kBody, b.colour,
                            b.name + (i == 0 ? ": leader (circle)" : ": l-psi to r1 (first_order, lyapunov)")});
  }
  scene.legend.push_back({LegendEntry::Symbol::kGhost, {0.25f, 0.25f, 0.25f, 1.0f}, "desired position of point C"});
  scene.legend.push_back({LegendEntry::Symbol::kTrail, {0.25f, 0.25f, 0.25f, 1.0f}, "path so far"});
  scene.legend.push_back({LegendEntry::Symbol::kSensor, {0.25f, 0.25f, 0.25f, 1.0f}, "sensor range and field of view"});
  scene.patches.push_back({0.6, -0.4, 1.4, 0.4, {0.70f, 0.80f, 0.90f, 1.0f}});
  scene.legend.push_back({LegendEntry::Symbol::kPatch, {0.70f, 0.80f, 0.90f, 1.0f}, "low-friction patch"});
  scene.obstacles.push_back({Obstacle::Kind::kCylinder, {-0.6, 1.2, 0.0}, 0.12, 0.2, 0.2, 0.25});
  return scene;
}

}  // namespace formation::render
