// Off-screen rendering throughput at 1280x720 (OSMesa llvmpipe): frames per
// second of the three-TurtleBot3 scene with meshes, and the share of a run's
// wall time spent rendering its 30 fps video. Results: BENCHMARKS.md.
//
// FORMATION_BENCH_DUMP=DIR writes the last frame of each frame benchmark to
// DIR/<name>.png, to look at what was measured.
#include <benchmark/benchmark.h>
#include <stdlib.h>  // mkdtemp
#include <time.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <utility>

#if FORMATION_BENCH_BARE_OSMESA
#define GL_GLEXT_PROTOTYPES 1  // libOSMesa exports every OpenGL entry point
#include <GL/osmesa.h>
#endif

#include "formation/render/camera.h"
#include "formation/render/log_replay.h"
#include "formation/render/mesh_loader.h"
#include "formation/render/offscreen_renderer.h"
#include "formation/render/render_error.h"
#include "formation/render/robot_visuals.h"
#include "formation/render/run_log.h"
#include "formation/render/video_writer.h"
#include "formation/worlds/run.h"
#include "formation/worlds/world_file.h"
#include "interleave.h"

namespace formation::render {
namespace {

const std::vector<MeshPart>* Burger() {
  static const std::vector<MeshPart> parts = [] {
    const std::string dir = FindTurtlebot3Dir();
    return dir.empty() ? std::vector<MeshPart>{} : Turtlebot3BurgerVisual(dir);
  }();
  return parts.empty() ? nullptr : &parts;
}

// CPU time of the whole process (every llvmpipe thread), s: with other load on
// the machine, wall time overstates the cost; this does not.
double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The bodies' mean axle position, m.
std::pair<double, double> Centroid(const RenderScene& scene) {
  double x = 0.0, y = 0.0;
  for (const Body& b : scene.bodies) {
    x += b.pose.x / static_cast<double>(scene.bodies.size());
    y += b.pose.y / static_cast<double>(scene.bodies.size());
  }
  return {x, y};
}

void Dump(const std::string& name, const Image& image) {
  const char* dir = std::getenv("FORMATION_BENCH_DUMP");
  if (!dir || !*dir) return;
  std::filesystem::create_directories(dir);
  WritePng((std::filesystem::path(dir) / (name + ".png")).string(), image);
}

// One iteration is one 1280x720 frame of the benchmark scene, read back to
// memory. Time advances 1/30 s per frame, so trails grow as in a video.
// Arg 0: multisampling (4: the default; 0: none). Arg 1: 1 meshes, 0 discs.
void BM_RenderFrame(benchmark::State& state) {
  const int samples = static_cast<int>(state.range(0));
  const bool meshes = state.range(1) != 0;
  BodyShape shape = SimpleShape{0.09, 0.19};
  if (meshes) {
    if (!Burger()) {
      state.SkipWithError("TurtleBot3 meshes not found (set FORMATION_TURTLEBOT3_DIR)");
      return;
    }
    shape = MeshShape{*Burger()};
  }
  std::unique_ptr<OffscreenRenderer> renderer;
  try {
    RendererOptions options;
    options.samples = samples;
    renderer = std::make_unique<OffscreenRenderer>(options);
  } catch (const RenderError& e) {
    state.SkipWithError(e.what());
    return;
  }
  Image frame;
  double t = 5.0;
  for (int i = 0; i < 3; ++i) renderer->Render(ThreeRobotScene(shape, t), TopDownCamera{}, frame);  // shaders JIT-compiled
  const double cpu0 = ProcessCpuSeconds();
  for (auto _ : state) {
    renderer->Render(ThreeRobotScene(shape, t), TopDownCamera{}, frame);
    t += 1.0 / 30.0;
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["cpu_ms"] = 1e3 * (ProcessCpuSeconds() - cpu0) / static_cast<double>(state.iterations());
  state.counters["triangles"] = static_cast<double>(renderer->last_triangles());
  state.counters["samples"] = renderer->samples();
  state.SetLabel(renderer->gl_renderer());
  Dump(std::string(meshes ? "burgers" : "discs") + "_samples" + std::to_string(samples), frame);
}
BENCHMARK(BM_RenderFrame)->Args({4, 1})->Args({0, 1})->Args({4, 0})->Unit(benchmark::kMillisecond)->UseRealTime();

// What each layer of the frame costs: the benchmark frame (burgers, 4x
// multisampling) with one layer left out, under a camera fixed on the
// formation (so that leaving a layer out does not move the view and the
// robots' size on screen). Arg: 0 the whole frame; 1 without the sensor
// wedges; 2 without the trails; 3 without the text (title, time, legend,
// scale bar); 4 without the patch, the obstacle and the ghosts; 5 without
// the robots; 6 the robots alone; 7 nothing (ground and grid only). The
// layer's cost is the whole frame's cpu_ms less the frame without it.
// Arg 1: multisampling (4, the default; 0 for the robots' share of it).
void BM_RenderFrameLayers(benchmark::State& state) {
  if (!Burger()) {
    state.SkipWithError("TurtleBot3 meshes not found");
    return;
  }
  const int variant = static_cast<int>(state.range(0));
  auto strip = [variant](RenderScene s) {
    switch (variant) {
      case 1: s.sensors.clear(); break;
      case 2: s.trails.clear(); break;
      case 3:
        s.title.clear();
        s.legend.clear();
        s.time = std::numeric_limits<double>::quiet_NaN();
        s.scale_bar = false;
        break;
      case 4:
        s.patches.clear();
        s.obstacles.clear();
        s.ghosts.clear();
        break;
      case 5: s.bodies.clear(); break;
      case 6: {
        RenderScene alone;
        alone.bodies = s.bodies;
        alone.scale_bar = false;
        return alone;
      }
      case 7: {
        RenderScene none;
        none.scale_bar = false;
        return none;
      }
      default: break;
    }
    return s;
  };
  TopDownCamera camera;  // 4.8 m x 2.7 m about the robots' centroid at t = 7.5 s
  const auto [cx, cy] = Centroid(ThreeRobotScene(MeshShape{*Burger()}, 7.5));
  camera.region = Region{cx - 2.4, cy - 1.6, cx + 2.4, cy + 1.1};
  RendererOptions options;
  options.samples = static_cast<int>(state.range(1));
  OffscreenRenderer renderer(options);
  Image frame;
  double t = 5.0;
  for (int i = 0; i < 3; ++i) renderer.Render(strip(ThreeRobotScene(MeshShape{*Burger()}, t)), camera, frame);
  const double cpu0 = ProcessCpuSeconds();
  for (auto _ : state) {
    renderer.Render(strip(ThreeRobotScene(MeshShape{*Burger()}, t)), camera, frame);
    t += 1.0 / 30.0;
    if (t > 10.0) t = 5.0;
  }
  state.counters["cpu_ms"] = 1e3 * (ProcessCpuSeconds() - cpu0) / static_cast<double>(state.iterations());
  state.counters["triangles"] = static_cast<double>(renderer.last_triangles());
  Dump("layers_" + std::to_string(variant) + "_samples" + std::to_string(options.samples), frame);
}
BENCHMARK(BM_RenderFrameLayers)
    ->ArgsProduct({benchmark::CreateDenseRange(0, 7, 1), {4}})->Args({6, 0})->Args({7, 0})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

#if FORMATION_BENCH_BARE_OSMESA
// What llvmpipe itself costs for a frame's triangles: a bare OSMesa context
// (OpenGL 3.3 core, none of the renderer's code) that clears 1280x720,
// draws the given triangles lit and depth-tested, without multisampling,
// and reads the frame back, as the renderer reads its own.
class BareOsMesaFrame {
 public:
  // xyz and normal per vertex, three vertices per triangle, in pixels
  // (x right, y up from the bottom left, z up to 1000).
  BareOsMesaFrame(int width, int height, const std::vector<float>& vertices)
      : width_(width), height_(height), colour_(static_cast<std::size_t>(width) * height * 4),
        readback_(colour_.size()), count_(static_cast<int>(vertices.size() / 6)) {
    const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                              OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    context_ = OSMesaCreateContextAttribs(attributes, nullptr);
    if (!context_ || !MakeCurrent()) throw RenderError("bare OSMesa: no OpenGL 3.3 core context");
    const char* vs =
        "#version 330 core\n"
        "layout(location = 0) in vec3 p; layout(location = 1) in vec3 n; uniform vec2 size; out vec3 normal;\n"
        "void main() { normal = n; gl_Position = vec4(2.0 * p.xy / size - 1.0, -p.z / 1000.0, 1.0); }\n";
    const char* fs =
        "#version 330 core\n"
        "in vec3 normal; out vec4 colour;\n"
        "void main() { float l = 0.35 + 0.65 * max(dot(normalize(normal), normalize(vec3(0.3, 0.2, 1.0))), 0.0);\n"
        "  colour = vec4(l * vec3(0.2, 0.45, 0.7), 1.0); }\n";
    const GLuint program = glCreateProgram();
    for (const auto& [type, text] : {std::pair{GL_VERTEX_SHADER, vs}, std::pair{GL_FRAGMENT_SHADER, fs}}) {
      const GLuint shader = glCreateShader(type);
      glShaderSource(shader, 1, &text, nullptr);
      glCompileShader(shader);
      glAttachShader(program, shader);
    }
    glLinkProgram(program);
    glUseProgram(program);
    glUniform2f(glGetUniformLocation(program, "size"), static_cast<float>(width), static_cast<float>(height));
    GLuint vao = 0, vbo = 0;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(float)), vertices.data(),
                  GL_STATIC_DRAW);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
    glEnableVertexAttribArray(0);
    glEnableVertexAttribArray(1);
    glEnable(GL_DEPTH_TEST);
    glViewport(0, 0, width, height);
    glClearColor(0.94f, 0.94f, 0.92f, 1.0f);
    if (glGetError() != GL_NO_ERROR) throw RenderError("bare OSMesa: an OpenGL error while setting up");
  }
  ~BareOsMesaFrame() {
    if (context_) OSMesaDestroyContext(context_);
  }
  BareOsMesaFrame(const BareOsMesaFrame&) = delete;
  BareOsMesaFrame& operator=(const BareOsMesaFrame&) = delete;

