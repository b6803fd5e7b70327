#include "formation/render/offscreen_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <numbers>
#include <optional>
#include <unordered_map>

#include "formation/render/mesh_loader.h"
#include "formation/render/render_error.h"
#include "internal/gl_api.h"
#include "internal/scene_bounds.h"
#include "internal/text.h"

namespace formation::render {
namespace {

using internal::GlApi;

std::string Hex(unsigned value) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%x", value);
  return b;
}
using Mat4 = Eigen::Matrix4f;
using Vec3 = Eigen::Vector3f;

constexpr double kPi = std::numbers::pi;

// ---- Shaders (GLSL 3.30 core) -------------------------------------------

// Lit or flat surfaces: unit shapes, meshes, overlay fills on the ground.
constexpr const char* kSurfaceVs = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_colour;
uniform mat4 u_model;
uniform mat4 u_view_proj;
uniform mat3 u_normal_matrix;
out vec3 v_normal;
out vec3 v_colour;
void main() {
  gl_Position = u_view_proj * u_model * vec4(a_pos, 1.0);
  v_normal = u_normal_matrix * a_normal;
  v_colour = a_colour;
})";
// Lambert with an ambient floor, scaled so an upward face shows its colour
// exactly (top-down views read true colours); two-sided.
constexpr const char* kSurfaceFs = R"(#version 330 core
in vec3 v_normal;
in vec3 v_colour;
uniform vec4 u_colour;
uniform int u_lit;
uniform int u_vertex_colour;
uniform vec3 u_light;
uniform float u_ambient;
out vec4 o_colour;
void main() {
  vec3 base = u_vertex_colour != 0 ? v_colour : u_colour.rgb;
  float k = 1.0;
  if (u_lit != 0) {
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) n = -n;
    float d = max(dot(n, u_light), 0.0);
    k = (u_ambient + (1.0 - u_ambient) * d) / (u_ambient + (1.0 - u_ambient) * u_light.z);
  }
  o_colour = vec4(min(base * k, vec3(1.0)), u_colour.a);
})";

// Lines of a fixed width in pixels: each segment is a quad widened in screen
// space, so the geometry does not depend on the camera and can stay on the
// GPU; the edges are anti-aliased by coverage computed per pixel.
constexpr const char* kLineVs = R"(#version 330 core
layout(location = 0) in vec3 a_a;
layout(location = 1) in vec3 a_b;
layout(location = 2) in vec2 a_corner;  // (0: at a / 1: at b, side -1 / +1)
uniform mat4 u_model;
uniform mat4 u_view_proj;
uniform vec2 u_viewport;
uniform float u_width;
uniform float u_near;  // perspective: the near plane's w; orthographic: 0
out vec3 v_world;
noperspective out float v_edge;  // pixels from the centre line, across it
void main() {
  vec4 wa = u_model * vec4(a_a, 1.0);
  vec4 wb = u_model * vec4(a_b, 1.0);
  vec4 ca = u_view_proj * wa;
  vec4 cb = u_view_proj * wb;
  // Clip the segment at the near plane (w = u_near in perspective), so long
  // lines (the grid) that pass behind the eye keep their visible part.
  float near = u_near;
  if (ca.w < near && cb.w < near) { gl_Position = vec4(2.0, 2.0, 2.0, 1.0); v_world = wa.xyz; v_edge = 0.0; return; }
  if (ca.w < near) { float k = (near - ca.w) / (cb.w - ca.w); ca = mix(ca, cb, k); wa = mix(wa, wb, k); }
  if (cb.w < near) { float k = (near - cb.w) / (ca.w - cb.w); cb = mix(cb, ca, k); wb = mix(wb, wa, k); }
  v_world = a_corner.x < 0.5 ? wa.xyz : wb.xyz;
  vec2 sa = ca.xy / ca.w * 0.5 * u_viewport;
  vec2 sb = cb.xy / cb.w * 0.5 * u_viewport;
  vec2 dir = sb - sa;
  float len = length(dir);
  dir = len > 1e-6 ? dir / len : vec2(1.0, 0.0);
  vec2 n = vec2(-dir.y, dir.x);
  vec4 c = a_corner.x < 0.5 ? ca : cb;
  // One pixel beyond the width on each side for the soft edge (anti-aliasing).
  float ext = 0.5 * u_width + 1.0;
  vec2 off = (n * a_corner.y + dir * (a_corner.x * 2.0 - 1.0)) * ext;
  v_edge = a_corner.y * ext;
  c.xy += off / (0.5 * u_viewport) * c.w;
  gl_Position = c;
})";
constexpr const char* kLineFs = R"(#version 330 core
in vec3 v_world;
noperspective in float v_edge;
uniform vec4 u_colour;
uniform vec3 u_eye;
uniform vec2 u_fade;  // fully visible nearer than x, gone beyond y
uniform float u_width;
out vec4 o_colour;
void main() {
  float fade = 1.0 - smoothstep(u_fade.x, u_fade.y, distance(v_world, u_eye));
  float cover = clamp(0.5 * u_width + 0.5 - abs(v_edge), 0.0, 1.0);
  o_colour = vec4(u_colour.rgb, u_colour.a * fade * cover);
})";

// Screen-space overlay: flat quads (uv.x < 0) and text from a coverage atlas.
constexpr const char* kOverlayVs = R"(#version 330 core
layout(location = 0) in vec2 a_pos;
layout(location = 1) in vec2 a_uv;
layout(location = 2) in vec4 a_colour;
uniform vec2 u_viewport;
out vec2 v_uv;
out vec4 v_colour;
void main() {
  gl_Position = vec4(a_pos.x / u_viewport.x * 2.0 - 1.0, 1.0 - a_pos.y / u_viewport.y * 2.0, 0.0, 1.0);
  v_uv = a_uv;
  v_colour = a_colour;
})";
constexpr const char* kOverlayFs = R"(#version 330 core
in vec2 v_uv;
in vec4 v_colour;
uniform sampler2D u_tex;
out vec4 o_colour;
void main() {
  float a = v_uv.x < 0.0 ? 1.0 : texture(u_tex, v_uv).r;
  o_colour = vec4(v_colour.rgb, v_colour.a * a);
})";

// Premultiplied colour over what is there: the resolved bodies layer.
constexpr const char* kCompositeFs = R"(#version 330 core
in vec2 v_uv;
in vec4 v_colour;
uniform sampler2D u_tex;
out vec4 o_colour;
void main() { o_colour = texture(u_tex, v_uv); })";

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

Vec3 OnCircle(double a, double r = 1.0, double z = 0.0) {
  return Vec3(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)), static_cast<float>(z));
}

double NiceStep(double target) {
  if (!(target > 0.0) || !std::isfinite(target)) return 1.0;
  const double e = std::pow(10.0, std::floor(std::log10(target)));
  const double f = target / e;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * e;
}

Colour Mix(const Colour& a, const Colour& b, float t) {
  return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t, a.a + (b.a - a.a) * t};
}
Colour WithAlpha(Colour c, float a) {
  c.a = a;
  return c;
}

Mat4 PoseMatrix(const Pose2& pose, double z = 0.0) {
  Mat4 m = Mat4::Identity();
  const float c = static_cast<float>(std::cos(pose.theta)), s = static_cast<float>(std::sin(pose.theta));
  m(0, 0) = c, m(0, 1) = -s, m(1, 0) = s, m(1, 1) = c;
  m(0, 3) = static_cast<float>(pose.x), m(1, 3) = static_cast<float>(pose.y), m(2, 3) = static_cast<float>(z);
  return m;
}
Mat4 Scale(double sx, double sy, double sz) {
  Mat4 m = Mat4::Identity();
  m(0, 0) = static_cast<float>(sx), m(1, 1) = static_cast<float>(sy), m(2, 2) = static_cast<float>(sz);
  return m;
}
Mat4 Translate(double x, double y, double z) {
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

}  // namespace

struct OffscreenRenderer::Impl {
  RendererOptions options;
  const GlApi* gl = nullptr;
  OSMesaContext context = nullptr;
  std::vector<unsigned char> default_buffer;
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

  void MakeCurrent();
  void CreateContext();
  void CreateFramebuffers();
  void CreatePrograms();
  void CreateShapes();
  void CreateText();
  void Destroy();

