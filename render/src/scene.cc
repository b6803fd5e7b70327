#include "formation/render/scene.h"

#include <cmath>

#include "internal/scene_bounds.h"

namespace formation::render {

Colour PaletteColour(int index) {
  // Colour-blind-aware qualitative palette (Okabe-Ito order, then extras).
  static const Colour kPalette[] = {
      {0.000f, 0.447f, 0.698f, 1.0f},  // blue
      {0.835f, 0.369f, 0.000f, 1.0f},  // vermillion
      {0.000f, 0.620f, 0.451f, 1.0f},  // bluish green
      {0.800f, 0.475f, 0.655f, 1.0f},  // reddish purple
      {0.902f, 0.624f, 0.000f, 1.0f},  // orange
      {0.337f, 0.706f, 0.914f, 1.0f},  // sky blue
      {0.550f, 0.350f, 0.200f, 1.0f},  // brown
      {0.400f, 0.400f, 0.400f, 1.0f},  // grey
  };
  constexpr int n = static_cast<int>(sizeof kPalette / sizeof kPalette[0]);
  return kPalette[((index % n) + n) % n];
}

namespace {

// Surface area of a part's mesh (its origin is a rigid motion).
double Area(const MeshPart& part) {
  if (!part.mesh) return 0.0;
  const std::vector<float>& p = part.mesh->positions;
  const std::vector<std::uint32_t>& idx = part.mesh->indices;
  double area = 0.0;
  for (std::size_t k = 0; k + 2 < idx.size(); k += 3) {
    const Eigen::Vector3d a(p[3 * idx[k]], p[3 * idx[k] + 1], p[3 * idx[k] + 2]);
    const Eigen::Vector3d b(p[3 * idx[k + 1]], p[3 * idx[k + 1] + 1], p[3 * idx[k + 1] + 2]);
    const Eigen::Vector3d c(p[3 * idx[k + 2]], p[3 * idx[k + 2] + 1], p[3 * idx[k + 2] + 2]);
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

}  // namespace

float RoleTint(const std::vector<MeshPart>& parts) {
  // Untinted when the parts in the body colour are a fair share of the robot's surface.
  double body = 0.0, total = 0.0;
  for (const MeshPart& part : parts) {
    const double a = Area(part);
    total += a;
    if (part.use_body_colour) body += a;
  }
  return total > 0.0 && body < 0.25 * total ? kRoleTint : 0.0f;
}

std::vector<MeshPart> TintParts(const std::vector<MeshPart>& parts, const Colour& body, float amount) {
  if (amount <= 0.0f) return parts;
  auto mix = [&](float c, float b) { return c + (b - c) * amount; };
  std::vector<MeshPart> out = parts;
  for (MeshPart& p : out) {
    if (p.use_body_colour) continue;
    p.colour = {mix(p.colour.r, body.r), mix(p.colour.g, body.g), mix(p.colour.b, body.b), p.colour.a};
    if (p.mesh && !p.mesh->colours.empty()) {
      auto tinted = std::make_shared<TriangleMesh>(*p.mesh);
      for (std::size_t i = 0; i + 2 < tinted->colours.size(); i += 3) {
        tinted->colours[i] = mix(tinted->colours[i], body.r);
        tinted->colours[i + 1] = mix(tinted->colours[i + 1], body.g);
        tinted->colours[i + 2] = mix(tinted->colours[i + 2], body.b);
      }
      p.mesh = std::move(tinted);
    }
  }
  return out;
}

namespace internal {
namespace {

// Corners of each part's mesh bounds in the body frame.
template <typename F>
void ForEachPartCorner(const MeshShape& shape, F&& f) {
  for (const MeshPart& part : shape.parts) {
    if (!part.mesh || part.mesh->positions.empty()) continue;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo;
    const std::vector<float>& p = part.mesh->positions;
    for (std::size_t i = 0; i + 2 < p.size(); i += 3) {
      const Eigen::Vector3d v(p[i], p[i + 1], p[i + 2]);
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(), (c & 4) ? hi.z() : lo.z());
      f(part.origin * corner);
    }
  }
}

}  // namespace

double BodyRadius(const Body& body) {
  if (const auto* s = std::get_if<SimpleShape>(&body.shape)) return s->radius;
  double r = 0.0;
  ForEachPartCorner(std::get<MeshShape>(body.shape),
                    [&r](const Eigen::Vector3d& c) { r = std::max(r, std::hypot(c.x(), c.y())); });
  return r;
}

double BodyTop(const Body& body) {
  if (const auto* s = std::get_if<SimpleShape>(&body.shape)) return s->height > 0.0 ? s->height : 0.5 * s->radius;
  double top = 0.0;
  ForEachPartCorner(std::get<MeshShape>(body.shape), [&top](const Eigen::Vector3d& c) { top = std::max(top, c.z()); });
  return top;
}

double BodyBottom(const Body& body) {
  if (std::holds_alternative<SimpleShape>(body.shape)) return 0.0;
  double bottom = 0.0;
  ForEachPartCorner(std::get<MeshShape>(body.shape),
                    [&bottom](const Eigen::Vector3d& c) { bottom = std::min(bottom, c.z()); });
  return bottom;
}

Box2 SceneBounds(const RenderScene& scene, bool include_trails) {
  Box2 box;
  for (const Body& b : scene.bodies) box.Add(b.pose.x, b.pose.y, BodyRadius(b));
  for (const Ghost& g : scene.ghosts) box.Add(g.position.x, g.position.y, g.radius);
  for (const Obstacle& o : scene.obstacles)
    box.Add(o.pose.x, o.pose.y, o.kind == Obstacle::Kind::kCylinder ? o.radius : 0.5 * std::hypot(o.size_x, o.size_y));
  if (include_trails)
    for (const Trail& t : scene.trails)
      for (const Point2& p : t.points) box.Add(p.x, p.y);
  return box;
}

double SceneTop(const RenderScene& scene) {
  double top = 0.0;
  for (const Body& b : scene.bodies) top = std::max(top, BodyTop(b));
  for (const Obstacle& o : scene.obstacles) top = std::max(top, o.height);
  return top;
}

double HudTopInset(const RenderScene& scene, int height) {
  const double s = height / 720.0;
  double inset = 0.0;
  if (!scene.title.empty() || std::isfinite(scene.time)) inset = 70.0 * s;
  if (!scene.legend.empty()) inset = std::max(inset, (26.0 + 22.5 * static_cast<double>(scene.legend.size())) * s);
  return inset > 0.0 ? inset + 6.0 * s : 0.0;
}

}  // namespace internal
}  // namespace formation::render
