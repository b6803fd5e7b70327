// GL objects that live as long as the renderer: shaders, framebuffers, the
// unit shapes; and their release.
#include <algorithm>
#include <cstdint>

#include "formation/render/render_error.h"
#include "internal/renderer_impl.h"

namespace formation::render {
namespace {

using internal::Hex, internal::kPi, internal::OnCircle;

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

}  // namespace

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
  readback.resize(static_cast<std::size_t>(options.width) * options.height * 4);  // RGBA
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

void OffscreenRenderer::Impl::Destroy() {
  if (!context) return;
  try {
    context->MakeCurrent();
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
  context.reset();  // frees every other object of the context
  gl = nullptr;
}

}  // namespace formation::render
