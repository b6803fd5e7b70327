// The renderer's state and the parts that draw a frame, shared by the files
// it is split into along its seams: the GL context (gl_context.h), GL objects
// (renderer_setup.cc), the scene (scene_drawing.cc), text and compositing
// (text_compositing.cc) and frame readback (frame_readback.cc).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "formation/render/offscreen_renderer.h"
#include "internal/gl_api.h"
#include "internal/gl_context.h"
#include "internal/text.h"

namespace formation::render {
namespace internal {

inline std::string Hex(unsigned value) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%x", value);
  return b;
}
using Mat4 = Eigen::Matrix4f;
using Vec3 = Eigen::Vector3f;

constexpr double kPi = std::numbers::pi;

inline const Colour kSky{0.86f, 0.89f, 0.93f, 1.0f};
inline const Colour kInk{0.10f, 0.10f, 0.12f, 1.0f};
inline const Colour kWhite{1.0f, 1.0f, 1.0f, 1.0f};

// ---- Geometry builders (CPU side, uploaded once) -------------------------

struct Range {
  GLint first = 0;
  GLsizei count = 0;
};

// Surface vertices: position, normal.
struct SurfaceBuilder {
  std::vector<float> v;
  GLint size() const { return static_cast<GLint>(v.size() / 6); }
  void Vertex(const Vec3& p, const Vec3& n) { v.insert(v.end(), {p.x(), p.y(), p.z(), n.x(), n.y(), n.z()}); }
  void Tri(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& n) {
    Vertex(a, n), Vertex(b, n), Vertex(c, n);
  }
  void Quad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, const Vec3& n) {
    Tri(a, b, c, n), Tri(a, c, d, n);
  }
};

// Line vertices: endpoints a, b and the corner (end, side); six per segment.
struct LineBuilder {
  std::vector<float> v;
  GLint size() const { return static_cast<GLint>(v.size() / 8); }
  void Segment(const Vec3& a, const Vec3& b) {
    static const float corners[6][2] = {{0, -1}, {0, 1}, {1, 1}, {0, -1}, {1, 1}, {1, -1}};
    for (const auto& c : corners) v.insert(v.end(), {a.x(), a.y(), a.z(), b.x(), b.y(), b.z(), c[0], c[1]});
  }
};

inline Vec3 OnCircle(double a, double r = 1.0, double z = 0.0) {
  return Vec3(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)), static_cast<float>(z));
}

inline double NiceStep(double target) {
  if (!(target > 0.0) || !std::isfinite(target)) return 1.0;
  const double e = std::pow(10.0, std::floor(std::log10(target)));
  const double f = target / e;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * e;
}

inline Colour Mix(const Colour& a, const Colour& b, float t) {
  return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t, a.a + (b.a - a.a) * t};
}
inline Colour WithAlpha(Colour c, float a) {
  c.a = a;
  return c;
}

inline Mat4 PoseMatrix(const Pose2& pose, double z = 0.0) {
  Mat4 m = Mat4::Identity();
  const float c = static_cast<float>(std::cos(pose.theta)), s = static_cast<float>(std::sin(pose.theta));
  m(0, 0) = c, m(0, 1) = -s, m(1, 0) = s, m(1, 1) = c;
  m(0, 3) = static_cast<float>(pose.x), m(1, 3) = static_cast<float>(pose.y), m(2, 3) = static_cast<float>(z);
  return m;
}
inline Mat4 Scale(double sx, double sy, double sz) {
  Mat4 m = Mat4::Identity();
  m(0, 0) = static_cast<float>(sx), m(1, 1) = static_cast<float>(sy), m(2, 2) = static_cast<float>(sz);
  return m;
}
inline Mat4 Translate(double x, double y, double z) {
  Mat4 m = Mat4::Identity();
  m(0, 3) = static_cast<float>(x), m(1, 3) = static_cast<float>(y), m(2, 3) = static_cast<float>(z);
  return m;
}

// ---- GL objects ----------------------------------------------------------

struct Program {
  GLuint id = 0;
  std::map<std::string, GLint> uniforms;
};

// A mesh on the GPU at levels of detail: the mesh as given, then simplified
// to about a third of the triangles at each step, so small robots on screen
// cost few triangles.
struct MeshLod {
  GLuint vao = 0, vbo = 0, ebo = 0;
  GLsizei index_count = 0;
};
struct MeshGpu {
  std::vector<MeshLod> lods;  // finest first
  bool has_colours = false;
  std::shared_ptr<const TriangleMesh> keep;  // the key stays valid while cached
  GLsizei triangles(std::size_t lod) const { return lods[lod].index_count / 3; }
};

struct TrailGpu {
  GLuint vao = 0, vbo = 0;
  std::size_t capacity = 0;   // segments the buffer holds
  std::size_t committed = 0;  // points whose segments to their predecessor are uploaded
  Point2 first, last;         // points[0] and points[committed - 1] when uploaded
  bool seen = false;          // used in the current frame
};

struct FanGpu {
  Range fill, outline;
};


