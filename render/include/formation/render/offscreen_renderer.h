// Off-screen OpenGL rendering with no display: through OSMesa (llvmpipe),
// or through EGL on Mesa's surfaceless platform (llvmpipe, or a GPU when
// there is one), chosen when the renderer is made. The libraries are loaded
// then (dlopen), so a machine without them gets a RenderError saying what to
// install, and programs that never render do not need them at all. Both
// backends give the same pictures.
//
// Geometry lives in GPU buffers: unit shapes and meshes are uploaded once
// (meshes keyed by their shared TriangleMesh, at levels of detail chosen by
// their size on screen), trails grow by appending only their new points; a
// frame sends only matrices, colours and the text. Bodies and obstacles are
// multisampled where they are on screen; lines anti-alias themselves.
#pragma once

#include <memory>
#include <string>

#include "formation/render/camera.h"
#include "formation/render/image.h"
#include "formation/render/scene.h"

namespace formation::render {

// kAuto: $FORMATION_GL (osmesa, egl) when set; OSMesa when a library for it
// is named; else OSMesa when it loads (the default on Debian 12), then EGL.
enum class GlBackend { kAuto, kOsMesa, kEgl };
const char* GlBackendName(GlBackend backend);  // "auto", "osmesa", "egl"
// Throws RenderError listing the names for anything but auto, osmesa and egl.
GlBackend ParseGlBackend(const std::string& name);
// Whether this build has the backend (its headers were found when it was built).
bool GlBackendBuilt(GlBackend backend);

struct RendererOptions {
  int width = 1280;
  int height = 720;
  int samples = 4;             // multisample anti-aliasing; 0 or 1: none; clipped to what GL offers
  GlBackend backend = GlBackend::kAuto;
  std::string osmesa_library;  // empty: libOSMesa.so.8, .so.6, .so (or $FORMATION_OSMESA)
  std::string egl_library;     // empty: libEGL.so.1 (or $FORMATION_EGL)
  std::string font;            // a TrueType file; empty: $FORMATION_FONT, then DejaVu Sans
};

class OffscreenRenderer {
 public:
  // Throws RenderError when no GL library can be loaded or the context or its
  // framebuffers cannot be made. A missing font is a warning (no text).
  explicit OffscreenRenderer(const RendererOptions& options = {});
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  Image Render(const RenderScene& scene, const Camera& camera);
  // The same into an image the caller keeps (no allocation after the first frame).
  void Render(const RenderScene& scene, const Camera& camera, Image& out);

  int width() const;
  int height() const;
  int samples() const;            // what is in use
  bool has_text() const;          // false when no font was found
  std::string gl_renderer() const;  // e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  GlBackend backend() const;        // the one in use: kOsMesa or kEgl
  // Triangles drawn in the last frame (meshes and shapes), for benchmarks.
  long long last_triangles() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace formation::render
