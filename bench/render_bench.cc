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
#include <memory>
#include <string>

#include "formation/render/log_replay.h"
#include "formation/render/offscreen_renderer.h"
#include "formation/render/render_error.h"
#include "formation/render/robot_visuals.h"
#include "formation/render/run_log.h"
#include "formation/render/video_writer.h"
#include "formation/worlds/run.h"
#include "formation/worlds/world_file.h"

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
