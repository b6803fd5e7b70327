// Extents of what a scene holds, for fitting cameras and scaling markers.
#pragma once

#include <algorithm>
#include <limits>

#include "formation/render/scene.h"

namespace formation::render::internal {

struct Box2 {
  double x_min = std::numeric_limits<double>::infinity(), y_min = std::numeric_limits<double>::infinity();
  double x_max = -std::numeric_limits<double>::infinity(), y_max = -std::numeric_limits<double>::infinity();
  bool empty() const { return !(x_max >= x_min); }
  void Add(double x, double y, double r = 0.0) {
    x_min = std::min(x_min, x - r), x_max = std::max(x_max, x + r);
    y_min = std::min(y_min, y - r), y_max = std::max(y_max, y + r);
  }
};

// Radius of the body's footprint about its axle centre.
double BodyRadius(const Body& body);
// Height of the body's top above the ground, and of its lowest point (<= 0 when it dips below).
double BodyTop(const Body& body);
double BodyBottom(const Body& body);
// Bodies, ghosts and obstacles (and trails when asked); patches may be large and are left out.
Box2 SceneBounds(const RenderScene& scene, bool include_trails);
// The highest point of any body or obstacle.
double SceneTop(const RenderScene& scene);
// Pixels at the top of an image `height` high that the title and legend
// panels cover (the renderer's layout: 15 and 22 pixel fonts at 720p).
double HudTopInset(const RenderScene& scene, int height);

}  // namespace formation::render::internal