  GLuint Compile(GLenum type, const char* source, const char* name);
  Program Link(const char* vs, const char* fs, const char* name, std::initializer_list<const char*> uniforms);
  GLint U(const Program& p, const char* name) const { return p.uniforms.at(name); }
  GLuint MakeVao(GLuint vbo, std::initializer_list<std::pair<int, int>> attributes, int stride_floats);

  void UseSurface(const Mat4& model, const Colour& colour, bool lit, bool vertex_colour = false);
  void DrawShape(const Range& r, const Mat4& model, const Colour& colour, bool lit);
  void UseLine(const Mat4& model, const Colour& colour, float width_px);
  void DrawLines(GLuint vao, const Range& r, const Mat4& model, const Colour& colour, float width_px);
  const FanGpu& Fan(double fov);
  const MeshGpu& Mesh(const std::shared_ptr<const TriangleMesh>& mesh);

  void DrawGround(const RenderScene& scene);
  void DrawOverlays(const RenderScene& scene);
  void DrawTrails(const RenderScene& scene);
  void DrawBodies(const RenderScene& scene);
  // Radius in pixels of a body of `radius` at `pose` (its centre's depth in perspective).
  double PixelRadius(const Pose2& pose, double radius) const;
  // Where bodies and obstacles are on screen: disjoint rectangles, GL pixel coordinates.
  struct Rect {
    int x0, y0, x1, y1;
  };
  std::vector<Rect> BodyRects(const RenderScene& scene) const;
  void DrawBodiesMultisampled(const RenderScene& scene);
  void DrawHud(const RenderScene& scene);
  void DrawScreenQuads(const std::vector<float>& vertices);  // overlay vertices, flat colour
};

// ---- Setup ---------------------------------------------------------------

void OffscreenRenderer::Impl::MakeCurrent() {
  if (!gl->OSMesaMakeCurrent(context, default_buffer.data(), GL_UNSIGNED_BYTE, options.width, options.height))
    throw RenderError("OSMesa: cannot make the rendering context current");
}

void OffscreenRenderer::Impl::CreateContext() {
  gl = &internal::LoadGl(options.osmesa_library);
  if (gl->OSMesaCreateContextAttribs) {
    const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 0,
                              OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                              OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    context = gl->OSMesaCreateContextAttribs(attributes, nullptr);
  }
  if (!context && gl->OSMesaCreateContextExt) context = gl->OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  if (!context)
    throw RenderError("OSMesa (" + gl->library + ") could not create an OpenGL context; OpenGL 3.3 is needed");
  default_buffer.assign(static_cast<std::size_t>(options.width) * options.height * 4, 0);
  MakeCurrent();
  const char* version = reinterpret_cast<const char*>(gl->glGetString(GL_VERSION));
  const char* renderer = reinterpret_cast<const char*>(gl->glGetString(GL_RENDERER));
  renderer_name = renderer ? renderer : "unknown";
  int major = 0, minor = 0;
  if (!version || std::sscanf(version, "%d.%d", &major, &minor) != 2 || major * 10 + minor < 33)
    throw RenderError(std::string("OSMesa gives OpenGL ") + (version ? version : "?") +
                      "; the renderer needs 3.3 (Mesa 20 or newer)");
}

void OffscreenRenderer::Impl::CreateFramebuffers() {
  const GlApi& g = *gl;
  GLint max_samples = 0;
  g.glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  samples = options.samples <= 1 ? 0 : std::min(options.samples, static_cast<int>(max_samples));
  if (samples == 1) samples = 0;
  auto renderbuffer = [&](GLenum format, int n) {
    GLuint rb = 0;
    g.glGenRenderbuffers(1, &rb);
    g.glBindRenderbuffer(GL_RENDERBUFFER, rb);
    if (n > 0) {
      g.glRenderbufferStorageMultisample(GL_RENDERBUFFER, n, format, options.width, options.height);
    } else {
      g.glRenderbufferStorage(GL_RENDERBUFFER, format, options.width, options.height);
    }
    return rb;
  };
  auto check = [&](const char* what) {
    const GLenum status = g.glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE)
      throw RenderError(std::string("OpenGL: the ") + what + " framebuffer is incomplete (status " + Hex(status) + ") at " + std::to_string(options.width) + "x" + std::to_string(options.height));
  };
  rb_colour_resolve = renderbuffer(GL_RGBA8, 0);
  g.glGenFramebuffers(1, &fbo_resolve);
  g.glBindFramebuffer(GL_FRAMEBUFFER, fbo_resolve);
  g.glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_colour_resolve);
  rb_depth_resolve = renderbuffer(GL_DEPTH_COMPONENT24, 0);
  g.glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_depth_resolve);
  check("output");
  if (samples > 0) {
    rb_colour_ms = renderbuffer(GL_RGBA8, samples);
    rb_depth_ms = renderbuffer(GL_DEPTH_COMPONENT24, samples);
    g.glGenFramebuffers(1, &fbo_ms);
    g.glBindFramebuffer(GL_FRAMEBUFFER, fbo_ms);
    g.glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_colour_ms);
    g.glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_depth_ms);
    check("multisample");
    g.glGenTextures(1, &tex_bodies);
    g.glBindTexture(GL_TEXTURE_2D, tex_bodies);
    g.glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, options.width, options.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    g.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    g.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    g.glGenFramebuffers(1, &fbo_bodies);
    g.glBindFramebuffer(GL_FRAMEBUFFER, fbo_bodies);
    g.glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex_bodies, 0);
    check("bodies");
  }
  readback.resize(static_cast<std::size_t>(options.width) * options.height * 3);
}

GLuint OffscreenRenderer::Impl::Compile(GLenum type, const char* source, const char* name) {
  const GlApi& g = *gl;
  const GLuint s = g.glCreateShader(type);
  g.glShaderSource(s, 1, &source, nullptr);
  g.glCompileShader(s);
  GLint ok = 0;
  g.glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    g.glGetShaderInfoLog(s, sizeof log, nullptr, log);
    g.glDeleteShader(s);
    throw RenderError(std::string("OpenGL: the ") + name + " shader does not compile: " + log);
  }
  return s;
}

Program OffscreenRenderer::Impl::Link(const char* vs, const char* fs, const char* name,
                                      std::initializer_list<const char*> uniforms) {
  const GlApi& g = *gl;
  Program p;
  p.id = g.glCreateProgram();
  const GLuint v = Compile(GL_VERTEX_SHADER, vs, name), f = Compile(GL_FRAGMENT_SHADER, fs, name);
  g.glAttachShader(p.id, v);
  g.glAttachShader(p.id, f);
  g.glLinkProgram(p.id);
  g.glDeleteShader(v);
  g.glDeleteShader(f);
  GLint ok = 0;
  g.glGetProgramiv(p.id, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    g.glGetProgramInfoLog(p.id, sizeof log, nullptr, log);
    throw RenderError(std::string("OpenGL: the ") + name + " program does not link: " + log);
  }
  for (const char* u : uniforms) p.uniforms[u] = g.glGetUniformLocation(p.id, u);
  return p;
}

void OffscreenRenderer::Impl::CreatePrograms() {
  surface = Link(kSurfaceVs, kSurfaceFs, "surface",
                 {"u_model", "u_view_proj", "u_normal_matrix", "u_colour", "u_lit", "u_vertex_colour", "u_light",
                  "u_ambient"});
  line = Link(kLineVs, kLineFs, "line",
              {"u_model", "u_view_proj", "u_viewport", "u_width", "u_colour", "u_eye", "u_fade", "u_near"});
  overlay = Link(kOverlayVs, kOverlayFs, "overlay", {"u_viewport", "u_tex"});
  composite = Link(kOverlayVs, kCompositeFs, "composite", {"u_viewport", "u_tex"});
}

GLuint OffscreenRenderer::Impl::MakeVao(GLuint vbo, std::initializer_list<std::pair<int, int>> attributes,
                                        int stride_floats) {
  const GlApi& g = *gl;
  GLuint vao = 0;
  g.glGenVertexArrays(1, &vao);
  g.glBindVertexArray(vao);
  g.glBindBuffer(GL_ARRAY_BUFFER, vbo);
  int offset = 0;
  int location = 0;
  for (const auto& [loc, size] : attributes) {
    location = loc;
    g.glEnableVertexAttribArray(location);
    g.glVertexAttribPointer(location, size, GL_FLOAT, GL_FALSE, stride_floats * 4,
                            reinterpret_cast<const void*>(static_cast<std::uintptr_t>(offset * 4)));
    offset += size;
  }
  g.glBindVertexArray(0);
  return vao;
}

