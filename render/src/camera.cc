#include "formation/render/camera.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "formation/render/render_error.h"
#include "internal/scene_bounds.h"

namespace formation::render {
namespace {

Eigen::Matrix4d Orthographic(double l, double r, double b, double t, double n, double f) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 0) = 2.0 / (r - l);
  m(1, 1) = 2.0 / (t - b);
  m(2, 2) = -2.0 / (f - n);
  m(0, 3) = -(r + l) / (r - l);
  m(1, 3) = -(t + b) / (t - b);
  m(2, 3) = -(f + n) / (f - n);
  return m;
}

Eigen::Matrix4d Perspective(double fov_y, double aspect, double n, double f) {
  const double k = 1.0 / std::tan(fov_y / 2.0);
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m(0, 0) = k / aspect;
  m(1, 1) = k;
  m(2, 2) = (f + n) / (n - f);
  m(2, 3) = 2.0 * f * n / (n - f);
  m(3, 2) = -1.0;
  return m;
}

Eigen::Matrix4d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d f = (target - eye).normalized();
  const Eigen::Vector3d s = f.cross(up).normalized();
  const Eigen::Vector3d u = s.cross(f);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = f.dot(eye);
  return m;
}

View TopDown(const RenderScene& scene, const TopDownCamera& cam, int width, int height) {
  Region r;
  if (cam.region) {
    r = *cam.region;
    if (!(r.x_max > r.x_min) || !(r.y_max > r.y_min)) throw RenderError("top-down camera: the region is empty");
  } else {
    const internal::Box2 box = internal::SceneBounds(scene, cam.include_trails);
    if (box.empty()) {
      r = Region{-1.0, -1.0, 1.0, 1.0};
    } else {
      r = Region{box.x_min, box.y_min, box.x_max, box.y_max};
    }
    const double span = std::max({r.x_max - r.x_min, r.y_max - r.y_min, cam.min_span, 1e-9});
    const double m = cam.margin * span;
    r.x_min -= m, r.x_max += m, r.y_min -= m, r.y_max += m;
    for (double* lo : {&r.x_min, &r.y_min}) {
      double* hi = lo == &r.x_min ? &r.x_max : &r.y_max;
      if (*hi - *lo < cam.min_span) {
        const double c = 0.5 * (*lo + *hi);
        *lo = c - 0.5 * cam.min_span;
        *hi = c + 0.5 * cam.min_span;
      }
    }
  }
  // A fitted view keeps its content below the title and legend panels.
  const double inset = cam.region ? 0.0 : std::min(internal::HudTopInset(scene, height), 0.4 * height);
  // Grow the shorter side to the aspect ratio (of the image below the inset), about the centre.
  const double aspect = static_cast<double>(width) / (height - inset);
  const double cx = 0.5 * (r.x_min + r.x_max), cy = 0.5 * (r.y_min + r.y_max);
  double sx = r.x_max - r.x_min, sy = r.y_max - r.y_min;
  if (sx / sy < aspect) sx = sy * aspect; else sy = sx / aspect;
  View v;
  v.width = width;
  v.height = height;
  v.orthographic = true;
  v.metres_per_pixel = sx / width;
  v.region = Region{cx - sx / 2, cy - sy / 2, cx + sx / 2, cy + sy / 2 + inset * v.metres_per_pixel};
  const double cy_view = 0.5 * (v.region.y_min + v.region.y_max);
  sy = v.region.y_max - v.region.y_min;
  const double top = internal::SceneTop(scene);
  const double z_eye = top + std::max(sx, sy);
  v.eye = Eigen::Vector3d(cx, cy_view, z_eye);
  v.look_at = Eigen::Vector3d(cx, cy_view, 0.0);
  v.view = Eigen::Matrix4d::Identity();
  v.view(0, 3) = -cx;
  v.view(1, 3) = -cy_view;
  v.view(2, 3) = -z_eye;
  v.projection = Orthographic(-sx / 2, sx / 2, -sy / 2, sy / 2, 0.0, 2.0 * z_eye + 1.0);
  return v;
}

View Chase(const RenderScene& scene, const ChaseCamera& cam, int width, int height) {
  View v;
  v.width = width;
  v.height = height;
  v.orthographic = false;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double heading = 0.0, radius = scene.bodies.empty() ? 0.1 : 0.0;
  const Body* target = nullptr;
  for (const Body& b : scene.bodies) {
    if (cam.target.empty() ? target == nullptr : b.name == cam.target) target = &b;
    centre += Eigen::Vector2d(b.pose.x, b.pose.y);
    radius = std::max(radius, internal::BodyRadius(b));
  }
  if (!cam.target.empty() && !target) throw RenderError("chase camera: no body named '" + cam.target + "'");
  double extent = 0.0;
  if (!scene.bodies.empty()) {
    centre /= static_cast<double>(scene.bodies.size());
    for (const Body& b : scene.bodies)
      extent = std::max(extent, (Eigen::Vector2d(b.pose.x, b.pose.y) - centre).norm() + internal::BodyRadius(b));
    heading = target->pose.theta;
  }
  if (cam.heading) heading = *cam.heading;
  const double distance = cam.distance > 0.0 ? cam.distance : std::max({2.6 * extent, 8.0 * radius, 1e-6});
  const double h = cam.height > 0.0 ? cam.height : 0.6 * distance;
  const Eigen::Vector2d dir(std::cos(heading), std::sin(heading));
  const Eigen::Vector2d look = centre + 0.25 * extent * dir;
  v.look_at = Eigen::Vector3d(look.x(), look.y(), 0.0);
  v.eye = Eigen::Vector3d(centre.x() - distance * dir.x(), centre.y() - distance * dir.y(), h);
  v.view = LookAt(v.eye, v.look_at, Eigen::Vector3d::UnitZ());
  const double range = (v.eye - v.look_at).norm();
  v.projection = Perspective(cam.fov_y, static_cast<double>(width) / height, 0.02 * range, 200.0 * range);
  return v;
}

}  // namespace

Eigen::Vector2d View::ToPixel(const Eigen::Vector3d& world) const {
  const Eigen::Vector4d clip = projection * view * world.homogeneous();
  const double nx = clip.x() / clip.w(), ny = clip.y() / clip.w();
  return {(nx * 0.5 + 0.5) * width, (0.5 - ny * 0.5) * height};
}

View ComputeView(const RenderScene& scene, const Camera& camera, int width, int height) {
  if (width <= 0 || height <= 0) throw RenderError("camera: the image size must be positive");
  if (const auto* top = std::get_if<TopDownCamera>(&camera)) return TopDown(scene, *top, width, height);
  return Chase(scene, std::get<ChaseCamera>(camera), width, height);
}

}  // namespace formation::render
