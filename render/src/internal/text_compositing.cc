// What goes over the scene: the multisampled bodies layer composited onto
// the ground layer, screen-space quads, and the text (title and time stamp,
// legend, scale bar) from FreeType glyph atlases.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "internal/renderer_impl.h"

namespace formation::render {

using internal::HudQuad, internal::kInk, internal::kPi, internal::Mix, internal::NiceStep, internal::WithAlpha;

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

void OffscreenRenderer::Impl::CompositeBodies(const std::vector<Rect>& rects) {
  const GlApi& g = *gl;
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
    char label[64];
    std::snprintf(label, sizeof label, "%g %.40s", length, scene.length_unit.c_str());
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

}  // namespace formation::render