void OffscreenRenderer::Impl::CreateShapes() {
  const GlApi& g = *gl;
  constexpr int kSegments = 64;
  SurfaceBuilder s;
  const Vec3 up(0, 0, 1);
  auto range = [&s](GLint first) { return Range{first, s.size() - first}; };

  GLint first = s.size();
  for (int i = 0; i < kSegments; ++i) {
    const double a0 = 2 * kPi * i / kSegments, a1 = 2 * kPi * (i + 1) / kSegments;
    const Vec3 n0 = OnCircle(a0), n1 = OnCircle(a1);
    s.Vertex(OnCircle(a0), n0), s.Vertex(OnCircle(a1), n1), s.Vertex(OnCircle(a1, 1, 1), n1);
    s.Vertex(OnCircle(a0), n0), s.Vertex(OnCircle(a1, 1, 1), n1), s.Vertex(OnCircle(a0, 1, 1), n0);
  }
  cylinder_side = range(first);

  first = s.size();
  for (int i = 0; i < kSegments; ++i)
    s.Tri(Vec3::Zero(), OnCircle(2 * kPi * i / kSegments), OnCircle(2 * kPi * (i + 1) / kSegments), up);
  disc = range(first);


  first = s.size();
  {
    const float h = 0.5f;
    const Vec3 p[8] = {{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}, {-h, -h, 1}, {h, -h, 1}, {h, h, 1}, {-h, h, 1}};
    s.Quad(p[4], p[5], p[6], p[7], up);
    s.Quad(p[0], p[3], p[2], p[1], -up);
    s.Quad(p[0], p[1], p[5], p[4], Vec3(0, -1, 0));
    s.Quad(p[1], p[2], p[6], p[5], Vec3(1, 0, 0));
    s.Quad(p[2], p[3], p[7], p[6], Vec3(0, 1, 0));
    s.Quad(p[3], p[0], p[4], p[7], Vec3(-1, 0, 0));
  }
  box = range(first);

  first = s.size();
  s.Quad(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0), up);
  quad = range(first);

  first = s.size();  // heading arrowhead, tip at +x
  s.Tri(Vec3(0.80f, 0, 0), Vec3(-0.50f, 0.52f, 0), Vec3(-0.22f, 0, 0), up);
  s.Tri(Vec3(0.80f, 0, 0), Vec3(-0.22f, 0, 0), Vec3(-0.50f, -0.52f, 0), up);
  arrow = range(first);

  g.glGenBuffers(1, &shapes_vbo);
  g.glBindBuffer(GL_ARRAY_BUFFER, shapes_vbo);
  g.glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(s.v.size() * 4), s.v.data(), GL_STATIC_DRAW);
  shapes_vao = MakeVao(shapes_vbo, {{0, 3}, {1, 3}}, 6);

  LineBuilder l;
  GLint lfirst = l.size();
  for (int i = 0; i < kSegments; ++i) l.Segment(OnCircle(2 * kPi * i / kSegments), OnCircle(2 * kPi * (i + 1) / kSegments));
  circle_outline = Range{lfirst, l.size() - lfirst};
  lfirst = l.size();
  l.Segment(Vec3(-1, 0, 0), Vec3(1, 0, 0));
  l.Segment(Vec3(0, -1, 0), Vec3(0, 1, 0));
  cross = Range{lfirst, l.size() - lfirst};
  lfirst = l.size();
  l.Segment(Vec3(0, 0, 0), Vec3(1, 0, 0));
  l.Segment(Vec3(1, 0, 0), Vec3(1, 1, 0));
  l.Segment(Vec3(1, 1, 0), Vec3(0, 1, 0));
  l.Segment(Vec3(0, 1, 0), Vec3(0, 0, 0));
  square_outline = Range{lfirst, l.size() - lfirst};
  lfirst = l.size();
  for (int i = -kGridHalf; i <= kGridHalf; ++i) {
    const float a = static_cast<float>(i), h = static_cast<float>(kGridHalf);
    l.Segment(Vec3(a, -h, 0), Vec3(a, h, 0));
    l.Segment(Vec3(-h, a, 0), Vec3(h, a, 0));
  }
  grid = Range{lfirst, l.size() - lfirst};
  g.glGenBuffers(1, &lines_vbo);
  g.glBindBuffer(GL_ARRAY_BUFFER, lines_vbo);
  g.glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(l.v.size() * 4), l.v.data(), GL_STATIC_DRAW);
  lines_vao = MakeVao(lines_vbo, {{0, 3}, {1, 3}, {2, 2}}, 8);

  g.glGenBuffers(1, &fans_vbo);
  fans_vao = MakeVao(fans_vbo, {{0, 3}, {1, 3}}, 6);
  g.glGenBuffers(1, &fan_lines_vbo);
  fan_lines_vao = MakeVao(fan_lines_vbo, {{0, 3}, {1, 3}, {2, 2}}, 8);
  g.glGenBuffers(1, &tips_vbo);
  tips_vao = MakeVao(tips_vbo, {{0, 3}, {1, 3}, {2, 2}}, 8);
  g.glGenBuffers(1, &overlay_vbo);
  overlay_vao = MakeVao(overlay_vbo, {{0, 2}, {1, 2}, {2, 4}}, 8);
}

void OffscreenRenderer::Impl::CreateText() {
  const GlApi& g = *gl;
  const std::string font = internal::FindFont(options.font);
  const double scale = options.height / 720.0;
  std::string error;
  if (font.empty()) {
    std::fprintf(stderr,
                 "render: warning: no font found (%s); frames carry no text. Install fonts-dejavu-core or set "
                 "FORMATION_FONT.\n",
                 options.font.empty() ? "DejaVu Sans" : options.font.c_str());
  } else {
    font_small = internal::BuildFontAtlas(font, std::max(8, static_cast<int>(std::lround(15 * scale))), &error);
    if (font_small)
      font_large = internal::BuildFontAtlas(font, std::max(10, static_cast<int>(std::lround(22 * scale))), &error);
    if (!font_small || !font_large) {
      std::fprintf(stderr, "render: warning: %s; frames carry no text\n", error.c_str());
      font_small.reset();
      font_large.reset();
    }
  }
  auto upload = [&](int w, int h, const std::uint8_t* pixels) {
    GLuint tex = 0;
    g.glGenTextures(1, &tex);
    g.glBindTexture(GL_TEXTURE_2D, tex);
    g.glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    g.glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, w, h, 0, GL_RED, GL_UNSIGNED_BYTE, pixels);
    g.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    g.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    g.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    g.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    return tex;
  };
  const std::uint8_t white = 255;
  tex_blank = upload(1, 1, &white);
  if (font_small) tex_small = upload(font_small->width, font_small->height, font_small->pixels.data());
  if (font_large) tex_large = upload(font_large->width, font_large->height, font_large->pixels.data());
}

void OffscreenRenderer::Impl::Destroy() {
  if (!context) return;
  try {
    MakeCurrent();
    const GlApi& g = *gl;
    for (auto& [key, m] : meshes)
      for (MeshLod& lod : m.lods) {
        g.glDeleteVertexArrays(1, &lod.vao);
        g.glDeleteBuffers(1, &lod.vbo);
        g.glDeleteBuffers(1, &lod.ebo);
      }
    for (auto& [key, t] : trails) {
      g.glDeleteVertexArrays(1, &t.vao);
      g.glDeleteBuffers(1, &t.vbo);
    }
  } catch (...) {
  }
  gl->OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);  // release the context's framebuffer
  gl->OSMesaDestroyContext(context);                 // frees every object of the context
  context = nullptr;
}

// ---- Drawing helpers -----------------------------------------------------

void OffscreenRenderer::Impl::UseSurface(const Mat4& model, const Colour& colour, bool lit, bool vertex_colour) {
  const GlApi& g = *gl;
  g.glUseProgram(surface.id);
  g.glUniformMatrix4fv(U(surface, "u_model"), 1, GL_FALSE, model.data());
  g.glUniformMatrix4fv(U(surface, "u_view_proj"), 1, GL_FALSE, view_proj.data());
  const Eigen::Matrix3f normal = model.topLeftCorner<3, 3>().inverse().transpose();
  g.glUniformMatrix3fv(U(surface, "u_normal_matrix"), 1, GL_FALSE, normal.data());
  const float c[4] = {colour.r, colour.g, colour.b, colour.a};
  g.glUniform4fv(U(surface, "u_colour"), 1, c);
  g.glUniform1i(U(surface, "u_lit"), lit ? 1 : 0);
  g.glUniform1i(U(surface, "u_vertex_colour"), vertex_colour ? 1 : 0);
  g.glUniform3fv(U(surface, "u_light"), 1, light.data());
  g.glUniform1f(U(surface, "u_ambient"), 0.42f);
}

