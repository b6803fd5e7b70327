// The scene: the ground layer (ground and grid, patches, sensor footprints,
// trails, ghosts) single-sampled in painter's order, then bodies and
// obstacles with depth, multisampled where they are on screen.
#include <algorithm>
#include <cmath>

#include "formation/render/mesh_loader.h"
#include "internal/renderer_impl.h"
#include "internal/scene_bounds.h"

namespace formation::render {

using internal::HudQuad, internal::kInk, internal::kPi, internal::kSky, internal::kWhite, internal::Mix, internal::NiceStep,
    internal::OnCircle, internal::PoseMatrix, internal::Scale, internal::Translate, internal::WithAlpha;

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
  auto angle = [&](int i) { return -span / 2 + span * i / n; };  // of rim point i, 0..n
  auto rim = [&](int i) { return OnCircle(angle(i)); };
  const Vec3 up(0, 0, 1);
  if (full) {
    // A full circle gets a band inside its rim only (a range circle often
    // covers the whole view, and filling it costs a full-screen pass).
    for (int i = 0; i < n; ++i)
      fan_surfaces.Quad(OnCircle(angle(i), 0.85), rim(i), rim(i + 1), OnCircle(angle(i + 1), 0.85), up);
  } else {
    // A wedge is filled: the polygon of its apex and rim points, cut into a
    // triangle from the apex to each quarter turn or less of the arc, and the
    // segment beyond that chord halved down to single rim pieces. The same
    // pixels as a fan from the apex, but without n slivers as long as the
    // range, which cost llvmpipe a pass over every tile they cross (two
    // wedges drawn as fans: 2.2 ms of a 10.4 ms frame).
    const auto split = [&](auto& self, int i, int j) -> void {
      if (j - i < 2) return;
      const int m = (i + j) / 2;
      fan_surfaces.Tri(rim(i), rim(m), rim(j), up);
      self(self, i, m);
      self(self, m, j);
    };
    const int parts = static_cast<int>(std::ceil(span / (kPi / 2) - 1e-9));
    for (int k = 0; k < parts; ++k) {
      const int i = k * n / parts, j = (k + 1) * n / parts;
      fan_surfaces.Tri(Vec3::Zero(), rim(i), rim(j), up);
      split(split, i, j);
    }
  }
  fan.fill.count = fan_surfaces.size() - fan.fill.first;
  fan.outline.first = fan_lines.size();
  for (int i = 0; i < n; ++i) fan_lines.Segment(rim(i), rim(i + 1));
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

void OffscreenRenderer::Impl::DrawGhosts(const RenderScene& scene) {
  for (const Ghost& ghost : scene.ghosts) {
    const Mat4 at = Translate(ghost.position.x, ghost.position.y, 0) * Scale(ghost.radius, ghost.radius, 1);
    DrawShape(disc, at, WithAlpha(ghost.colour, 0.16f), false);
    DrawLines(lines_vao, circle_outline, at, ghost.colour, 1.8f);
    DrawLines(lines_vao, cross, at * Scale(0.55, 0.55, 1), ghost.colour, 1.3f);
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
  CompositeBodies(rects);
}

}  // namespace formation::render
