// Pictures and video of a finished run, made from its log and its world
// (so `formation render DIR` re-renders without re-simulating):
//   DIR/snapshot_final.png        top-down, the whole run's trails
//   DIR/snapshot_chase_final.png  perspective, behind the leader
//   DIR/snapshot_t<T>.png         top-down at each requested time T
//   DIR/video.mp4                 H.264 at `fps`, the simulated time in each frame
//   DIR/plots/*.png               errors, adaptive parameters, commands, paths
// Robot poses between log rows are interpolated. Ghost markers show where
// each follower's point C should be: for l-psi, P_leader + l (cos(th_leader +
// psi), sin(th_leader + psi)); for l-l, the intersection of the circles of
// radius l13, l23 about the two leaders nearer to the follower's C (none
// when the circles do not meet); while a link avoids an obstacle (F.mode is
// leader_obstacle), the same with the leader and the nearest obstacle.
// Bodies declared under `obstacles:` are drawn as obstacles (boxes or
// cylinders as a physics engine has them); the ground's friction patches are
// shaded blue where slipperier than the ground, brown where grippier. A mesh
// robot whose parts hardly take its body colour (a URDF that colours every
// link) is tinted towards it (RoleTint), so every robot keeps its role colour.
// A blank (NaN) pose is left out of trails. The scale bar's unit is the
// log's (its table schema's unit of R.x), metres without one.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "formation/render/camera.h"
#include "formation/render/offscreen_renderer.h"
#include "formation/render/plots.h"
#include "formation/render/run_log.h"
#include "formation/render/scene.h"
#include "formation/worlds/world_spec.h"

namespace formation::render {

struct ReplayOptions {
  RendererOptions renderer;  // 1280x720, 4x multisampling by default
  double fps = 30.0;
  double speed = 1.0;        // simulated seconds per second of video
  bool video = true;
  bool require_video = false;  // false: without ffmpeg the video is skipped (see ReplayResult::skipped)
  bool plots = true;
  bool require_plots = false;  // false: without python3-matplotlib the plots are skipped
  bool snapshots = true;       // snapshot_final.png and snapshot_chase_final.png
  std::vector<double> snapshot_times;  // snapshot_t<T>.png, T in the log's time range

  enum class VideoCamera { kFollow, kWhole, kChase };
  // kFollow: top-down, fitted to the robots and the desired positions each frame;
  // kWhole: top-down, fitted to the whole run; kChase: perspective behind the leader.
  VideoCamera video_camera = VideoCamera::kFollow;

  std::map<std::string, std::vector<MeshPart>> visuals;  // by robot name; the others are discs (tinted: RoleTint)
  double robot_radius = 0.0;   // disc radius; 0: 0.1 x the smallest desired distance
  double trail_seconds = 0.0;  // 0: the whole path so far
  std::string title;           // empty: the world file's name
  std::string ffmpeg = "ffmpeg";  // program name or path
  int video_crf = 20;             // x264 quality
  std::string video_preset = "superfast";  // x264 preset (BENCHMARKS.md: quality per processor second)
  PlotOptions plot;
  bool progress = false;  // a progress line on stderr while the video renders
};

struct ReplayResult {
  std::vector<std::string> written;  // every file made, in order
  std::vector<std::string> skipped;  // "video.mp4: ffmpeg not found ..." when not required
  int video_frames = 0;
  double render_seconds = 0.0;  // drawing and reading back frames (wall)
  // Waiting for the encoder (wall): handing a frame over while the frame
  // queue was full, and the end of the stream. Drawing and encoding overlap,
  // so this is the encoder's cost beyond what drawing hid.
  double encode_seconds = 0.0;
  double encoder_cpu_seconds = 0.0;  // ffmpeg's processor time, every thread (user + system)
  double plot_seconds = 0.0;
  double wall_seconds = 0.0;
};

// The scene at any time of a logged run. It reads the log's columns in
// place: the RunLog must outlive it.
class LogScene {
 public:
  // `world` may be null: the robots then come from the log's R.x columns and
  // there are no ghosts, sensors or roles. Throws RenderError when the log
  // lacks a column the world needs, or has no rows.
  LogScene(const RunLog& log, const WorldSpec* world, const ReplayOptions& options);

