// Cameras: the top-down view fits what it must show at the image's aspect
// ratio; the chase view looks along the target's heading from behind.
#include "formation/render/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "formation/render/render_error.h"

namespace formation::render {
namespace {

RenderScene TwoBodies() {
  RenderScene s;
  s.bodies.push_back({"a", {0.0, 0.0, 0.0}, PaletteColour(0), SimpleShape{0.1, 0.05}, 0.0});
  s.bodies.push_back({"b", {4.0, 1.0, 0.0}, PaletteColour(1), SimpleShape{0.1, 0.05}, 0.0});
  return s;
}

bool InImage(const View& v, const Eigen::Vector2d& p) { return p.x() >= 0 && p.y() >= 0 && p.x() <= v.width && p.y() <= v.height; }

TEST(TopDownCamera, FitsTheBodiesWithAMarginAtTheImageAspect) {
  const RenderScene scene = TwoBodies();
  const View v = ComputeView(scene, TopDownCamera{}, 1280, 720);
  EXPECT_TRUE(v.orthographic);
  const double w = v.region.x_max - v.region.x_min, h = v.region.y_max - v.region.y_min;
  EXPECT_NEAR(w / h, 1280.0 / 720.0, 1e-9);
  EXPECT_NEAR(v.metres_per_pixel, w / 1280.0, 1e-12);
  // Both bodies, with their radius and the margin, are inside; the fit is tight in x.
  EXPECT_LT(v.region.x_min, -0.1);
  EXPECT_GT(v.region.x_max, 4.1);
  EXPECT_LT(w, 4.2 * 1.3);
  for (const Body& b : scene.bodies) EXPECT_TRUE(InImage(v, v.ToPixel({b.pose.x, b.pose.y, 0.0})));
  // +x is right, +y is up in the image.
  const Eigen::Vector2d a = v.ToPixel({0, 0, 0}), b = v.ToPixel({4, 1, 0});
  EXPECT_GT(b.x(), a.x());
  EXPECT_LT(b.y(), a.y());
}

TEST(TopDownCamera, IncludesTrailsOnlyWhenAsked) {
  RenderScene scene = TwoBodies();
  scene.trails.push_back({"a", PaletteColour(0), {{-10.0, 0.0}, {0.0, 0.0}}, 2.0f});
  TopDownCamera with, without;
  without.include_trails = false;
  EXPECT_LT(ComputeView(scene, with, 640, 360).region.x_min, -10.0);
  EXPECT_GT(ComputeView(scene, without, 640, 360).region.x_min, -1.0);
}

TEST(TopDownCamera, KeepsAMinimumSpanAndAFixedRegionCentred) {
  RenderScene one;
  one.bodies.push_back({"a", {3.0, -2.0, 0.0}, PaletteColour(0), SimpleShape{0.1, 0.05}, 0.0});
  TopDownCamera cam;
  cam.min_span = 2.0;
  const View v = ComputeView(one, cam, 640, 640);
  EXPECT_NEAR(v.region.x_max - v.region.x_min, 2.0, 1e-9);
  EXPECT_NEAR(0.5 * (v.region.x_min + v.region.x_max), 3.0, 1e-9);
  const Eigen::Vector2d centre = v.ToPixel({3.0, -2.0, 0.0});
  EXPECT_NEAR(centre.x(), 320.0, 1e-6);
  EXPECT_NEAR(centre.y(), 320.0, 1e-6);

  TopDownCamera fixed;
  fixed.region = Region{0.0, 0.0, 1.0, 1.0};
  const View f = ComputeView(one, fixed, 200, 100);  // grown to 2 x 1 about (0.5, 0.5)
  EXPECT_NEAR(f.region.x_min, -0.5, 1e-12);
  EXPECT_NEAR(f.region.x_max, 1.5, 1e-12);
  EXPECT_NEAR(f.region.y_min, 0.0, 1e-12);
  const Eigen::Vector2d corner = f.ToPixel({-0.5, 1.0, 0.0});
  EXPECT_NEAR(corner.x(), 0.0, 1e-9);
  EXPECT_NEAR(corner.y(), 0.0, 1e-9);
}

TEST(ChaseCamera, LooksAlongTheTargetHeadingFromBehindAndAbove) {
  RenderScene s;
  s.bodies.push_back({"lead", {1.0, 2.0, std::numbers::pi / 2}, PaletteColour(0), SimpleShape{0.1, 0.05}, 0.0});
  ChaseCamera cam;
  cam.target = "lead";
  const View v = ComputeView(s, cam, 1280, 720);
  EXPECT_FALSE(v.orthographic);
  EXPECT_NEAR(v.eye.x(), 1.0, 1e-9);
  EXPECT_LT(v.eye.y(), 2.0);  // behind: heading +y
  EXPECT_GT(v.eye.z(), 0.0);
  const Eigen::Vector2d look = v.ToPixel(v.look_at);
  EXPECT_NEAR(look.x(), 640.0, 1e-6);
  EXPECT_NEAR(look.y(), 360.0, 1e-6);
  // A point ahead of the target appears above one behind it.
  EXPECT_LT(v.ToPixel({1.0, 3.0, 0.0}).y(), v.ToPixel({1.0, 1.5, 0.0}).y());
  cam.heading = 0.0;  // an explicit look direction wins
  EXPECT_LT(ComputeView(s, cam, 1280, 720).eye.x(), 1.0);
}

TEST(Camera, BadInputIsAnError) {
  const RenderScene s = TwoBodies();
  EXPECT_THROW(ComputeView(s, TopDownCamera{}, 0, 720), RenderError);
  TopDownCamera empty;
  empty.region = Region{1.0, 0.0, 1.0, 1.0};
  EXPECT_THROW(ComputeView(s, empty, 640, 360), RenderError);
  ChaseCamera nobody;
  nobody.target = "nobody";
  EXPECT_THROW(ComputeView(s, nobody, 640, 360), RenderError);
}

}  // namespace
}  // namespace formation::render
