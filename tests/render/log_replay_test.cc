// Replaying a run's log: poses between rows, trails of the path so far,
// ghost markers where each link wants its follower's point C (l-psi, l-l
// and leader-obstacle), obstacles, and the files a replay writes: snapshots,
// a video with the expected frames and duration, and plots.
#include "formation/render/log_replay.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>

#include "formation/render/image.h"
#include "formation/render/mesh_loader.h"
#include "formation/render/render_error.h"
#include "formation/render/video_writer.h"
#include "formation/worlds/run.h"
#include "formation/worlds/world_file.h"

namespace formation::render {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;

// Three robots: r1 leads on a circle, r2 keeps l-psi to r1, r3 l-l to both.
constexpr const char* kWorld = R"(
engine: kinematic
time_step: 0.01
duration: 2
log_rate: 50
robots:
  - name: r1
    pose: [0, 0, 0]
    trajectory: {type: circle, v: 0.2, radius: 2.0}
  - name: r2
    pose: [-0.5, 0.4, 0]
    d: 0.05
    sensor: {range_max: 2.0, fov: 2*pi/3}
  - name: r3
    pose: [-0.4, -0.5, 0]
    d: 0.05
    sensor: {}
formation:
  - follower: r2
    leader: r1
    desired: {l: 0.5, psi: 2*pi/3}
    controller: {type: first_order, variant: lyapunov, lambda: [1, 1]}
  - follower: r3
    leaders: [r1, r2]
    desired: {l13: 0.5, l23: 0.866}
    controller: {type: first_order, variant: lyapunov, lambda: [1, 1]}
)";

