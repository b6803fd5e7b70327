// Off-screen OpenGL rendering through OSMesa (llvmpipe): no display, no GPU.
// libOSMesa is loaded when a renderer is created, so a machine without it
// gets a RenderError saying what to install, and programs that never render
// do not need it at all.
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

struct RendererOptions {
  int width = 1280;
  int height = 720;
  int samples = 4;             // multisample anti-aliasing; 0 or 1: none; clipped to what GL offers
  std::string osmesa_library;  // empty: libOSMesa.so.8, .so.6, .so (or $FORMATION_OSMESA)
  std::string font;            // a TrueType file; empty: $FORMATION_FONT, then DejaVu Sans
};

class OffscreenRenderer {
 public:
  // Throws RenderError when OSMesa cannot be loaded or the context or its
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
  // Triangles drawn in the last frame (meshes and shapes), for benchmarks.
  long long last_triangles() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace formation::render
