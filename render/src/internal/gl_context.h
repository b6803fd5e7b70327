// The OpenGL context the renderer draws in: OSMesa (Mesa's off-screen
// library, removed from Mesa in 25.1) or EGL on Mesa's surfaceless platform
// (no display; llvmpipe, or a GPU's render node when there is one). Both
// libraries are opened at run time (dlopen), so the build needs neither and
// a machine without one gets a RenderError saying what to install. The
// renderer draws into its own framebuffer objects, so neither context needs
// a window-system surface.
#pragma once

#include <memory>
#include <string>

#include "formation/render/offscreen_renderer.h"
#include "internal/gl_api.h"

namespace formation::render::internal {

class GlContext {
 public:
  virtual ~GlContext() = default;
  // Throws RenderError when the context cannot be made current.
  virtual void MakeCurrent() = 0;
  const GlApi& gl() const { return gl_; }
  GlBackend backend() const { return backend_; }
  const std::string& library() const { return library_; }  // what was loaded

 protected:
  GlApi gl_;
  GlBackend backend_ = GlBackend::kOsMesa;
  std::string library_;
};

// The context `options.backend` asks for, current, with OpenGL 3.3 core (or
// compatibility >= 3.3). kAuto: $FORMATION_GL (osmesa or egl) when set; OSMesa
// when an OSMesa library is named (options.osmesa_library or $FORMATION_OSMESA);
// else OSMesa if it loads, then EGL. Throws RenderError saying what to install.
std::unique_ptr<GlContext> CreateGlContext(const RendererOptions& options);

// Each backend alone (throw RenderError); false from the *Built() functions
// when this build lacks the backend's headers.
std::unique_ptr<GlContext> CreateOsMesaContext(const std::string& library, int width, int height);
std::unique_ptr<GlContext> CreateEglContext(const std::string& library);
bool OsMesaBuilt();
bool EglBuilt();

}  // namespace formation::render::internal