// Two rows: poses chosen so that the geometry can be checked by hand.
constexpr const char* kLog =
    "t,r1.x,r1.y,r1.theta,r2.x,r2.y,r2.theta,r3.x,r3.y,r3.theta\n"
    "0,1,2,0.3,0.5,2.4,0.1,0.6,1.5,0\n"
    "1,2,2,3.1,1.5,2.4,-3.1,1.6,1.5,0\n";

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("formation_render_replay_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

const Ghost& GhostOf(const RenderScene& s, const std::string& body) {
  for (const Ghost& g : s.ghosts)
    if (g.body == body) return g;
  throw std::runtime_error("no ghost for " + body);
}

TEST(LogScene, GhostOfAnLPsiLinkIsWhereItWantsPointC) {
  const WorldSpec world = ParseWorld(kWorld, "world.yaml");
  const RunLog log = ParseRunLog(kLog, "log.csv");
  const LogScene scenes(log, &world, ReplayOptions{});
  const RenderScene s = scenes.At(0.0);
  const Ghost& g = GhostOf(s, "r2");
  // C_2 desired = P_1 + l (cos(th_1 + psi), sin(th_1 + psi)).
  EXPECT_NEAR(g.position.x, 1.0 + 0.5 * std::cos(0.3 + 2 * kPi / 3), 1e-12);
  EXPECT_NEAR(g.position.y, 2.0 + 0.5 * std::sin(0.3 + 2 * kPi / 3), 1e-12);
  EXPECT_EQ(s.bodies.size(), 3u);
  EXPECT_TRUE(s.obstacles.empty());
}

TEST(LogScene, GhostOfAnLLLinkKeepsBothDistancesNearTheFollower) {
  const WorldSpec world = ParseWorld(kWorld, "world.yaml");
  const RunLog log = ParseRunLog(kLog, "log.csv");
  const RenderScene s = LogScene(log, &world, ReplayOptions{}).At(0.0);
  const Ghost& g = GhostOf(s, "r3");
  EXPECT_NEAR(std::hypot(g.position.x - 1.0, g.position.y - 2.0), 0.5, 1e-9);    // l13 to r1's axle
  EXPECT_NEAR(std::hypot(g.position.x - 0.5, g.position.y - 2.4), 0.866, 1e-9);  // l23 to r2's axle
  // Of the two intersections, the one nearer r3's C = (0.65, 1.5): below the leaders.
  EXPECT_LT(g.position.y, 2.0);
}

TEST(LogScene, InterpolatesPosesAndKeepsThePathSoFar) {
  const WorldSpec world = ParseWorld(kWorld, "world.yaml");
  const RunLog log = ParseRunLog(kLog, "log.csv");
  const LogScene scenes(log, &world, ReplayOptions{});
  EXPECT_DOUBLE_EQ(scenes.t_begin(), 0.0);
  EXPECT_DOUBLE_EQ(scenes.t_end(), 1.0);
  const Pose2 half = scenes.PoseAt(0, 0.5);
  EXPECT_NEAR(half.x, 1.5, 1e-12);
  EXPECT_NEAR(half.theta, 1.7, 1e-12);
  // r2 turns from 0.1 to -3.1 rad the short way: +3.08 rad through pi/2, not -3.2.
  const double r2_theta = 0.1 + 0.5 * (2 * kPi - 3.2);
  EXPECT_NEAR(scenes.PoseAt(1, 0.5).theta, r2_theta, 1e-12);
  const RenderScene s = scenes.At(0.5);
  ASSERT_EQ(s.trails.size(), 3u);
  const Trail& t = s.trails[0];
  ASSERT_EQ(t.points.size(), 2u);  // the first row, then where r1 is now
  EXPECT_DOUBLE_EQ(t.points.front().x, 1.0);
  EXPECT_DOUBLE_EQ(t.points.back().x, 1.5);
  EXPECT_DOUBLE_EQ(s.time, 0.5);
  // Robot discs scale with the formation: 0.1 x the smallest desired distance.
  EXPECT_NEAR(scenes.robot_radius(), 0.05, 1e-12);
  // Sensor wedges: r2 has a range and a field of view; r3's ideal sensor shows nothing.
  ASSERT_EQ(s.sensors.size(), 1u);
  EXPECT_EQ(s.sensors[0].body, "r2");
  EXPECT_NEAR(s.sensors[0].fov, 2 * kPi / 3, 1e-12);
  EXPECT_NEAR(s.sensors[0].apex.x, 1.0 + 0.05 * std::cos(r2_theta), 1e-12);  // at C
  // Legend: each robot with its role, then the symbols.
  EXPECT_EQ(s.legend[0].label, "r1: leader (circle)");
  EXPECT_EQ(s.legend[1].label, "r2: l-psi to r1 (first_order, lyapunov)");
  EXPECT_EQ(s.legend[2].label, "r3: l-l to r1, r2 (first_order, lyapunov)");
}

TEST(LogScene, ALeaderObstacleLinkAimsBetweenLeaderAndObstacle) {
  const WorldSpec world = ParseWorld(R"(
engine: kinematic
duration: 1
robots:
  - name: lead
    pose: [0, 0, 0]
    trajectory: {type: constant, v: 1}
  - name: f
    pose: [-2, 3, 0]
    d: 0.5
    sensor: {}
obstacles:
  - name: rock
    pose: [-3, 6, 0]
    radius: 0.5
formation:
  - follower: f
    leader: lead
    desired: {l: 4, psi: 2*pi/3}
    controller: {type: first_order}
    avoid:
      obstacles: [rock]
      trigger_range: 4.1
      release_range: 6
      desired: {l13: 4, l23: 4}
)",
                                     "avoid.yaml");
  const RunLog log = ParseRunLog(
      "t,lead.x,lead.y,lead.theta,f.x,f.y,f.theta,rock.x,rock.y,rock.theta,f.mode\n"
      "0,0,0,0,-2,3,0,-3,6,0,leader_follower\n"
      "1,1,0,0,-1,3,0,-3,5,0,leader_obstacle\n",
      "log.csv");
  const LogScene scenes(log, &world, ReplayOptions{});
  const RenderScene before = scenes.At(0.0), after = scenes.At(1.0);
  EXPECT_EQ(before.bodies.size(), 2u);  // the rock is an obstacle, not a robot
  ASSERT_EQ(before.obstacles.size(), 1u);
  EXPECT_DOUBLE_EQ(before.obstacles[0].radius, 0.5);
  EXPECT_NEAR(GhostOf(before, "f").position.x, 4 * std::cos(2 * kPi / 3), 1e-12);  // l-psi
  const Ghost& g = GhostOf(after, "f");
  EXPECT_NEAR(std::hypot(g.position.x - 1.0, g.position.y), 4.0, 1e-9);        // l13 to the leader
  EXPECT_NEAR(std::hypot(g.position.x + 3.0, g.position.y - 5.0), 4.0, 1e-9);  // l23 to the rock
  EXPECT_NE(after.legend[1].label.find("avoiding"), std::string::npos) << after.legend[1].label;
  EXPECT_EQ(before.legend[1].label.find("avoiding"), std::string::npos) << before.legend[1].label;
}

