// The off-screen renderer draws what the scene says where the camera puts
// it: a robot's colour at its pose and the ground elsewhere, its heading, its
// trail, a mesh robot from an STL, anti-aliased edges, text; and a machine
// without OSMesa gets an error that says so.
#include "formation/render/offscreen_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <numbers>

#include "formation/render/mesh_loader.h"
#include "formation/render/render_error.h"
#include "formation/render/robot_visuals.h"

// Under LeakSanitizer, Mesa's own leak is suppressed by the render library
// (offscreen_renderer.cc), for every program that renders.

namespace formation::render {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kW = 640, kH = 360;
// 4 m x 2.25 m at 640 x 360: 160 pixels per metre, the origin at the centre.
const Region kRegion{-2.0, -1.125, 2.0, 1.125};

Rgb ToRgb(const Colour& c) {
  auto u = [](float v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); };
  return {u(c.r), u(c.g), u(c.b)};
}

int Distance(const Rgb& a, const Rgb& b) {
  return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)});
}

// The pixel a world point falls in.
Rgb PixelAt(const Image& image, const View& view, double x, double y, double z = 0.0) {
  const Eigen::Vector2d p = view.ToPixel({x, y, z});
  return image.At(static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y())));
}

RenderScene Bare() {
  RenderScene s;
  s.ground.grid = false;
  s.scale_bar = false;
  return s;
}

TopDownCamera Fixed() {
  TopDownCamera c;
  c.region = kRegion;
  return c;
}

class Renderer : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    RendererOptions o;
    o.width = kW;
    o.height = kH;
    renderer_ = std::make_unique<OffscreenRenderer>(o);
  }
  static void TearDownTestSuite() { renderer_.reset(); }
  static std::unique_ptr<OffscreenRenderer> renderer_;
};
std::unique_ptr<OffscreenRenderer> Renderer::renderer_;

const Colour kRed{0.8f, 0.1f, 0.1f, 1.0f};
const Colour kBlue{0.1f, 0.2f, 0.9f, 1.0f};

TEST_F(Renderer, RobotColourAtItsPoseAndTheGroundElsewhere) {
  RenderScene scene = Bare();
  const double r = 0.2;
  scene.bodies.push_back({"r1", {0.5, -0.3, 0.0}, kRed, SimpleShape{r, 0.1}, 0.0});
  const Image image = renderer_->Render(scene, Fixed());
  ASSERT_EQ(image.width, kW);
  ASSERT_EQ(image.height, kH);
  const View view = ComputeView(scene, Fixed(), kW, kH);
  EXPECT_NEAR(view.metres_per_pixel, 1.0 / 160.0, 1e-12);

  // Beside the heading arrow, on the top face: the robot's colour exactly
  // (upward faces are lit to their own colour).
  EXPECT_LE(Distance(PixelAt(image, view, 0.5, -0.3 + 0.7 * r), ToRgb(kRed)), 2);
  EXPECT_LE(Distance(PixelAt(image, view, 0.5 - 0.75 * r, -0.3), ToRgb(kRed)), 2);
  // Away from it: the ground.
  const Rgb ground = ToRgb(scene.ground.colour);
  for (const auto& [x, y] : {std::pair{-1.5, 0.8}, {1.8, 1.0}, {0.5, 0.3}, {-0.5, -0.3}, {0.5 + 1.5 * r, -0.3}})
    EXPECT_LE(Distance(PixelAt(image, view, x, y), ground), 1) << x << ", " << y;

  // Every pixel of the robot's colour is within its disc.
  const Eigen::Vector2d c = view.ToPixel({0.5, -0.3, 0.0});
  int inside = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      if (Distance(image.At(x, y), ToRgb(kRed)) <= 8) {
        ++inside;
        EXPECT_LE(std::hypot(x + 0.5 - c.x(), y + 0.5 - c.y()), r * 160.0 + 1.0) << x << ", " << y;
      }
  // The disc less the arrow and the rim: most of pi r^2.
  EXPECT_GT(inside, static_cast<int>(0.6 * kPi * std::pow(r * 160.0, 2)));
}