  void Draw() {
    MakeCurrent();
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glDrawArrays(GL_TRIANGLES, 0, count_);
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, readback_.data());
  }
  // The last frame, top row first.
  Image Frame() const {
    Image image(width_, height_);
    for (int y = 0; y < height_; ++y)
      for (int x = 0; x < width_; ++x)
        for (int c = 0; c < 3; ++c)
          image.rgb[(static_cast<std::size_t>(y) * width_ + x) * 3 + c] =
              readback_[(static_cast<std::size_t>(height_ - 1 - y) * width_ + x) * 4 + c];
    return image;
  }
  // Pixels of the last frame not of the clear colour (the triangles drawn).
  std::size_t DrawnPixels() const {
    std::size_t n = 0;
    for (std::size_t i = 0; i < readback_.size(); i += 4)
      n += readback_[i] != readback_[0] || readback_[i + 2] != readback_[2];
    return n;
  }

 private:
  bool MakeCurrent() { return OSMesaMakeCurrent(context_, colour_.data(), GL_UNSIGNED_BYTE, width_, height_); }

  int width_, height_;
  std::vector<unsigned char> colour_, readback_;
  int count_;
  OSMesaContext context_ = nullptr;
};

// The three burgers of `scene` as triangles for BareOsMesaFrame: each mesh
// part simplified so that the three robots together have about `triangles`,
// placed by the bodies' poses and drawn top-down at `pixels_per_metre`,
// centred on the bodies.
std::vector<float> BurgerTriangles(const RenderScene& scene, std::size_t triangles, double pixels_per_metre,
                                   int width, int height) {
  std::size_t full = 0;
  for (const Body& b : scene.bodies)
    for (const MeshPart& part : std::get<MeshShape>(b.shape).parts) full += part.mesh->triangle_count();
  const auto [cx, cy] = Centroid(scene);
  std::vector<float> out;
  for (const Body& b : scene.bodies) {
    const Eigen::Isometry3d body = Eigen::Translation3d(b.pose.x, b.pose.y, 0.0) *
                                   Eigen::AngleAxisd(b.pose.theta, Eigen::Vector3d::UnitZ());
    for (const MeshPart& part : std::get<MeshShape>(b.shape).parts) {
      const std::size_t share = std::max<std::size_t>(4, part.mesh->triangle_count() * triangles / full);
      const TriangleMesh m = SimplifyMesh(*part.mesh, share);
      const Eigen::Isometry3d placed = body * part.origin;
      for (std::uint32_t index : m.indices) {
        const Eigen::Vector3d p = placed * Eigen::Vector3d(m.positions[3 * index], m.positions[3 * index + 1],
                                                           m.positions[3 * index + 2]);
        const Eigen::Vector3d n = placed.rotation() * Eigen::Vector3d(m.normals[3 * index], m.normals[3 * index + 1],
                                                                      m.normals[3 * index + 2]);
        out.insert(out.end(), {static_cast<float>(0.5 * width + (p.x() - cx) * pixels_per_metre),
                               static_cast<float>(0.5 * height + (p.y() - cy) * pixels_per_metre),
                               static_cast<float>(p.z() * pixels_per_metre), static_cast<float>(n.x()),
                               static_cast<float>(n.y()), static_cast<float>(n.z())});
      }
    }
  }
  return out;
}