void OffscreenRenderer::Impl::DrawShape(const Range& r, const Mat4& model, const Colour& colour, bool lit) {
  UseSurface(model, colour, lit);
  gl->glBindVertexArray(shapes_vao);
  gl->glVertexAttrib3f(2, 0, 0, 0);
  gl->glDrawArrays(GL_TRIANGLES, r.first, r.count);
  triangles += r.count / 3;
}

void OffscreenRenderer::Impl::UseLine(const Mat4& model, const Colour& colour, float width_px) {
  const GlApi& g = *gl;
  g.glUseProgram(line.id);
  g.glUniformMatrix4fv(U(line, "u_model"), 1, GL_FALSE, model.data());
  g.glUniformMatrix4fv(U(line, "u_view_proj"), 1, GL_FALSE, view_proj.data());
  g.glUniform2f(U(line, "u_viewport"), static_cast<float>(options.width), static_cast<float>(options.height));
  g.glUniform1f(U(line, "u_width"), width_px * static_cast<float>(options.height / 720.0));
  const float c[4] = {colour.r, colour.g, colour.b, colour.a};
  g.glUniform4fv(U(line, "u_colour"), 1, c);
  const Vec3 eye = view.eye.cast<float>();
  g.glUniform3fv(U(line, "u_eye"), 1, eye.data());
  g.glUniform2f(U(line, "u_fade"), fade_start, fade_end);
  g.glUniform1f(U(line, "u_near"), near_w);
}

void OffscreenRenderer::Impl::DrawLines(GLuint vao, const Range& r, const Mat4& model, const Colour& colour,
                                        float width_px) {
  UseLine(model, colour, width_px);
  gl->glBindVertexArray(vao);
  gl->glDrawArrays(GL_TRIANGLES, r.first, r.count);
}

const FanGpu& OffscreenRenderer::Impl::Fan(double fov) {
  const long long key = std::llround(fov * 1e4);
  if (auto it = fans.find(key); it != fans.end()) return it->second;
  const GlApi& g = *gl;
  const bool full = fov >= 2 * kPi - 1e-6;
  const double span = full ? 2 * kPi : fov;
  const int n = std::max(8, static_cast<int>(std::ceil(256 * span / (2 * kPi))));
  FanGpu fan;
  fan.fill.first = fan_surfaces.size();
  // A wedge is filled; a full circle gets a band inside its rim only (a range
  // circle often covers the whole view, and filling it costs a full-screen pass).
  for (int i = 0; i < n; ++i) {
    const double a0 = -span / 2 + span * i / n, a1 = -span / 2 + span * (i + 1) / n;
    if (full) {
      fan_surfaces.Quad(OnCircle(a0, 0.85), OnCircle(a0), OnCircle(a1), OnCircle(a1, 0.85), Vec3(0, 0, 1));
    } else {
      fan_surfaces.Tri(Vec3::Zero(), OnCircle(a0), OnCircle(a1), Vec3(0, 0, 1));
    }
  }
  fan.fill.count = fan_surfaces.size() - fan.fill.first;
  fan.outline.first = fan_lines.size();
  for (int i = 0; i < n; ++i)
    fan_lines.Segment(OnCircle(-span / 2 + span * i / n), OnCircle(-span / 2 + span * (i + 1) / n));
  if (!full) {
    fan_lines.Segment(Vec3::Zero(), OnCircle(-span / 2));
    fan_lines.Segment(Vec3::Zero(), OnCircle(span / 2));
  }
  fan.outline.count = fan_lines.size() - fan.outline.first;
  // Few distinct fields of view exist; re-upload the small buffers when one is added.
  g.glBindBuffer(GL_ARRAY_BUFFER, fans_vbo);
  g.glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(fan_surfaces.v.size() * 4), fan_surfaces.v.data(),
                 GL_STATIC_DRAW);
  g.glBindBuffer(GL_ARRAY_BUFFER, fan_lines_vbo);
  g.glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(fan_lines.v.size() * 4), fan_lines.v.data(),
                 GL_STATIC_DRAW);
  return fans.emplace(key, fan).first->second;
}

const MeshGpu& OffscreenRenderer::Impl::Mesh(const std::shared_ptr<const TriangleMesh>& mesh) {
  if (auto it = meshes.find(mesh.get()); it != meshes.end()) return it->second;
  const GlApi& g = *gl;
  MeshGpu gpu;
  gpu.keep = mesh;
  gpu.has_colours = mesh->colours.size() == mesh->positions.size();
  auto upload = [&](const TriangleMesh& m) {
    const std::size_t n = m.vertex_count();
    const bool coloured = m.colours.size() == m.positions.size();
    const bool has_normals = m.normals.size() == m.positions.size();
    std::vector<float> v(n * 9, 0.0f);
    for (std::size_t i = 0; i < n; ++i) {
      std::copy_n(&m.positions[3 * i], 3, &v[9 * i]);
      if (has_normals) std::copy_n(&m.normals[3 * i], 3, &v[9 * i + 3]); else v[9 * i + 5] = 1.0f;
      if (coloured) std::copy_n(&m.colours[3 * i], 3, &v[9 * i + 6]);
    }
    MeshLod lod;
    lod.index_count = static_cast<GLsizei>(m.indices.size());
    g.glGenBuffers(1, &lod.vbo);
    g.glBindBuffer(GL_ARRAY_BUFFER, lod.vbo);
    g.glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * 4), v.data(), GL_STATIC_DRAW);
    lod.vao = MakeVao(lod.vbo, {{0, 3}, {1, 3}, {2, 3}}, 9);
    g.glBindVertexArray(lod.vao);
    g.glGenBuffers(1, &lod.ebo);
    g.glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, lod.ebo);
    g.glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(m.indices.size() * 4), m.indices.data(),
                   GL_STATIC_DRAW);
    g.glBindVertexArray(0);
    gpu.lods.push_back(lod);
  };
  upload(*mesh);
  for (std::size_t tris = mesh->triangle_count(); tris > 300 && gpu.lods.size() < 4;) {
    const TriangleMesh coarser = SimplifyMesh(*mesh, tris / 3);
    if (coarser.triangle_count() == 0 || coarser.triangle_count() > tris * 4 / 5) break;
    tris = coarser.triangle_count();
    upload(coarser);
  }
  return meshes.emplace(mesh.get(), std::move(gpu)).first->second;
}

// ---- Frame ---------------------------------------------------------------

namespace {
// A flat screen rectangle in pixels (y down) for the overlay shader.
void HudQuad(std::vector<float>& v, float x0, float y0, float x1, float y1, const Colour& c) {
  const float q[6][2] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y0}, {x1, y1}, {x0, y1}};
  for (const auto& p : q) v.insert(v.end(), {p[0], p[1], -1.0f, -1.0f, c.r, c.g, c.b, c.a});
}
}  // namespace

void OffscreenRenderer::Impl::DrawScreenQuads(const std::vector<float>& v) {
  const GlApi& g = *gl;
  g.glUseProgram(overlay.id);
  g.glUniform2f(U(overlay, "u_viewport"), static_cast<float>(options.width), static_cast<float>(options.height));
  g.glUniform1i(U(overlay, "u_tex"), 0);
  g.glActiveTexture(GL_TEXTURE0);
  g.glBindTexture(GL_TEXTURE_2D, tex_blank);
  g.glBindVertexArray(overlay_vao);
  g.glBindBuffer(GL_ARRAY_BUFFER, overlay_vbo);
  g.glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * 4), v.data(), GL_STREAM_DRAW);
  g.glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(v.size() / 8));
}

namespace {
const Colour kSky{0.86f, 0.89f, 0.93f, 1.0f};
const Colour kInk{0.10f, 0.10f, 0.12f, 1.0f};
const Colour kWhite{1.0f, 1.0f, 1.0f, 1.0f};
}  // namespace