TEST_F(Renderer, TheArrowPointsAlongTheHeading) {
  RenderScene scene = Bare();
  const double r = 0.25;
  scene.bodies.push_back({"r1", {0.0, 0.0, kPi / 2}, kRed, SimpleShape{r, 0.1}, 0.0});
  const Image image = renderer_->Render(scene, Fixed());
  const View view = ComputeView(scene, Fixed(), kW, kH);
  // Heading +y: light arrow ahead (up the image), body colour behind it.
  const Rgb ahead = PixelAt(image, view, 0.0, 0.5 * r), behind = PixelAt(image, view, 0.0, -0.7 * r);
  EXPECT_GT(ahead.g, 150);  // mixed towards white
  EXPECT_LE(Distance(behind, ToRgb(kRed)), 2);
  // The body's side (x) is body colour at both +-x: the arrow is not there.
  EXPECT_LE(Distance(PixelAt(image, view, 0.7 * r, 0.0), ToRgb(kRed)), 2);
  EXPECT_LE(Distance(PixelAt(image, view, -0.7 * r, 0.0), ToRgb(kRed)), 2);
}

TEST_F(Renderer, ATrailIsDrawnWhereTheRobotWent) {
  RenderScene scene = Bare();
  Trail trail{"r1", kBlue, {}, 6.0f};  // widths are 720p pixels: 3 pixels here
  for (int i = 0; i <= 50; ++i) trail.points.push_back({-1.5 + 2.5 * i / 50.0, -0.5 + 0.5 * i / 50.0});
  scene.trails.push_back(trail);
  scene.bodies.push_back({"r1", {1.0, 0.0, std::atan2(0.5, 2.5)}, kRed, SimpleShape{0.1, 0.05}, 0.0});
  const Image image = renderer_->Render(scene, Fixed());
  const View view = ComputeView(scene, Fixed(), kW, kH);
  // Along the path: the trail's colour; beside it (10 pixels off): the ground.
  for (double s : {0.05, 0.25, 0.5, 0.75}) {
    const double x = -1.5 + 2.5 * s, y = -0.5 + 0.5 * s;
    EXPECT_LE(Distance(PixelAt(image, view, x, y), ToRgb(kBlue)), 25) << "s = " << s;
    EXPECT_LE(Distance(PixelAt(image, view, x, y + 10.0 / 160.0), ToRgb(scene.ground.colour)), 1) << "s = " << s;
  }
  // Not before the start or after the robot.
  EXPECT_LE(Distance(PixelAt(image, view, -1.7, -0.54), ToRgb(scene.ground.colour)), 1);
  EXPECT_LE(Distance(PixelAt(image, view, 1.4, 0.08), ToRgb(scene.ground.colour)), 1);
}

TEST_F(Renderer, AGrowingTrailUploadsOnlyItsNewPointsAndLooksTheSame) {
  auto scene_with = [](int n) {
    RenderScene s = Bare();
    Trail trail{"r1", kBlue, {}, 2.5f};
    for (int i = 0; i < n; ++i) trail.points.push_back({-1.8 + 0.05 * i, 0.6 * std::sin(0.1 * i)});
    s.trails.push_back(trail);
    return s;
  };
  // Frames with a growing trail through the cached buffer, then a restart.
  Image incremental;
  for (int n : {2, 10, 11, 40, 300}) renderer_->Render(scene_with(n), Fixed(), incremental);
  RendererOptions o;
  o.width = kW;
  o.height = kH;
  OffscreenRenderer fresh(o);
  EXPECT_EQ(fresh.Render(scene_with(300), Fixed()).rgb, incremental.rgb);
  renderer_->Render(scene_with(7), Fixed(), incremental);  // shorter: starts again
  EXPECT_EQ(fresh.Render(scene_with(7), Fixed()).rgb, incremental.rgb);
}