  RenderScene At(double t) const;
  double t_begin() const { return t_.front(); }
  double t_end() const { return t_.back(); }
  int num_robots() const { return static_cast<int>(robots_.size()); }
  const std::string& robot_name(int i) const { return robots_[i].name; }
  bool is_obstacle(int i) const { return robots_[i].obstacle; }  // drawn as an obstacle
  int leader() const { return leader_; }  // the robot the chase camera follows
  Pose2 PoseAt(int robot, double t) const;
  // The look direction for a chase camera at t: the leader's heading averaged over the last `window` s.
  double SmoothedHeading(int robot, double t, double window = 2.0) const;
  double robot_radius() const { return radius_; }
  // The span the follow camera keeps at least (the formation's size, with room around it).
  double follow_span() const { return follow_span_; }

 private:
  struct Robot {
    std::string name;
    Colour colour;
    BodyShape shape;
    double d = 0.0;
    const std::vector<double>* x = nullptr;
    const std::vector<double>* y = nullptr;
    const std::vector<double>* theta = nullptr;
    std::vector<int> trail_rows;  // rows where the robot had moved on enough to add a trail point
    bool has_sensor = false;
    double sensor_range = 0.0, sensor_fov = 0.0;
    bool obstacle = false;  // drawn as an obstacle, not a robot
    double obstacle_radius = 0.0;
    bool obstacle_box = false;  // a physics engine's box (else an upright cylinder)
    double box_x = 0.0, box_y = 0.0, obstacle_height = 0.0;
    std::string role;  // for the legend
  };
  struct Link {
    int follower = -1;
    int leaders[2] = {-1, -1};
    bool lpsi = true;
    double q0 = 0.0, q1 = 0.0;  // (l, psi) or (l13, l23)
    // Leader-obstacle switching: while F.mode says leader_obstacle, the
    // follower keeps (l13, l23) = avoid_q to its leader and the nearest obstacle.
    std::vector<int> obstacles;
    double avoid_q0 = 0.0, avoid_q1 = 0.0;
    const std::vector<std::string>* mode = nullptr;
    std::string avoid_role;
  };
  double Lerp(const std::vector<double>& v, int row, double f) const;
  void Locate(double t, int& row, double& f) const;

  std::vector<double> t_;
  std::vector<Robot> robots_;
  std::vector<Link> links_;
  std::vector<LegendEntry> legend_;  // robots first, in order, then the symbols
  std::vector<GroundPatch> patches_;  // the ground's friction patches, shaded by their friction
  std::vector<LegendEntry> patch_legend_;
  std::string title_;
  std::string length_unit_ = "m";  // the log's unit of positions (its table schema's), for the scale bar
  double radius_ = 0.1;
  double follow_span_ = 1.0;
  double trail_seconds_ = 0.0;
  int leader_ = 0;
};

// Frames a video of [t_begin, t_end] has at `fps` and `speed`: one at t_begin,
// then one every speed / fps simulated seconds up to t_end (kMaxVideoFrames + 1
// for any more than kMaxVideoFrames).
int VideoFrameCount(double t_begin, double t_end, double fps, double speed);
// The most frames a video may have: 1,000,000 (9 h at 30 fps). A longer one is
// an error before anything is drawn (a higher --speed makes it shorter).
inline constexpr int kMaxVideoFrames = 1'000'000;

// Renders what the options ask for into out_dir. Throws RenderError (nothing
// half-written is left behind) when OSMesa is missing, a video would have more
// than kMaxVideoFrames, or a required output fails.
ReplayResult ReplayLog(const RunLog& log, const WorldSpec* world, const std::string& out_dir,
                       const ReplayOptions& options);

}  // namespace formation::render