// The ground is the clear colour seen from above; in perspective a flat
// quad under the sky. The grid is one static set of unit lines, scaled to a
// round spacing and moved in whole cells with the view.
void OffscreenRenderer::Impl::DrawGround(const RenderScene& scene) {
  double spacing = scene.ground.grid_spacing;
  Eigen::Vector2d centre;
  if (view.orthographic) {
    const Region& r = view.region;
    centre = {0.5 * (r.x_min + r.x_max), 0.5 * (r.y_min + r.y_max)};
    if (!(spacing > 0.0)) spacing = NiceStep(std::max(r.x_max - r.x_min, r.y_max - r.y_min) / 10.0);
    // The grid must reach past the view: at most kGridHalf cells from the centre.
    while (kGridHalf * spacing < 0.6 * std::max(r.x_max - r.x_min, r.y_max - r.y_min)) spacing *= 2.0;
  } else {
    const double range = (view.eye - view.look_at).norm();
    centre = view.look_at.head<2>();
    // The frame was cleared to the ground's colour; the sky is what lies
    // above the horizon, the image of the ground's points at infinity.
    Eigen::Vector3d ahead = view.look_at - view.eye;
    ahead.z() = 0.0;
    const Eigen::Vector4d clip = view.projection * view.view * Eigen::Vector4d(ahead.x(), ahead.y(), 0.0, 0.0);
    if (ahead.norm() > 1e-12 && clip.w() > 1e-12) {
      const double horizon = std::clamp((0.5 - 0.5 * clip.y() / clip.w()) * options.height, 0.0,
                                        static_cast<double>(options.height));  // pixels from the top
      if (horizon > 0.0) {
        std::vector<float> v;
        HudQuad(v, 0.0f, 0.0f, static_cast<float>(options.width), static_cast<float>(horizon), kSky);
        DrawScreenQuads(v);
      }
    }
    if (!(spacing > 0.0)) spacing = NiceStep(range / 5.0);
    fade_start = static_cast<float>(2.0 * range);
    fade_end = static_cast<float>(std::min(6.0 * range, 0.95 * kGridHalf * spacing));
  }
  if (scene.ground.grid) {
    const Mat4 model = Translate(std::round(centre.x() / spacing) * spacing, std::round(centre.y() / spacing) * spacing, 0) *
                       Scale(spacing, spacing, 1);
    DrawLines(lines_vao, grid, model, scene.ground.grid_colour, 1.0f);
  }
  fade_start = 1e30f, fade_end = 2e30f;
}

// Everything that lies on the ground, drawn in order over it: patches,
// sensor footprints, ghosts (trails come between, see Render).
void OffscreenRenderer::Impl::DrawOverlays(const RenderScene& scene) {
  for (const GroundPatch& p : scene.patches) {
    if (!(p.x_max > p.x_min) || !(p.y_max > p.y_min)) continue;
    const Mat4 at = Translate(p.x_min, p.y_min, 0) * Scale(p.x_max - p.x_min, p.y_max - p.y_min, 1);
    DrawShape(quad, at, p.colour, false);
    DrawLines(lines_vao, square_outline, at, Mix(p.colour, kInk, 0.25f), 1.2f);  // also smooths the edge
  }
  for (const SensorWedge& s : scene.sensors) {
    if (!std::isfinite(s.range) || !(s.range > 0.0) || !(s.fov > 0.0)) continue;
    const FanGpu& fan = Fan(std::min(s.fov, 2 * kPi));
    const Mat4 model = PoseMatrix(s.apex) * Scale(s.range, s.range, 1);
    UseSurface(model, WithAlpha(s.colour, 0.07f), false);
    gl->glBindVertexArray(fans_vao);
    gl->glVertexAttrib3f(2, 0, 0, 0);
    gl->glDrawArrays(GL_TRIANGLES, fan.fill.first, fan.fill.count);
    // Opaque, pre-mixed with the ground: translucent segments would darken where they meet.
    DrawLines(fan_lines_vao, fan.outline, model, Mix(scene.ground.colour, s.colour, 0.5f), 1.3f);
  }
}

void OffscreenRenderer::Impl::DrawTrails(const RenderScene& scene) {
  const GlApi& g = *gl;
  for (auto& [key, t] : trails) t.seen = false;
  LineBuilder tips;
  struct Pending {
    const TrailGpu* gpu;
    const Trail* trail;
    GLint tip_first;
  };
  std::vector<Pending> pending;
  for (std::size_t i = 0; i < scene.trails.size(); ++i) {
    const Trail& trail = scene.trails[i];
    const std::string key = trail.body.empty() ? "#" + std::to_string(i) : trail.body;
    TrailGpu& gpu = trails[key];
    gpu.seen = true;
    const std::vector<Point2>& pts = trail.points;
    const std::size_t n = pts.size();
    auto same = [](const Point2& a, const Point2& b) { return a.x == b.x && a.y == b.y; };
    const std::size_t want = n >= 2 ? n - 1 : 0;  // all but the last point; its segment is the tip
    // Keep what is uploaded when the trail has only grown.
    if (gpu.committed > 0 &&
        (gpu.committed > want || !same(pts[0], gpu.first) || !same(pts[gpu.committed - 1], gpu.last)))
      gpu.committed = 0;
    if (want > gpu.committed) {
      const std::size_t segments = want - 1;  // segments among points[0 .. want-1]
      if (!gpu.vbo) {
        g.glGenBuffers(1, &gpu.vbo);
        gpu.vao = MakeVao(gpu.vbo, {{0, 3}, {1, 3}, {2, 2}}, 8);
      }
      std::size_t from = gpu.committed == 0 ? 0 : gpu.committed - 1;  // first new segment
      g.glBindBuffer(GL_ARRAY_BUFFER, gpu.vbo);
      if (segments > gpu.capacity) {
        gpu.capacity = std::max<std::size_t>({segments, 2 * gpu.capacity, 256});
        g.glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(gpu.capacity * 6 * 8 * 4), nullptr, GL_DYNAMIC_DRAW);
        from = 0;
      }
      if (segments > from) {
        LineBuilder b;
        b.v.reserve((segments - from) * 48);
        for (std::size_t k = from; k < segments; ++k)
          b.Segment(Vec3(static_cast<float>(pts[k].x), static_cast<float>(pts[k].y), 0),
                    Vec3(static_cast<float>(pts[k + 1].x), static_cast<float>(pts[k + 1].y), 0));
        g.glBufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(from * 48 * 4),
                          static_cast<GLsizeiptr>(b.v.size() * 4), b.v.data());
      }
      gpu.committed = want;
      gpu.first = pts[0];
      gpu.last = pts[want - 1];
    }
    GLint tip_first = -1;
    if (n >= 2) {
      tip_first = tips.size();
      tips.Segment(Vec3(static_cast<float>(pts[n - 2].x), static_cast<float>(pts[n - 2].y), 0),
                   Vec3(static_cast<float>(pts[n - 1].x), static_cast<float>(pts[n - 1].y), 0));
    }
    pending.push_back({&gpu, &trail, tip_first});
  }
  if (!tips.v.empty()) {
    g.glBindBuffer(GL_ARRAY_BUFFER, tips_vbo);
    g.glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(tips.v.size() * 4), tips.v.data(), GL_STREAM_DRAW);
  }
  for (const Pending& p : pending) {
    if (p.gpu->committed >= 2)
      DrawLines(p.gpu->vao, Range{0, static_cast<GLsizei>((p.gpu->committed - 1) * 6)}, Mat4::Identity(),
                p.trail->colour, p.trail->width_px);
    if (p.tip_first >= 0) DrawLines(tips_vao, Range{p.tip_first, 6}, Mat4::Identity(), p.trail->colour, p.trail->width_px);
  }
  // Forget trails that are no longer in the scene.
  for (auto it = trails.begin(); it != trails.end();) {
    if (it->second.seen) {
      ++it;
      continue;
    }
    g.glDeleteVertexArrays(1, &it->second.vao);
    g.glDeleteBuffers(1, &it->second.vbo);
    it = trails.erase(it);
  }
}