TEST_F(Renderer, AMeshRobotFromAnStlRenders) {
  const std::string dir = FindTurtlebot3Dir();
  if (dir.empty()) GTEST_SKIP() << "TurtleBot3 meshes not found (set FORMATION_TURTLEBOT3_DIR)";
  MeshLoadOptions load;
  load.scale = 0.001;
  MeshPart part;
  part.mesh = std::make_shared<const TriangleMesh>(LoadMeshFile(dir + "/meshes/bases/burger_base.stl", load));
  part.origin.translation() = Eigen::Vector3d(-0.032, 0.0, 0.010);  // as turtlebot3_burger.urdf places it
  part.colour = kRed;
  RenderScene scene = Bare();
  scene.bodies.push_back({"burger", {0.0, 0.0, 0.0}, kBlue, MeshShape{{part}}, 0.0});
  TopDownCamera camera;
  camera.region = Region{-0.2, -0.1125, 0.2, 0.1125};  // 1600 pixels per metre
  const Image image = renderer_->Render(scene, camera);
  const View view = ComputeView(scene, camera, kW, kH);
  auto reddish = [](const Rgb& p) { return p.r > 90 && p.r > 2 * p.g && p.r > 2 * p.b; };
  // The burger's plates cover most of its 0.14 m square footprint, and
  // nothing red is drawn outside it.
  int in_box = 0, box = 0, outside = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const double wx = view.region.x_min + (x + 0.5) * view.metres_per_pixel;
      const double wy = view.region.y_max - (y + 0.5) * view.metres_per_pixel;
      const bool inside = std::abs(wx + 0.032) < 0.06 && std::abs(wy) < 0.06;
      const bool near = std::abs(wx + 0.032) < 0.085 && std::abs(wy) < 0.085;
      if (inside) {
        ++box;
        in_box += reddish(image.At(x, y));
      } else if (!near) {
        outside += reddish(image.At(x, y));
      }
    }
  EXPECT_GT(in_box, box / 2);
  EXPECT_EQ(outside, 0);
  // The same robot seen by the chase camera is in the middle of the picture.
  const Image chase = renderer_->Render(scene, ChaseCamera{});
  int central = 0;
  for (int y = kH / 4; y < 3 * kH / 4; ++y)
    for (int x = kW / 4; x < 3 * kW / 4; ++x) central += reddish(chase.At(x, y));
  EXPECT_GT(central, 2000);
}

// The same scene a thousand times larger looks the same: cameras, grid
// spacing and line clipping at the near plane do not depend on the units
// (the paper's worlds are in hundreds of units, the TurtleBot3 worlds in metres).
TEST_F(Renderer, AChaseViewLooksTheSameInAnyUnits) {
  auto scene_at = [](double k) {
    RenderScene s;
    s.scale_bar = false;
    s.bodies.push_back({"a", {0.0, 0.3 * k, 0.4}, kRed, SimpleShape{0.1 * k, 0.05 * k}, 0.0});
    s.bodies.push_back({"b", {-1.0 * k, -1.5 * k, 0.4}, kBlue, SimpleShape{0.1 * k, 0.05 * k}, 0.0});
    s.trails.push_back({"b", kBlue, {{-4.0 * k, -1.5 * k}, {-1.0 * k, -1.5 * k}}, 2.5f});
    return s;
  };
  ChaseCamera camera;
  camera.target = "a";
  const Image metres = renderer_->Render(scene_at(1.0), camera);
  const Image kilo = renderer_->Render(scene_at(1000.0), camera);
  int differ = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) differ += Distance(metres.At(x, y), kilo.At(x, y)) > 40;
  EXPECT_LT(differ, kW * kH / 200);
  // Grid lines that run along the view (from behind the eye) cross most rows
  // of the lower half a few times; lines across the view fill single rows.
  const Rgb ground = ToRgb(Ground{}.colour);
  int crossed = 0;
  for (int y = kH / 2; y < kH; ++y) {
    int n = 0;
    for (int x = 0; x < kW; ++x) n += Distance(kilo.At(x, y), ground) > 6 && kilo.At(x, y).r > 150;
    crossed += n > 0 && n < kW / 4;
  }
  EXPECT_GT(crossed, kH / 4);
}