// The renderer's frame (BM_RenderFrame/4/1) against the same number of
// triangles through bare OSMesa (BareOsMesaFrame), in one run: blocks of
// frames alternate between the two. bare_over_frame is the median over
// blocks of the bare frame's time / the renderer's (1: the renderer costs
// only what llvmpipe needs for the triangles); wall time, both on the same
// two llvmpipe rasteriser threads. The bare frame's robots are drawn at the
// benchmark scene's scale (0.5 m = 132 pixels).
void BM_FrameOverBareOsMesa(benchmark::State& state) {
  if (!Burger()) {
    state.SkipWithError("TurtleBot3 meshes not found");
    return;
  }
  std::unique_ptr<OffscreenRenderer> renderer;
  std::unique_ptr<BareOsMesaFrame> bare;
  Image frame;
  double t = 5.0;
  try {
    renderer = std::make_unique<OffscreenRenderer>();
    for (int i = 0; i < 3; ++i) renderer->Render(ThreeRobotScene(MeshShape{*Burger()}, t), TopDownCamera{}, frame);
    const std::vector<float> triangles = BurgerTriangles(ThreeRobotScene(MeshShape{*Burger()}, t),
                                                         renderer->last_triangles(), 264.0, 1280, 720);
    bare = std::make_unique<BareOsMesaFrame>(1280, 720, triangles);
    for (int i = 0; i < 3; ++i) bare->Draw();
    state.counters["bare_triangles"] = static_cast<double>(triangles.size() / 18);
    state.counters["bare_pixels_drawn"] = static_cast<double>(bare->DrawnPixels());
    if (bare->DrawnPixels() < 1000) {
      state.SkipWithError("bare OSMesa drew no robots");
      return;
    }
  } catch (const RenderError& e) {
    state.SkipWithError(e.what());
    return;
  }
  const bench::Interleaved r = bench::Interleave(
      state, 20,
      [&] {
        renderer->Render(ThreeRobotScene(MeshShape{*Burger()}, t), TopDownCamera{}, frame);
        t += 1.0 / 30.0;
      },
      [&] { bare->Draw(); });
  state.counters["bare_over_frame"] = 1.0 / r.median_ratio;
  state.counters["frame_ms"] = 1e3 * r.a_seconds / (static_cast<double>(state.iterations()) * 20);
  state.counters["bare_ms"] = 1e3 * r.b_seconds / (static_cast<double>(state.iterations()) * 20);
  state.counters["frame_triangles"] = static_cast<double>(renderer->last_triangles());
  Dump("bare_osmesa", bare->Frame());
}
BENCHMARK(BM_FrameOverBareOsMesa)->UseManualTime()->MinTime(2.0)->Repetitions(3)->ReportAggregatesOnly(true);
#endif