TEST(LogScene, APhysicsWorldGivesShadedFrictionPatchesAndSolidObstacles) {
  const WorldSpec world = ParseWorld(R"(
engine: bullet
duration: 1
ground:
  friction: 1.0
  patches:
    - {name: ice, x_min: 1, y_min: -1, x_max: 3, y_max: 1, friction: 0.05}
    - {name: rubber, x_min: -3, y_min: -1, x_max: -1, y_max: 1, friction: 1.8}
robots:
  - name: r1
    urdf: turtlebot3_burger
    pose: [0, 0, 0]
    trajectory: {type: constant, v: 0.1}
obstacles:
  - name: crate
    pose: [0, 2, 0.3]
    shape: {type: box, size: [0.4, 0.2, 0.5]}
)",
                                     "physics.yaml");
  const RunLog log = ParseRunLog("t,r1.x,r1.y,r1.theta,crate.x,crate.y,crate.theta\n0,0,0,0,0,2,0.3\n", "log.csv");
  const RenderScene s = LogScene(log, &world, ReplayOptions{}).At(0.0);
  ASSERT_EQ(s.patches.size(), 2u);
  EXPECT_DOUBLE_EQ(s.patches[0].x_min, 1.0);
  EXPECT_GT(s.patches[0].colour.b, s.patches[0].colour.r);  // slippery: blue
  EXPECT_GT(s.patches[1].colour.r, s.patches[1].colour.b);  // grippy: brown
  bool listed = false;
  for (const LegendEntry& e : s.legend) listed = listed || e.label == "ice: friction 0.05 (ground 1)";
  EXPECT_TRUE(listed);
  ASSERT_EQ(s.obstacles.size(), 1u);
  EXPECT_EQ(s.obstacles[0].kind, Obstacle::Kind::kBox);
  EXPECT_DOUBLE_EQ(s.obstacles[0].size_x, 0.4);
  EXPECT_DOUBLE_EQ(s.obstacles[0].height, 0.5);
  EXPECT_DOUBLE_EQ(s.obstacles[0].pose.theta, 0.3);
}

TEST(LogScene, WithoutAWorldDrawsTheLoggedRobots) {
  const RunLog log = ParseRunLog(kLog, "log.csv");
  const RenderScene s = LogScene(log, nullptr, ReplayOptions{}).At(0.25);
  EXPECT_EQ(s.bodies.size(), 3u);
  EXPECT_TRUE(s.ghosts.empty());
  EXPECT_THROW(LogScene(ParseRunLog("t,a.x\n0,1\n", "log.csv"), nullptr, ReplayOptions{}), RenderError);
}

TEST(LogScene, ALogFromAnotherWorldIsAnError) {
  const WorldSpec world = ParseWorld(kWorld, "world.yaml");
  const RunLog other = ParseRunLog("t,q.x,q.y,q.theta\n0,0,0,0\n", "log.csv");
  try {
    LogScene(other, &world, ReplayOptions{});
    FAIL();
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("no column r1.x"), std::string::npos) << e.what();
  }
}