// A flat screen rectangle in pixels (y down) for the overlay shader.
inline void HudQuad(std::vector<float>& v, float x0, float y0, float x1, float y1, const Colour& c) {
  const float q[6][2] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y0}, {x1, y1}, {x0, y1}};
  for (const auto& p : q) v.insert(v.end(), {p[0], p[1], -1.0f, -1.0f, c.r, c.g, c.b, c.a});
}

}  // namespace internal

using internal::GlApi, internal::Mat4, internal::Vec3, internal::Range, internal::SurfaceBuilder,
    internal::LineBuilder, internal::Program, internal::MeshGpu, internal::MeshLod, internal::TrailGpu,
    internal::FanGpu;

struct OffscreenRenderer::Impl {
  RendererOptions options;
  std::unique_ptr<internal::GlContext> context;
  const GlApi* gl = nullptr;  // the context's functions
  int samples = 0;
  std::string renderer_name;
  long long triangles = 0;

  GLuint fbo_ms = 0, rb_colour_ms = 0, rb_depth_ms = 0;
  GLuint fbo_resolve = 0, rb_colour_resolve = 0, rb_depth_resolve = 0;
  GLuint fbo_bodies = 0, tex_bodies = 0;  // the resolved bodies layer (premultiplied), when multisampling
  std::vector<unsigned char> readback;

  Program surface, line, overlay, composite;

  // Static unit shapes.
  GLuint shapes_vao = 0, shapes_vbo = 0;
  Range cylinder_side, disc, box, quad, arrow;
  GLuint lines_vao = 0, lines_vbo = 0;
  Range circle_outline, cross, square_outline, grid;
  static constexpr int kGridHalf = 60;  // the unit grid spans [-kGridHalf, kGridHalf] cells
  // Sensor fans per field of view (surface and line vertices in growing buffers).
  GLuint fans_vao = 0, fans_vbo = 0, fan_lines_vao = 0, fan_lines_vbo = 0;
  SurfaceBuilder fan_surfaces;
  LineBuilder fan_lines;
  std::map<long long, FanGpu> fans;

  std::unordered_map<const TriangleMesh*, MeshGpu> meshes;
  std::unordered_map<std::string, TrailGpu> trails;
  GLuint tips_vao = 0, tips_vbo = 0;
  GLuint overlay_vao = 0, overlay_vbo = 0;

  std::optional<internal::FontAtlas> font_small, font_large;
  GLuint tex_small = 0, tex_large = 0, tex_blank = 0;

  Mat4 view_proj = Mat4::Identity();
  View view;
  float fade_start = 1e30f, fade_end = 2e30f;  // lines fade with distance from the eye (the grid only)
  Vec3 light = Vec3(0.35f, 0.45f, 1.0f).normalized();  // towards the light
  float near_w = 0.0f;  // w of the near plane (perspective), where lines are clipped

  // GL objects (renderer_setup.cc).
  void CreateFramebuffers();
  void CreatePrograms();
  void CreateShapes();
  void Destroy();  // every GL object, then the context

  GLuint Compile(GLenum type, const char* source, const char* name);
  Program Link(const char* vs, const char* fs, const char* name, std::initializer_list<const char*> uniforms);
  GLint U(const Program& p, const char* name) const { return p.uniforms.at(name); }
  GLuint MakeVao(GLuint vbo, std::initializer_list<std::pair<int, int>> attributes, int stride_floats);

  // Scene drawing (scene_drawing.cc): the ground layer, then bodies and obstacles.
  void UseSurface(const Mat4& model, const Colour& colour, bool lit, bool vertex_colour = false);
  void DrawShape(const Range& r, const Mat4& model, const Colour& colour, bool lit);
  void UseLine(const Mat4& model, const Colour& colour, float width_px);
  void DrawLines(GLuint vao, const Range& r, const Mat4& model, const Colour& colour, float width_px);
  const FanGpu& Fan(double fov);
  const MeshGpu& Mesh(const std::shared_ptr<const TriangleMesh>& mesh);

  void DrawGround(const RenderScene& scene);
  void DrawOverlays(const RenderScene& scene);
  void DrawTrails(const RenderScene& scene);
  void DrawGhosts(const RenderScene& scene);
  void DrawBodies(const RenderScene& scene);
  // Radius in pixels of a body of `radius` at `pose` (its centre's depth in perspective).
  double PixelRadius(const Pose2& pose, double radius) const;
  // Where bodies and obstacles are on screen: disjoint rectangles, GL pixel coordinates.
  struct Rect {
    int x0, y0, x1, y1;
  };
  std::vector<Rect> BodyRects(const RenderScene& scene) const;
  void DrawBodiesMultisampled(const RenderScene& scene);

  // Text and compositing (text_compositing.cc).
  void CreateText();
  // Resolves the multisampled bodies in `rects` and composites them over the ground layer.
  void CompositeBodies(const std::vector<Rect>& rects);
  void DrawHud(const RenderScene& scene);
  void DrawScreenQuads(const std::vector<float>& vertices);  // overlay vertices, flat colour

  // Frame readback (frame_readback.cc): the finished frame into `out`, rows top to bottom.
  void ReadFrame(Image& out);
};

}  // namespace formation::render