// Edges of shapes blend with what is behind them only with multisampling.
TEST_F(Renderer, EdgesAreAntiAliasedWithMultisampling) {
  RenderScene scene = Bare();
  Obstacle box;
  box.kind = Obstacle::Kind::kBox;
  box.pose = {0.0, 0.0, 0.5};
  box.size_x = box.size_y = 1.0;
  box.colour = {0.2f, 0.2f, 0.2f, 1.0f};
  scene.obstacles.push_back(box);
  auto mixed_pixels = [&](int samples) {
    RendererOptions o;
    o.width = kW;
    o.height = kH;
    o.samples = samples;
    OffscreenRenderer r(o);
    const Image image = r.Render(scene, Fixed());
    const Rgb ground = ToRgb(scene.ground.colour), top = ToRgb(box.colour);
    int mixed = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) mixed += Distance(image.At(x, y), ground) > 2 && Distance(image.At(x, y), top) > 2;
    return std::pair{mixed, r.samples()};
  };
  const auto [aliased, none] = mixed_pixels(0);
  const auto [smooth, four] = mixed_pixels(4);
  EXPECT_EQ(none, 0);
  EXPECT_EQ(four, 4);
  EXPECT_EQ(aliased, 0);
  EXPECT_GT(smooth, 250);  // the square's perimeter is about 4 x 160 pixels
}

TEST_F(Renderer, TheDefaultFrameIs720pWithATimeStampAndLegend) {
  OffscreenRenderer r;  // defaults
  EXPECT_EQ(r.width(), 1280);
  EXPECT_EQ(r.height(), 720);
  EXPECT_EQ(r.samples(), 4);
  if (!r.has_text()) GTEST_SKIP() << "no font installed (fonts-dejavu-core)";
  RenderScene scene = Bare();
  scene.bodies.push_back({"r1", {0.0, 0.0, 0.0}, kRed, SimpleShape{0.1, 0.05}, 0.0});
  const Image plain = r.Render(scene, TopDownCamera{});
  scene.time = 12.5;
  scene.legend.push_back({LegendEntry::Symbol::kBody, kRed, "r1: leader"});
  const Image labelled = r.Render(scene, TopDownCamera{});
  // Dark text pixels appear in the top-left (time) and top-right (legend) corners.
  auto dark_in = [](const Image& im, int x0, int x1) {
    int n = 0;
    for (int y = 0; y < 80; ++y)
      for (int x = x0; x < x1; ++x) n += im.At(x, y).r < 90 && im.At(x, y).g < 90;
    return n;
  };
  EXPECT_EQ(dark_in(plain, 0, 300), 0);
  EXPECT_GT(dark_in(labelled, 0, 300), 100);
  EXPECT_GT(dark_in(labelled, 1000, 1280), 50);
}

TEST(RendererSetup, MissingOsMesaIsAClearError) {
  RendererOptions o;
  o.osmesa_library = "/nonexistent/libOSMesa.so.8";
  try {
    OffscreenRenderer r(o);
    FAIL() << "expected a RenderError";
  } catch (const RenderError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("OSMesa"), std::string::npos) << what;
    EXPECT_NE(what.find("libosmesa6"), std::string::npos) << what;
  }
}

TEST(RendererSetup, ABadSizeIsRejected) {
  RendererOptions o;
  o.width = 0;
  EXPECT_THROW(OffscreenRenderer{o}, RenderError);
}

}  // namespace
}  // namespace formation::render