// A robot keeps its role colour whatever its mesh says: one whose parts all
// carry their own (URDF) colours is tinted towards its body colour; one whose
// largest part takes the body colour (the burger's base) is not; the legend
// shows the body colour; blank (NaN) poses are left out of the trail.
TEST(LogScene, MeshRobotsKeepTheirRoleColourAndTheLegendMatches) {
  const WorldSpec world = ParseWorld(kWorld, "w.yaml");
  RunLog log = ParseRunLog(std::string(kLog) + "2,,,,2.5,2.4,-3.1,2.6,1.5,0\n", "log.csv");
  auto part = [](double size, bool body, bool vertex_colours = false) {
    MeshPart p;
    TriangleMesh mesh = BoxMesh(size, size, size);
    if (vertex_colours) mesh.colours.assign(mesh.positions.size(), 1.0f);
    p.mesh = std::make_shared<const TriangleMesh>(std::move(mesh));
    p.colour = {1.0f, 1.0f, 1.0f, 1.0f};
    p.use_body_colour = body;
    return p;
  };
  ReplayOptions o;
  o.visuals["r1"] = {part(0.2, false, true), part(0.05, false)};  // a URDF colouring every part
  o.visuals["r2"] = {part(0.2, true), part(0.05, false)};         // the large part in the body colour
  o.visuals["r3"] = {part(0.05, true), part(0.2, false)};         // only a small part in the body colour
  const LogScene scenes(log, &world, o);
  const RenderScene scene = scenes.At(1.0);
  ASSERT_EQ(scene.bodies.size(), 3u);
  const float tints[3] = {kRoleTint, 0.0f, kRoleTint};
  for (int i = 0; i < 3; ++i) {
    const Body& b = scene.bodies[i];
    const auto& parts = std::get<MeshShape>(b.shape).parts;
    const Colour& drawn = parts[1].colour;  // white in the URDF
    EXPECT_NEAR(drawn.r, 1.0f + (b.colour.r - 1.0f) * tints[i], 1e-6) << b.name;
    EXPECT_NEAR(drawn.b, 1.0f + (b.colour.b - 1.0f) * tints[i], 1e-6) << b.name;
    EXPECT_EQ(scene.legend[i].symbol, LegendEntry::Symbol::kBody);
    EXPECT_EQ(scene.legend[i].colour.r, b.colour.r);
    EXPECT_EQ(scene.legend[i].colour.g, b.colour.g);
  }
  // Vertex colours are tinted in a copy; the visual given stays as it was.
  const auto& r1 = std::get<MeshShape>(scene.bodies[0].shape).parts[0];
  EXPECT_NEAR(r1.mesh->colours[0], 1.0f + (scene.bodies[0].colour.r - 1.0f) * kRoleTint, 1e-6);
  EXPECT_EQ(o.visuals["r1"][0].mesh->colours[0], 1.0f);
  // r1's pose is blank at t = 2: its trail ends at the last pose it had.
  const RenderScene last = scenes.At(2.0);
  for (const Point2& p : last.trails[0].points) EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y));
}

TEST(VideoFrameCount, OneFrameAtTheStartThenOnePerIntervalToTheEnd) {
  EXPECT_EQ(VideoFrameCount(0.0, 2.0, 10.0, 1.0), 21);
  EXPECT_EQ(VideoFrameCount(0.0, 40.0, 30.0, 1.0), 1201);
  EXPECT_EQ(VideoFrameCount(0.0, 40.0, 30.0, 4.0), 301);
  EXPECT_EQ(VideoFrameCount(0.0, 0.0, 30.0, 1.0), 1);
  EXPECT_EQ(VideoFrameCount(0.0, 1.0, 0.0, 1.0), 0);
  // Beyond the limit: one more than it, never an overflow.
  EXPECT_EQ(VideoFrameCount(0.0, 1e6, 240.0, 1e-3), kMaxVideoFrames + 1);
  EXPECT_EQ(VideoFrameCount(0.0, (kMaxVideoFrames - 1) / 30.0, 30.0, 1.0), kMaxVideoFrames);
}

// A video longer than the limit is refused before anything is drawn or written.
TEST(VideoFrameCount, AVideoBeyondTheLimitIsAnErrorBeforeAnyFile) {
  const fs::path dir = fs::temp_directory_path() / ("formation_log_replay_long_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const RunLog log = ParseRunLog("t,r1.x,r1.y,r1.theta\n0,0,0,0\n100000,1,0,0\n", "log.csv");
  ReplayOptions o;
  o.plots = false;
  o.fps = 30.0;  // 3,000,001 frames
  try {
    ReplayLog(log, nullptr, dir.string(), o);
    ADD_FAILURE() << "no error";
  } catch (const RenderError& e) {
    EXPECT_STREQ(e.what(), "video.mp4: 100000 s of run at speed 1 and 30 fps would take more than 1000000 frames; "
                           "raise --speed, lower --fps or pass --no-video");
  }
  EXPECT_FALSE(fs::exists(dir));
}

// The end-to-end replay of a real (short) run, small and fast.
class Replay : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    world_ = ParseWorld(kWorld, "replay_world.yaml");
    RunOptions run;
    run.out_dir = dir_.string();
    run.progress = false;
    RunWorld(world_, run);
    log_ = ReadRunLog((dir_ / "log.csv").string());
    options_.renderer.width = 320;
    options_.renderer.height = 180;
    options_.fps = 10.0;
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  WorldSpec world_;
  RunLog log_;
  ReplayOptions options_;
};

