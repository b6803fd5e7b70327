// Frame readback: the finished frame from the output framebuffer into an
// Image (GL's rows run bottom to top, the image's top to bottom).
#include <cstring>

#include "formation/render/render_error.h"
#include "internal/renderer_impl.h"

namespace formation::render {

void OffscreenRenderer::Impl::ReadFrame(Image& out) {
  const GlApi& g = *gl;
  const int w = options.width, h = options.height;
  g.glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_resolve);
  g.glReadBuffer(GL_COLOR_ATTACHMENT0);
  // RGBA, the framebuffer's own layout: Mesa copies it as it is, where RGB
  // costs a conversion per pixel inside glReadPixels.
  g.glPixelStorei(GL_PACK_ALIGNMENT, 4);
  g.glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, readback.data());
  if (const GLenum e = g.glGetError(); e != GL_NO_ERROR)
    throw RenderError("OpenGL error " + internal::Hex(e) + " while rendering a frame");
  if (out.width != w || out.height != h) out = Image(w, h);
  const std::size_t row = static_cast<std::size_t>(w) * 3, rgba_row = static_cast<std::size_t>(w) * 4;
  for (int y = 0; y < h; ++y) {
    const unsigned char* src = readback.data() + static_cast<std::size_t>(h - 1 - y) * rgba_row;
    unsigned char* dst = out.rgb.data() + static_cast<std::size_t>(y) * row;
    for (int x = 0; x < w; ++x, src += 4, dst += 3) dst[0] = src[0], dst[1] = src[1], dst[2] = src[2];
  }
}

}  // namespace formation::render
