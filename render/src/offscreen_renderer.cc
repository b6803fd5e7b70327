// The renderer's public face: setup, the frame's passes in order, and what
// it reports. The passes live in internal/: the GL context (gl_context.cc,
// osmesa_context.cc, egl_context.cc), GL objects (renderer_setup.cc), the
// scene (scene_drawing.cc), text and compositing (text_compositing.cc) and
// frame readback (frame_readback.cc).
#include "formation/render/offscreen_renderer.h"

#include <string>

#include "formation/render/render_error.h"
#include "internal/renderer_impl.h"

namespace formation::render {
namespace {

std::string GlString(const internal::GlApi& gl, GLenum name) {
  const char* s = reinterpret_cast<const char*>(gl.glGetString(name));
  return s ? s : "unknown";
}

}  // namespace

const char* GlBackendName(GlBackend backend) {
  switch (backend) {
    case GlBackend::kAuto: return "auto";
    case GlBackend::kOsMesa: return "osmesa";
    case GlBackend::kEgl: return "egl";
  }
  return "auto";
}

bool GlBackendBuilt(GlBackend backend) {
  switch (backend) {
    case GlBackend::kAuto: return internal::OsMesaBuilt() || internal::EglBuilt();
    case GlBackend::kOsMesa: return internal::OsMesaBuilt();
    case GlBackend::kEgl: return internal::EglBuilt();
  }
  return false;
}

GlBackend ParseGlBackend(const std::string& name) {
  if (name == "auto") return GlBackend::kAuto;
  if (name == "osmesa") return GlBackend::kOsMesa;
  if (name == "egl") return GlBackend::kEgl;
  throw RenderError("GL backend '" + name + "': expected auto, osmesa or egl");
}

OffscreenRenderer::OffscreenRenderer(const RendererOptions& options) : impl_(std::make_unique<Impl>()) {
  if (options.width <= 0 || options.height <= 0 || options.width > 8192 || options.height > 8192)
    throw RenderError("renderer: image size " + std::to_string(options.width) + "x" + std::to_string(options.height) +
                      ": expected 1..8192 on each side");
  impl_->options = options;
  try {
    impl_->context = internal::CreateGlContext(options);
    impl_->gl = &impl_->context->gl();
    impl_->renderer_name = GlString(*impl_->gl, GL_RENDERER);
    impl_->CreateFramebuffers();
    impl_->CreatePrograms();
    impl_->CreateShapes();
    impl_->CreateText();
    if (const GLenum e = impl_->gl->glGetError(); e != GL_NO_ERROR)
      throw RenderError("OpenGL error " + internal::Hex(e) + " while setting up the renderer");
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
GlBackend OffscreenRenderer::backend() const { return impl_->context->backend(); }
long long OffscreenRenderer::last_triangles() const { return impl_->triangles; }

Image OffscreenRenderer::Render(const RenderScene& scene, const Camera& camera) {
  Image out;
  Render(scene, camera, out);
  return out;
}

void OffscreenRenderer::Render(const RenderScene& scene, const Camera& camera, Image& out) {
  Impl& m = *impl_;
  m.context->MakeCurrent();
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
  m.DrawGhosts(scene);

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
  m.ReadFrame(out);
}

}  // namespace formation::render