void OffscreenRenderer::Impl::DrawBodies(const RenderScene& scene) {
  const GlApi& g = *gl;
  for (const Obstacle& o : scene.obstacles) {
    const Mat4 pose = PoseMatrix(o.pose);
    if (o.kind == Obstacle::Kind::kCylinder) {
      DrawShape(cylinder_side, pose * Scale(o.radius, o.radius, o.height), o.colour, true);
      DrawShape(disc, pose * Translate(0, 0, o.height) * Scale(o.radius, o.radius, 1), o.colour, true);
    } else {
      DrawShape(box, pose * Scale(o.size_x, o.size_y, o.height), o.colour, true);
    }
  }
  for (const Body& b : scene.bodies) {
    const Mat4 pose = PoseMatrix(b.pose);
    double top = 0.0, radius = 0.0;
    if (const auto* s = std::get_if<SimpleShape>(&b.shape)) {
      radius = s->radius;
      top = s->height > 0.0 ? s->height : 0.5 * s->radius;
      DrawShape(cylinder_side, pose * Scale(radius, radius, top), b.colour, true);
      DrawShape(disc, pose * Translate(0, 0, top) * Scale(radius, radius, 1), b.colour, true);
      // Decals on the top face: the heading arrow and a dark rim.
      g.glEnable(GL_POLYGON_OFFSET_FILL);
      g.glPolygonOffset(-1.0f, -2.0f);
      g.glDepthFunc(GL_LEQUAL);
      DrawShape(arrow, pose * Translate(0, 0, top) * Scale(radius, radius, 1), Mix(b.colour, kWhite, 0.75f), false);
      DrawLines(lines_vao, circle_outline, pose * Translate(0, 0, top) * Scale(radius, radius, 1),
                Mix(b.colour, kInk, 0.45f), 1.4f);
      g.glPolygonOffset(-2.0f, -4.0f);
    } else {
      radius = internal::BodyRadius(b);
      // Level of detail: about one triangle per four pixels of the body's disc on screen.
      const double budget = 0.25 * std::pow(PixelRadius(b.pose, radius), 2);
      const std::vector<MeshPart>& parts = std::get<MeshShape>(b.shape).parts;
      double full = 0.0;
      for (const MeshPart& part : parts)
        if (part.mesh && !part.mesh->indices.empty()) full += static_cast<double>(Mesh(part.mesh).triangles(0));
      const double keep = full > 0.0 ? std::min(1.0, budget / full) : 1.0;
      for (const MeshPart& part : parts) {
        if (!part.mesh || part.mesh->indices.empty()) continue;
        const MeshGpu& m = Mesh(part.mesh);
        std::size_t lod = m.lods.size() - 1;  // the coarsest that still has the share of the budget
        while (lod > 0 && m.triangles(lod) < keep * m.triangles(0)) --lod;
        const Mat4 model = pose * part.origin.matrix().cast<float>();
        UseSurface(model, part.use_body_colour ? b.colour : part.colour, true, m.has_colours && !part.use_body_colour);
        g.glBindVertexArray(m.lods[lod].vao);
        g.glDrawElements(GL_TRIANGLES, m.lods[lod].index_count, GL_UNSIGNED_INT, nullptr);
        triangles += m.triangles(lod);
      }
      top = internal::BodyTop(b);
      g.glEnable(GL_POLYGON_OFFSET_FILL);
      g.glPolygonOffset(-2.0f, -4.0f);
      g.glDepthFunc(GL_LEQUAL);
    }
    // The reference point C, seen from above.
    if (view.orthographic && b.reference_offset > 0.0) {
      const double r = std::max(0.09 * radius, 2.5 * view.metres_per_pixel);
      const Mat4 at = pose * Translate(b.reference_offset, 0, top * 1.001 + 1e-4) * Scale(r, r, 1);
      DrawShape(disc, at, kWhite, false);
      DrawLines(lines_vao, circle_outline, at, kInk, 1.2f);
    }
    g.glDisable(GL_POLYGON_OFFSET_FILL);
    g.glDepthFunc(GL_LESS);
  }
}

double OffscreenRenderer::Impl::PixelRadius(const Pose2& pose, double radius) const {
  if (view.orthographic) return radius / view.metres_per_pixel;
  const Eigen::Vector4d clip = view.projection * view.view * Eigen::Vector4d(pose.x, pose.y, 0.0, 1.0);
  if (clip.w() <= 1e-9) return 1e9;
  return radius * view.projection(1, 1) * 0.5 * options.height / clip.w();
}

std::vector<OffscreenRenderer::Impl::Rect> OffscreenRenderer::Impl::BodyRects(const RenderScene& scene) const {
  const int w = options.width, h = options.height;
  std::vector<Rect> rects;
  const Eigen::Matrix4d vp = view.projection * view.view;
  bool everywhere = false;
  // A box about (x, y) of half-width r from z0 to z1, seen on screen (conservative).
  auto add = [&](double x, double y, double r, double z0, double z1) {
    double x_min = 1e30, x_max = -1e30, y_min = 1e30, y_max = -1e30;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector4d p((c & 1) ? x + r : x - r, (c & 2) ? y + r : y - r, (c & 4) ? z1 : z0, 1.0);
      const Eigen::Vector4d clip = vp * p;
      if (clip.w() <= 1e-9) {
        everywhere = true;  // reaches behind the eye
        return;
      }
      const double px = (clip.x() / clip.w() * 0.5 + 0.5) * w, py = (clip.y() / clip.w() * 0.5 + 0.5) * h;
      x_min = std::min(x_min, px), x_max = std::max(x_max, px), y_min = std::min(y_min, py), y_max = std::max(y_max, py);
    }
    Rect rc{static_cast<int>(std::floor(std::max(x_min - 3.0, 0.0))), static_cast<int>(std::floor(std::max(y_min - 3.0, 0.0))),
            static_cast<int>(std::ceil(std::min(x_max + 3.0, static_cast<double>(w)))),
            static_cast<int>(std::ceil(std::min(y_max + 3.0, static_cast<double>(h))))};
    if (rc.x1 > rc.x0 && rc.y1 > rc.y0) rects.push_back(rc);
  };
  for (const Body& b : scene.bodies) {
    const double r = std::max(internal::BodyRadius(b), b.reference_offset + 0.15 * internal::BodyRadius(b));
    add(b.pose.x, b.pose.y, r + (view.orthographic ? 3.0 * view.metres_per_pixel : 0.0), internal::BodyBottom(b),
        1.01 * internal::BodyTop(b) + 1e-4);
  }
  for (const Obstacle& o : scene.obstacles)
    add(o.pose.x, o.pose.y, o.kind == Obstacle::Kind::kCylinder ? o.radius : 0.5 * std::hypot(o.size_x, o.size_y), 0.0,
        o.height);
  if (everywhere || rects.size() > 64) {
    if (rects.empty() && !everywhere) return rects;
    return {Rect{0, 0, w, h}};
  }
  // Merge overlapping rectangles until they are disjoint (each is composited once).
  for (bool merged = true; merged;) {
    merged = false;
    for (std::size_t i = 0; i < rects.size() && !merged; ++i)
      for (std::size_t j = i + 1; j < rects.size() && !merged; ++j) {
        Rect& a = rects[i];
        const Rect& b = rects[j];
        if (a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1) {
          a = Rect{std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
          rects.erase(rects.begin() + static_cast<std::ptrdiff_t>(j));
          merged = true;
        }
      }
  }
  return rects;
}

// Bodies and obstacles are the only 3D geometry: they are drawn multisampled,
// but only where they are on screen. The rectangles of the multisample buffer
// they cover are cleared to transparent, drawn, resolved into a premultiplied
// layer and composited over the single-sample ground layer.
void OffscreenRenderer::Impl::DrawBodiesMultisampled(const RenderScene& scene) {
  const GlApi& g = *gl;
  const std::vector<Rect> rects = BodyRects(scene);
  if (rects.empty()) return;
  g.glBindFramebuffer(GL_FRAMEBUFFER, fbo_ms);
  g.glEnable(GL_SCISSOR_TEST);
  g.glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
  g.glDepthMask(GL_TRUE);
  for (const Rect& r : rects) {
    g.glScissor(r.x0, r.y0, r.x1 - r.x0, r.y1 - r.y0);
    g.glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  }
  g.glDisable(GL_SCISSOR_TEST);
  g.glEnable(GL_DEPTH_TEST);
  DrawBodies(scene);
  g.glDisable(GL_DEPTH_TEST);
  g.glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_ms);
  g.glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo_bodies);
  for (const Rect& r : rects)
    g.glBlitFramebuffer(r.x0, r.y0, r.x1, r.y1, r.x0, r.y0, r.x1, r.y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);

  g.glBindFramebuffer(GL_FRAMEBUFFER, fbo_resolve);
  const float fw = static_cast<float>(options.width), fh = static_cast<float>(options.height);
  std::vector<float> v;
  for (const Rect& r : rects) {
    // Overlay coordinates run down from the top; texture coordinates up from the bottom.
    const float x0 = static_cast<float>(r.x0), x1 = static_cast<float>(r.x1);
    const float top = fh - static_cast<float>(r.y1), bottom = fh - static_cast<float>(r.y0);
    const float u0 = x0 / fw, u1 = x1 / fw, v0 = static_cast<float>(r.y0) / fh, v1 = static_cast<float>(r.y1) / fh;
    const float q[6][4] = {{x0, top, u0, v1}, {x1, top, u1, v1}, {x1, bottom, u1, v0},
                           {x0, top, u0, v1}, {x1, bottom, u1, v0}, {x0, bottom, u0, v0}};
    for (const auto& p : q) v.insert(v.end(), {p[0], p[1], p[2], p[3], 1, 1, 1, 1});
  }
  g.glUseProgram(composite.id);
  g.glUniform2f(U(composite, "u_viewport"), fw, fh);
  g.glUniform1i(U(composite, "u_tex"), 0);
  g.glActiveTexture(GL_TEXTURE0);
  g.glBindTexture(GL_TEXTURE_2D, tex_bodies);
  g.glBindVertexArray(overlay_vao);
  g.glBindBuffer(GL_ARRAY_BUFFER, overlay_vbo);
  g.glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * 4), v.data(), GL_STREAM_DRAW);
  g.glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  g.glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(v.size() / 8));
  g.glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
}