// The same scene from the perspective chase camera.
void BM_RenderChaseFrame(benchmark::State& state) {
  if (!Burger()) {
    state.SkipWithError("TurtleBot3 meshes not found");
    return;
  }
  OffscreenRenderer renderer;
  Image frame;
  double t = 5.0;
  ChaseCamera chase;
  chase.target = "r1";
  for (int i = 0; i < 3; ++i) renderer.Render(ThreeRobotScene(MeshShape{*Burger()}, t), chase, frame);
  const double cpu0 = ProcessCpuSeconds();
  for (auto _ : state) {
    renderer.Render(ThreeRobotScene(MeshShape{*Burger()}, t), chase, frame);
    t += 1.0 / 30.0;
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["cpu_ms"] = 1e3 * (ProcessCpuSeconds() - cpu0) / static_cast<double>(state.iterations());
  Dump("burgers_chase", frame);
}
BENCHMARK(BM_RenderChaseFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

// One iteration loads and simplifies the burger's four STL files.
void BM_LoadBurgerMeshes(benchmark::State& state) {
  const std::string dir = FindTurtlebot3Dir();
  if (dir.empty()) {
    state.SkipWithError("TurtleBot3 meshes not found");
    return;
  }
  std::size_t triangles = 0;
  for (auto _ : state) {
    triangles = 0;
    for (const MeshPart& p : Turtlebot3BurgerVisual(dir)) triangles += p.mesh->triangle_count();
  }
  state.counters["triangles"] = static_cast<double>(triangles);
}
BENCHMARK(BM_LoadBurgerMeshes)->Unit(benchmark::kMillisecond)->Iterations(3);

// One iteration is worlds/default_kinematic.yaml (three burgers, 40 s) run to a log,
// then its 30 fps video rendered from the log with burger meshes (no plots,
// no snapshots). Reports the wall time of each part and the share of the
// whole spent drawing frames (render_share) and on the video overall,
// drawing plus handing frames to ffmpeg and waiting for it (video_share).
void BM_RunThenVideo(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  if (FindProgram("ffmpeg").empty()) {
    state.SkipWithError("ffmpeg not found");
    return;
  }
  const WorldSpec world = LoadWorldFile(std::string(FORMATION_SOURCE_DIR) + "/worlds/default_kinematic.yaml");
  char tmpl[] = "/tmp/formation_render_bench_XXXXXX";
  const char* made = mkdtemp(tmpl);
  if (!made) {
    state.SkipWithError("mkdtemp failed");
    return;
  }
  const std::string dir = made;
  double run_s = 0, replay_s = 0, render_s = 0, encode_s = 0, encoder_cpu_s = 0;
  int frames = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    RunOptions run;
    run.out_dir = dir;
    run.progress = false;
    RunWorld(world, run);
    const auto t1 = Clock::now();
    const RunLog log = ReadRunLog(dir + "/log.csv");
    ReplayOptions options;
    options.plots = false;
    options.snapshots = false;
    options.require_video = true;
    if (const char* preset = std::getenv("FORMATION_BENCH_PRESET"); preset && *preset) options.video_preset = preset;
    if (Burger())
      for (const RobotSpec& r : world.robots) options.visuals[r.body.name] = *Burger();
    const ReplayResult result = ReplayLog(log, &world, dir, options);
    const auto t2 = Clock::now();
    run_s += std::chrono::duration<double>(t1 - t0).count();
    replay_s += std::chrono::duration<double>(t2 - t1).count();
    render_s += result.render_seconds;
    encode_s += result.encode_seconds;
    encoder_cpu_s += result.encoder_cpu_seconds;
    frames = result.video_frames;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["run_s"] = run_s / n;
  state.counters["video_s"] = replay_s / n;
  state.counters["draw_s"] = render_s / n;
  state.counters["encode_s"] = encode_s / n;  // waiting for the encoder
  state.counters["encoder_cpu_s"] = encoder_cpu_s / n;  // ffmpeg's processor time
  state.counters["frames"] = frames;
  state.counters["render_share"] = render_s / (run_s + replay_s);
  state.counters["video_share"] = replay_s / (run_s + replay_s);
  state.counters["video_fps"] = frames * n / replay_s;
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_RunThenVideo)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
}  // namespace formation::render

BENCHMARK_MAIN();