std::map<std::string, std::string> Probe(const std::string& path) {
  const std::string command = "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                              "stream=nb_read_frames:format=duration -of default=noprint_wrappers=1 '" + path + "'";
  std::map<std::string, std::string> out;
  std::FILE* pipe = popen(command.c_str(), "r");
  char line[256];
  while (pipe && std::fgets(line, sizeof line, pipe)) {
    std::string s(line);
    s.erase(s.find_last_not_of("\r\n") + 1);
    if (const auto eq = s.find('='); eq != std::string::npos) out[s.substr(0, eq)] = s.substr(eq + 1);
  }
  if (pipe) pclose(pipe);
  return out;
}

TEST_F(Replay, WritesSnapshotsAVideoOfTheRunAndPlots) {
  if (FindProgram("ffmpeg").empty() || FindProgram("ffprobe").empty()) GTEST_SKIP() << "ffmpeg not installed";
  options_.snapshot_times = {1.0};
  options_.plots = false;  // plots_test.cc covers them
  const ReplayResult r = ReplayLog(log_, &world_, dir_.string(), options_);
  EXPECT_TRUE(r.skipped.empty());
  for (const char* name : {"snapshot_final.png", "snapshot_chase_final.png", "snapshot_t1.png"}) {
    const Image im = ReadPng((dir_ / name).string());
    EXPECT_EQ(im.width, 320) << name;
    EXPECT_EQ(im.height, 180) << name;
  }
  // 2 s at 10 fps: frames at t = 0, 0.1, ..., 2.0.
  EXPECT_EQ(r.video_frames, 21);
  const auto p = Probe((dir_ / "video.mp4").string());
  EXPECT_EQ(p.at("nb_read_frames"), "21");
  EXPECT_NEAR(std::stod(p.at("duration")), 2.1, 0.01);
  EXPECT_GT(r.render_seconds, 0.0);
  for (const auto& entry : fs::directory_iterator(dir_))
    EXPECT_EQ(entry.path().extension() == ".tmp", false) << entry.path();
}

TEST_F(Replay, SpeedShortensTheVideo) {
  if (FindProgram("ffmpeg").empty()) GTEST_SKIP() << "ffmpeg not installed";
  options_.plots = false;
  options_.snapshots = false;
  options_.speed = 2.0;
  options_.video_camera = ReplayOptions::VideoCamera::kChase;
  EXPECT_EQ(ReplayLog(log_, &world_, dir_.string(), options_).video_frames, 11);
}

TEST_F(Replay, WithoutFfmpegTheVideoIsSkippedUnlessRequired) {
  options_.plots = false;
  options_.ffmpeg = "/nonexistent/ffmpeg";
  const ReplayResult r = ReplayLog(log_, &world_, dir_.string(), options_);
  ASSERT_EQ(r.skipped.size(), 1u);
  EXPECT_NE(r.skipped[0].find("ffmpeg"), std::string::npos) << r.skipped[0];
  EXPECT_FALSE(fs::exists(dir_ / "video.mp4"));
  EXPECT_TRUE(fs::exists(dir_ / "snapshot_final.png"));
  options_.require_video = true;
  EXPECT_THROW(ReplayLog(log_, &world_, dir_.string(), options_), RenderError);
}

TEST_F(Replay, ASnapshotOutsideTheRunIsAnErrorBeforeAnythingIsWritten) {
  options_.snapshot_times = {5.0};
  try {
    ReplayLog(log_, &world_, dir_.string(), options_);
    FAIL();
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("outside the run"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "snapshot_final.png"));
  EXPECT_FALSE(fs::exists(dir_ / "plots"));
}

TEST_F(Replay, MissingOsMesaIsAClearErrorNotACrash) {
  options_.plots = false;
  options_.renderer.osmesa_library = "/nonexistent/libOSMesa.so";
  EXPECT_THROW(ReplayLog(log_, &world_, dir_.string(), options_), RenderError);
  EXPECT_FALSE(fs::exists(dir_ / "snapshot_final.png"));
}

}  // namespace
}  // namespace formation::render