namespace {

// Screen-space quads and glyphs for the text overlay, in pixels (y down).
struct HudBuilder {
  std::vector<float> flat, small, large;
  static void Quad(std::vector<float>& v, float x0, float y0, float x1, float y1, float u0, float v0, float u1,
                   float v1, const Colour& c) {
    const float q[6][4] = {{x0, y0, u0, v0}, {x1, y0, u1, v0}, {x1, y1, u1, v1},
                           {x0, y0, u0, v0}, {x1, y1, u1, v1}, {x0, y1, u0, v1}};
    for (const auto& p : q) v.insert(v.end(), {p[0], p[1], p[2], p[3], c.r, c.g, c.b, c.a});
  }
  void Rect(float x0, float y0, float x1, float y1, const Colour& c) { Quad(flat, x0, y0, x1, y1, -1, -1, -1, -1, c); }
  void Disc(float cx, float cy, float r, const Colour& c, float inner = 0.0f) {
    constexpr int n = 24;
    for (int i = 0; i < n; ++i) {
      const float a0 = static_cast<float>(2 * kPi * i / n), a1 = static_cast<float>(2 * kPi * (i + 1) / n);
      const float p[4][2] = {{cx + inner * std::cos(a0), cy + inner * std::sin(a0)},
                             {cx + r * std::cos(a0), cy + r * std::sin(a0)},
                             {cx + r * std::cos(a1), cy + r * std::sin(a1)},
                             {cx + inner * std::cos(a1), cy + inner * std::sin(a1)}};
      const int order[6] = {0, 1, 2, 0, 2, 3};
      for (int k : order) flat.insert(flat.end(), {p[k][0], p[k][1], -1, -1, c.r, c.g, c.b, c.a});
    }
  }
  // Left end of the baseline at (x, y); returns the advance.
  static float Text(std::vector<float>& v, const internal::FontAtlas& f, float x, float y, std::string_view s,
                    const Colour& c) {
    float pen = std::round(x);
    const float base = std::round(y);
    for (char ch : s) {
      const internal::Glyph& g = f.Find(ch);
      if (g.w > 0 && g.h > 0) {
        const float x0 = pen + static_cast<float>(g.left), y0 = base - static_cast<float>(g.top);
        Quad(v, x0, y0, x0 + static_cast<float>(g.w), y0 + static_cast<float>(g.h),
             static_cast<float>(g.x) / f.width, static_cast<float>(g.y) / f.height,
             static_cast<float>(g.x + g.w) / f.width, static_cast<float>(g.y + g.h) / f.height, c);
      }
      pen += static_cast<float>(g.advance);
    }
    return pen - x;
  }
};

}  // namespace

void OffscreenRenderer::Impl::DrawHud(const RenderScene& scene) {
  const GlApi& g = *gl;
  const float s = static_cast<float>(options.height / 720.0);
  const float pad = 8 * s;
  const Colour panel{1.0f, 1.0f, 1.0f, 0.82f};
  const Colour border{0.55f, 0.55f, 0.55f, 0.9f};
  HudBuilder h;
  auto framed = [&](float x0, float y0, float x1, float y1) {
    h.Rect(x0 - s, y0 - s, x1 + s, y1 + s, border);
    h.Rect(x0, y0, x1, y1, panel);
  };
  const bool text = font_small && font_large;

  // Title and time stamp, top left.
  if (text && (!scene.title.empty() || std::isfinite(scene.time))) {
    char stamp[64] = "";
    if (std::isfinite(scene.time)) std::snprintf(stamp, sizeof stamp, "t = %.2f s", scene.time);
    const float w = std::max(static_cast<float>(font_small->Measure(scene.title)),
                             static_cast<float>(font_large->Measure(stamp)));
    float y = pad * 2;
    const float height = (scene.title.empty() ? 0.0f : static_cast<float>(font_small->line_height)) +
                         (stamp[0] ? static_cast<float>(font_large->line_height) : 0.0f);
    framed(pad, pad, pad * 3 + w, pad * 3 + height);
    if (!scene.title.empty()) {
      y += static_cast<float>(font_small->ascender);
      HudBuilder::Text(h.small, *font_small, pad * 2, y, scene.title, kInk);
      y += static_cast<float>(font_small->line_height - font_small->ascender);
    }
    if (stamp[0]) HudBuilder::Text(h.large, *font_large, pad * 2, y + static_cast<float>(font_large->ascender), stamp, kInk);
  }

  // Legend, top right.
  if (text && !scene.legend.empty()) {
    const float row = static_cast<float>(font_small->line_height) + 5 * s;
    const float swatch = 16 * s;
    float w = 0.0f;
    for (const LegendEntry& e : scene.legend) w = std::max(w, static_cast<float>(font_small->Measure(e.label)));
    const float x1 = static_cast<float>(options.width) - pad, x0 = x1 - (pad * 3 + swatch + w);
    const float y0 = pad, y1 = y0 + pad * 2 + row * static_cast<float>(scene.legend.size());
    framed(x0, y0, x1, y1);
    float y = y0 + pad;
    for (const LegendEntry& e : scene.legend) {
      const float cx = x0 + pad + swatch / 2, cy = y + row / 2;
      const Colour c = WithAlpha(e.colour, 1.0f);
      switch (e.symbol) {
        case LegendEntry::Symbol::kBody:
          h.Disc(cx, cy, swatch / 2, Mix(c, kInk, 0.45f));
          h.Disc(cx, cy, swatch / 2 - 1.5f * s, c);
          break;
        case LegendEntry::Symbol::kGhost:
          h.Disc(cx, cy, swatch / 2, c, swatch / 2 - 2.5f * s);
          h.Rect(cx - swatch * 0.3f, cy - 0.6f * s, cx + swatch * 0.3f, cy + 0.6f * s, c);
          h.Rect(cx - 0.6f * s, cy - swatch * 0.3f, cx + 0.6f * s, cy + swatch * 0.3f, c);
          break;
        case LegendEntry::Symbol::kTrail:
          h.Rect(cx - swatch / 2, cy - 1.3f * s, cx + swatch / 2, cy + 1.3f * s, c);
          break;
        case LegendEntry::Symbol::kSensor:
          h.Disc(cx, cy, swatch / 2, WithAlpha(c, 0.18f));
          h.Disc(cx, cy, swatch / 2, WithAlpha(c, 0.6f), swatch / 2 - 1.2f * s);
          break;
        case LegendEntry::Symbol::kPatch:
          h.Rect(cx - swatch / 2, cy - swatch / 2, cx + swatch / 2, cy + swatch / 2, c);
          break;
      }
      HudBuilder::Text(h.small, *font_small, x0 + pad * 2 + swatch,
                       cy + static_cast<float>(font_small->ascender + font_small->descender) / 2, e.label, kInk);
      y += row;
    }
  }

  // Scale bar, bottom left (top-down views).
  if (scene.scale_bar && view.orthographic && view.metres_per_pixel > 0.0) {
    const double length = NiceStep(150.0 * s * view.metres_per_pixel);
    const float px = static_cast<float>(length / view.metres_per_pixel);
    const float x0 = pad * 2, y = static_cast<float>(options.height) - pad * 2.5f;
    char label[32];
    std::snprintf(label, sizeof label, "%g m", length);
    const float label_h = text ? static_cast<float>(font_small->line_height) : 0.0f;
    framed(pad, y - label_h - pad * 1.5f, pad * 3 + px, y + pad);
    h.Rect(x0, y - 2 * s, x0 + px, y + 2 * s, kInk);
    h.Rect(x0, y - 7 * s, x0 + 1.5f * s, y + 2 * s, kInk);
    h.Rect(x0 + px - 1.5f * s, y - 7 * s, x0 + px, y + 2 * s, kInk);
    if (text)
      HudBuilder::Text(h.small, *font_small, x0 + px / 2 - static_cast<float>(font_small->Measure(label)) / 2,
                       y - 8 * s, label, kInk);
  }

  if (h.flat.empty() && h.small.empty() && h.large.empty()) return;
  g.glUseProgram(overlay.id);
  g.glUniform2f(U(overlay, "u_viewport"), static_cast<float>(options.width), static_cast<float>(options.height));
  g.glUniform1i(U(overlay, "u_tex"), 0);
  g.glActiveTexture(GL_TEXTURE0);
  g.glBindVertexArray(overlay_vao);
  g.glBindBuffer(GL_ARRAY_BUFFER, overlay_vbo);
  std::vector<float> all;
  all.reserve(h.flat.size() + h.small.size() + h.large.size());
  all.insert(all.end(), h.flat.begin(), h.flat.end());
  all.insert(all.end(), h.small.begin(), h.small.end());
  all.insert(all.end(), h.large.begin(), h.large.end());
  g.glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(all.size() * 4), all.data(), GL_STREAM_DRAW);
  const GLint n_flat = static_cast<GLint>(h.flat.size() / 8), n_small = static_cast<GLint>(h.small.size() / 8),
              n_large = static_cast<GLint>(h.large.size() / 8);
  g.glBindTexture(GL_TEXTURE_2D, tex_blank);
  if (n_flat) g.glDrawArrays(GL_TRIANGLES, 0, n_flat);
  if (n_small) {
    g.glBindTexture(GL_TEXTURE_2D, tex_small);
    g.glDrawArrays(GL_TRIANGLES, n_flat, n_small);
  }
  if (n_large) {
    g.glBindTexture(GL_TEXTURE_2D, tex_large);
    g.glDrawArrays(GL_TRIANGLES, n_flat + n_small, n_large);
  }
}

