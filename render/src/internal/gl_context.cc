#include "internal/gl_context.h"

#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "formation/render/render_error.h"

namespace formation::render::internal {
namespace {

std::unique_ptr<GlContext> Create(GlBackend backend, const RendererOptions& options) {
  std::unique_ptr<GlContext> context = backend == GlBackend::kEgl
                                           ? CreateEglContext(options.egl_library)
                                           : CreateOsMesaContext(options.osmesa_library, options.width, options.height);
  const GlApi& gl = context->gl();
  const char* version = reinterpret_cast<const char*>(gl.glGetString(GL_VERSION));
  int major = 0, minor = 0;
  if (!version || std::sscanf(version, "%d.%d", &major, &minor) != 2 || major * 10 + minor < 33)
    throw RenderError(std::string(GlBackendName(backend)) + " gives OpenGL " + (version ? version : "?") +
                      "; the renderer needs 3.3 (Mesa 20 or newer)");
  return context;
}

}  // namespace

std::unique_ptr<GlContext> CreateGlContext(const RendererOptions& options) {
  GlBackend backend = options.backend;
  if (backend == GlBackend::kAuto) {
    if (const char* env = std::getenv("FORMATION_GL"); env && *env) {
      const std::string_view v = env;
      if (v == "egl") backend = GlBackend::kEgl;
      else if (v == "osmesa") backend = GlBackend::kOsMesa;
      else if (v != "auto")
        throw RenderError("FORMATION_GL=" + std::string(v) + ": expected osmesa, egl or auto");
    }
  }
  if (backend == GlBackend::kAuto) {
    // Naming an OSMesa library chooses OSMesa.
    const char* named = std::getenv("FORMATION_OSMESA");
    if (!options.osmesa_library.empty() || (named && *named)) backend = GlBackend::kOsMesa;
  }
  if (backend != GlBackend::kAuto) return Create(backend, options);
  // OSMesa first (the tested default on Debian 12), then EGL (current Mesa has no OSMesa).
  std::string osmesa_error;
  if (OsMesaBuilt()) {
    try {
      return Create(GlBackend::kOsMesa, options);
    } catch (const RenderError& e) {
      osmesa_error = e.what();
    }
  }
  if (!EglBuilt()) throw RenderError(osmesa_error);
  try {
    return Create(GlBackend::kEgl, options);
  } catch (const RenderError& e) {
    if (osmesa_error.empty()) throw;
    throw RenderError("off-screen rendering needs OSMesa or EGL, and neither works: " + osmesa_error + "; " + e.what());
  }
}

}  // namespace formation::render::internal

#if defined(__SANITIZE_ADDRESS__)
// Mesa keeps a few hundred bytes per context it never frees (OSMesa, and the
// EGL driver's screen); under LeakSanitizer (the sanitizer build only) every
// program that renders would otherwise fail at exit on a leak that is not its own.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libOSMesa.so\nleak:libEGL_mesa.so\nleak:swrast_dri.so\nleak:libgallium\nleak:libLLVM\n";
}
#endif
