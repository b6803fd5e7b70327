// Cameras: a top-down orthographic view that fits the formation, and a
// perspective chase view behind a body. ComputeView turns a camera and a
// scene into the matrices the renderer uses (and tests check pixels with).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <variant>

#include "formation/render/scene.h"

namespace formation::render {

// An axis-aligned region of the ground.
struct Region {
  double x_min = -1.0, y_min = -1.0, x_max = 1.0, y_max = 1.0;
};

// Looks straight down. Without a fixed region it fits the bodies, ghosts and
// obstacles (and trails, when include_trails), plus a margin, below the
// title and legend panels, and grows the shorter side to the aspect ratio.
// A fixed region is centred in the whole image.
struct TopDownCamera {
  std::optional<Region> region;  // fixed view, centred, grown to the aspect ratio
  bool include_trails = true;
  double margin = 0.08;   // of the fitted span, on each side
  double min_span = 0.0;  // the fitted region is at least this wide and high
};

// Behind and above a body, looking over it towards the formation's centre.
struct ChaseCamera {
  std::string target;              // body name; empty: the first body
  std::optional<double> heading;   // look direction, rad; default: the target's heading
  double distance = 0.0;           // behind the target; 0: from the formation's size
  double height = 0.0;             // above the ground; 0: 0.6 * distance
  double fov_y = 0.8;              // vertical field of view, rad
};

using Camera = std::variant<TopDownCamera, ChaseCamera>;

struct View {
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d projection = Eigen::Matrix4d::Identity();
  int width = 0, height = 0;
  bool orthographic = true;
  Region region;                  // orthographic: the ground region shown
  double metres_per_pixel = 0.0;  // orthographic only
  Eigen::Vector3d eye = Eigen::Vector3d::Zero();
  Eigen::Vector3d look_at = Eigen::Vector3d::Zero();

  // Image pixel (x right, y down, pixel centres at +0.5) of a world point.
  Eigen::Vector2d ToPixel(const Eigen::Vector3d& world) const;
};

// Throws RenderError for a non-positive size or an empty region.
View ComputeView(const RenderScene& scene, const Camera& camera, int width, int height);

}  // namespace formation::render