// ---- Public --------------------------------------------------------------

OffscreenRenderer::OffscreenRenderer(const RendererOptions& options) : impl_(std::make_unique<Impl>()) {
  if (options.width <= 0 || options.height <= 0 || options.width > 8192 || options.height > 8192)
    throw RenderError("renderer: image size " + std::to_string(options.width) + "x" + std::to_string(options.height) +
                      ": expected 1..8192 on each side");
  impl_->options = options;
  try {
    impl_->CreateContext();
    impl_->CreateFramebuffers();
    impl_->CreatePrograms();
    impl_->CreateShapes();
    impl_->CreateText();
    if (const GLenum e = impl_->gl->glGetError(); e != GL_NO_ERROR)
      throw RenderError("OpenGL error " + Hex(e) + " while setting up the renderer");
  } catch (...) {
    impl_->Destroy();
    throw;
  }
}

OffscreenRenderer::~OffscreenRenderer() { impl_->Destroy(); }

int OffscreenRenderer::width() const { return impl_->options.width; }
int OffscreenRenderer::height() const { return impl_->options.height; }
int OffscreenRenderer::samples() const { return impl_->samples; }
bool OffscreenRenderer::has_text() const { return impl_->font_small.has_value(); }
std::string OffscreenRenderer::gl_renderer() const { return impl_->renderer_name; }
long long OffscreenRenderer::last_triangles() const { return impl_->triangles; }

Image OffscreenRenderer::Render(const RenderScene& scene, const Camera& camera) {
  Image out;
  Render(scene, camera, out);
  return out;
}

void OffscreenRenderer::Render(const RenderScene& scene, const Camera& camera, Image& out) {
  Impl& m = *impl_;
  m.MakeCurrent();
  const GlApi& g = *m.gl;
  const int w = m.options.width, h = m.options.height;
  m.view = ComputeView(scene, camera, w, h);
  m.view_proj = (m.view.projection * m.view.view).cast<float>();
  // Perspective: P(2,2) = (f + n) / (n - f), P(2,3) = 2 f n / (n - f), so n = P(2,3) / (P(2,2) - 1).
  m.near_w = m.view.orthographic
                 ? 0.0f
                 : static_cast<float>(1.001 * m.view.projection(2, 3) / (m.view.projection(2, 2) - 1.0));
  // Seen from above, light from the upper right; in perspective from above
  // and behind the camera, a little to its side, so the faces in view are lit.
  m.light = Vec3(0.35f, 0.45f, 1.0f).normalized();
  if (!m.view.orthographic) {
    Eigen::Vector2d back = (m.view.eye - m.view.look_at).head<2>();
    if (back.norm() > 1e-9) {
      back.normalize();
      const Eigen::Vector2d side(-back.y(), back.x());
      const Eigen::Vector2d h = 0.6 * back + 0.35 * side;
      m.light = Vec3(static_cast<float>(h.x()), static_cast<float>(h.y()), 1.0f).normalized();
    }
  }
  m.triangles = 0;

  // The ground layer, single-sampled: ground, grid, patches, sensors,
  // trails, ghosts, in painter's order (their lines anti-alias themselves).
  g.glBindFramebuffer(GL_FRAMEBUFFER, m.fbo_resolve);
  g.glViewport(0, 0, w, h);
  const Colour& clear = scene.ground.colour;
  g.glClearColor(clear.r, clear.g, clear.b, 1.0f);
  g.glDepthMask(GL_TRUE);
  g.glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  g.glDisable(GL_CULL_FACE);
  g.glDisable(GL_DEPTH_TEST);
  g.glDepthFunc(GL_LESS);
  g.glEnable(GL_BLEND);
  g.glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  m.DrawGround(scene);
  m.DrawOverlays(scene);
  m.DrawTrails(scene);
  for (const Ghost& ghost : scene.ghosts) {
    const Mat4 at = Translate(ghost.position.x, ghost.position.y, 0) * Scale(ghost.radius, ghost.radius, 1);
    m.DrawShape(m.disc, at, WithAlpha(ghost.colour, 0.16f), false);
    m.DrawLines(m.lines_vao, m.circle_outline, at, ghost.colour, 1.8f);
    m.DrawLines(m.lines_vao, m.cross, at * Scale(0.55, 0.55, 1), ghost.colour, 1.3f);
  }

  // Bodies and obstacles over it, with depth, multisampled where they are.
  if (m.samples > 0) {
    m.DrawBodiesMultisampled(scene);
  } else {
    g.glEnable(GL_DEPTH_TEST);
    m.DrawBodies(scene);
  }

  // Text and panels, on the final image.
  g.glBindFramebuffer(GL_FRAMEBUFFER, m.fbo_resolve);
  g.glDisable(GL_DEPTH_TEST);
  m.DrawHud(scene);
  g.glBindFramebuffer(GL_READ_FRAMEBUFFER, m.fbo_resolve);
  g.glReadBuffer(GL_COLOR_ATTACHMENT0);
  g.glPixelStorei(GL_PACK_ALIGNMENT, 1);
  g.glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, m.readback.data());
  if (const GLenum e = g.glGetError(); e != GL_NO_ERROR)
    throw RenderError("OpenGL error " + Hex(e) + " while rendering a frame");
  if (out.width != w || out.height != h) out = Image(w, h);
  const std::size_t row = static_cast<std::size_t>(w) * 3;
  for (int y = 0; y < h; ++y)
    std::memcpy(out.rgb.data() + static_cast<std::size_t>(y) * row,
                m.readback.data() + static_cast<std::size_t>(h - 1 - y) * row, row);
}

}  // namespace formation::render

#if defined(__SANITIZE_ADDRESS__)
// Mesa keeps a few hundred bytes per OSMesa context it never frees; under
// LeakSanitizer (the sanitizer build only) every program that renders would
// otherwise fail at exit on a leak that is not its own.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }
#endif