namespace formation::render {
namespace {

TEST(RendererBackends, AMissingEglIsAClearErrorAndAutoPrefersOsMesa) {
  if (!GlBackendBuilt(GlBackend::kOsMesa) || !GlBackendBuilt(GlBackend::kEgl))
    GTEST_SKIP() << "this build lacks a GL backend (FORMATION_GL_OSMESA, FORMATION_GL_EGL)";
  RendererOptions o;
  o.width = 64;
  o.height = 64;
  o.backend = GlBackend::kEgl;
  o.egl_library = "/nonexistent/libEGL.so.1";
  try {
    OffscreenRenderer r(o);
    FAIL() << "expected a RenderError";
  } catch (const RenderError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("EGL"), std::string::npos) << what;
    EXPECT_NE(what.find("libegl1"), std::string::npos) << what;
    EXPECT_NE(what.find("--gl osmesa"), std::string::npos) << what;
  }
  o.egl_library.clear();
  o.backend = GlBackend::kAuto;
  unsetenv("FORMATION_GL");
  unsetenv("FORMATION_OSMESA");
  EXPECT_EQ(OffscreenRenderer(o).backend(), GlBackend::kOsMesa);  // Debian 12: OSMesa is there
  setenv("FORMATION_GL", "egl", 1);
  EXPECT_EQ(OffscreenRenderer(o).backend(), GlBackend::kEgl);
  unsetenv("FORMATION_GL");
  EXPECT_EQ(ParseGlBackend("egl"), GlBackend::kEgl);
  EXPECT_STREQ(GlBackendName(GlBackend::kOsMesa), "osmesa");
  EXPECT_THROW(ParseGlBackend("vulkan"), RenderError);
}

// The same frames through OSMesa and through EGL (surfaceless, llvmpipe):
// the same pictures, pixel by pixel, within a small tolerance.
struct Difference {
  int max = 0;             // largest channel difference
  double over_2 = 0.0;     // fraction of pixels differing by more than 2 in a channel
};
Difference Compare(const Image& a, const Image& b) {
  Difference d;
  long long over = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const int k = Distance(a.At(x, y), b.At(x, y));
      d.max = std::max(d.max, k);
      over += k > 2;
    }
  d.over_2 = static_cast<double>(over) / (static_cast<double>(a.width) * a.height);
  return d;
}

TEST(RendererBackends, OsMesaAndEglGiveTheSameFrame) {
  if (!GlBackendBuilt(GlBackend::kOsMesa) || !GlBackendBuilt(GlBackend::kEgl))
    GTEST_SKIP() << "this build lacks a GL backend (FORMATION_GL_OSMESA, FORMATION_GL_EGL)";
  RendererOptions o;
  o.width = kW;
  o.height = kH;
  o.backend = GlBackend::kOsMesa;
  OffscreenRenderer osmesa(o);
  o.backend = GlBackend::kEgl;
  OffscreenRenderer egl(o);
  EXPECT_EQ(osmesa.backend(), GlBackend::kOsMesa);
  EXPECT_EQ(egl.backend(), GlBackend::kEgl);
  EXPECT_EQ(egl.samples(), osmesa.samples());
  std::printf("OSMesa: %s; EGL: %s\n", osmesa.gl_renderer().c_str(), egl.gl_renderer().c_str());
  BodyShape shape = SimpleShape{0.09, 0.05};
  if (const std::string dir = FindTurtlebot3Dir(); !dir.empty()) shape = MeshShape{Turtlebot3BurgerVisual(dir)};
  for (double t : {3.0, 11.0}) {
    const RenderScene scene = ThreeRobotScene(shape, t);
    for (const Camera& camera : {Camera{TopDownCamera{}}, Camera{ChaseCamera{}}}) {
      const Image a = osmesa.Render(scene, camera), b = egl.Render(scene, camera);
      const Difference d = Compare(a, b);
      std::printf("t = %g, %s: max difference %d, %.4f %% of pixels over 2\n", t,
                  std::holds_alternative<TopDownCamera>(camera) ? "top-down" : "chase", d.max, 100.0 * d.over_2);
      EXPECT_LE(d.max, 8);
      EXPECT_LE(d.over_2, 1e-3);
    }
  }
}

// A build with one backend says so when asked for the other, and auto uses the one it has.
TEST(RendererBackends, ABuildWithOneBackendUsesIt) {
  const bool osmesa = GlBackendBuilt(GlBackend::kOsMesa), egl = GlBackendBuilt(GlBackend::kEgl);
  ASSERT_TRUE(osmesa || egl);
  EXPECT_TRUE(GlBackendBuilt(GlBackend::kAuto));
  if (osmesa && egl) GTEST_SKIP() << "both backends are built";
  RendererOptions o;
  o.width = 64;
  o.height = 64;
  o.backend = osmesa ? GlBackend::kEgl : GlBackend::kOsMesa;
  try {
    OffscreenRenderer r(o);
    FAIL() << "expected a RenderError";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("this build has no"), std::string::npos) << e.what();
  }
  unsetenv("FORMATION_GL");
  o.backend = GlBackend::kAuto;
  EXPECT_EQ(OffscreenRenderer(o).backend(), osmesa ? GlBackend::kOsMesa : GlBackend::kEgl);
}

}  // namespace
}  // namespace formation::render
