#include "formation/render/log_replay.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numbers>
#include <system_error>

#include "formation/render/render_error.h"
#include "formation/render/video_writer.h"

namespace formation::render {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kPi = std::numbers::pi;

double WrapAngle(double a) { return std::remainder(a, 2.0 * kPi); }

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

const char* TrajectoryName(const TrajectorySpec& spec) {
  switch (spec.index()) {
    case 0: return "constant";
    case 1: return "circle";
    case 2: return "sinusoid";
    case 3: return "piecewise";
    case 4: return "waypoints";
  }
  return "trajectory";
}

std::string FormatTime(double t) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", t);
  return b;
}

// The point of the circles |X - a| = ra, |X - b| = rb nearer to `near`;
// false when they do not meet.
bool IntersectCircles(const Point2& a, double ra, const Point2& b, double rb, const Point2& near, Point2& out) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double d = std::hypot(dx, dy);
  if (!(d > 0.0) || d > ra + rb || d < std::abs(ra - rb)) return false;
  const double along = (ra * ra - rb * rb + d * d) / (2.0 * d);
  const double h = std::sqrt(std::max(0.0, ra * ra - along * along));
  const double mx = a.x + along * dx / d, my = a.y + along * dy / d;
  const Point2 p1{mx - h * dy / d, my + h * dx / d}, p2{mx + h * dy / d, my - h * dx / d};
  const double d1 = std::hypot(p1.x - near.x, p1.y - near.y), d2 = std::hypot(p2.x - near.x, p2.y - near.y);
  out = d1 <= d2 ? p1 : p2;
  return true;
}

}  // namespace

int VideoFrameCount(double t_begin, double t_end, double fps, double speed) {
  if (!(fps > 0.0) || !(speed > 0.0) || !(t_end >= t_begin)) return 0;
  const double intervals = std::floor((t_end - t_begin) * fps / speed + 1e-9);
  return intervals < kMaxVideoFrames ? static_cast<int>(intervals) + 1 : kMaxVideoFrames + 1;
}

LogScene::LogScene(const RunLog& log, const WorldSpec* world, const ReplayOptions& options)
    : trail_seconds_(options.trail_seconds) {
  if (log.rows == 0) throw RenderError(log.source + ": the log has no rows");
  t_ = log.t();
  auto columns = [&log](Robot& r) {
    try {
      r.x = &log.Numbers(r.name + ".x");
      r.y = &log.Numbers(r.name + ".y");
      r.theta = &log.Numbers(r.name + ".theta");
    } catch (const RenderError& e) {
      throw RenderError(std::string(e.what()) + ": the log does not come from this world");
    }
  };
  if (world) {
    for (const RobotSpec& spec : world->robots) {
      Robot r;
      r.name = spec.body.name;
      r.d = spec.d;
      r.obstacle = spec.obstacle;
      r.obstacle_radius = spec.radius;
      if (spec.obstacle && world->engine != "kinematic") {  // a solid of the physics engine
        r.obstacle_box = !spec.shape.cylinder;
        r.box_x = spec.shape.size[0], r.box_y = spec.shape.size[1];
        r.obstacle_height = spec.shape.cylinder ? spec.shape.height : spec.shape.size[2];
      }
      if (spec.sensor) {
        r.has_sensor = true;
        r.sensor_range = spec.sensor->range_max;
        r.sensor_fov = spec.sensor->fov;
      }
      columns(r);
      robots_.push_back(std::move(r));
    }
    auto index = [this](const std::string& name) {
      for (std::size_t i = 0; i < robots_.size(); ++i)
        if (robots_[i].name == name) return static_cast<int>(i);
      return -1;
    };
    for (const LinkSpec& spec : world->links) {
      if (spec.kind == FormationKind::kGraph) {
        // A graph link keeps distances only: no desired position to draw.
        const int f = index(spec.follower);
        if (f < 0) throw RenderError(world->source + ": link of " + spec.follower + " names a robot the world lacks");
        std::string names;
        for (const std::string& n : spec.leaders) names += (names.empty() ? "" : ", ") + n;
        robots_[f].role = "distances to " + names + " (" + spec.controller.type() + ")";
        continue;
      }
      Link l;
      l.follower = index(spec.follower);
      for (std::size_t k = 0; k < spec.leaders.size() && k < 2; ++k) l.leaders[k] = index(spec.leaders[k]);
      l.lpsi = spec.kind == FormationKind::kLPsi;
      l.q0 = spec.desired(0);
      l.q1 = spec.desired(1);
      if (l.follower < 0 || l.leaders[0] < 0 || (!l.lpsi && l.leaders[1] < 0))
        throw RenderError(world->source + ": link of " + spec.follower + " names a robot the world lacks");
      auto law = [](const ControllerSpec& c) {
        const std::string v = c.variant();
        return " (" + c.type() + (v.empty() ? "" : ", " + v) + ")";
      };
      const std::string& lead = robots_[l.leaders[0]].name;
      robots_[l.follower].role = (l.lpsi ? "l-psi to " + lead : "l-l to " + lead + ", " + robots_[l.leaders[1]].name) +
                                 law(spec.controller);
      if (spec.avoid) {
        for (const std::string& o : spec.avoid->obstacles)
          if (const int k = index(o); k >= 0) l.obstacles.push_back(k);
        l.avoid_q0 = spec.avoid->desired(0);
        l.avoid_q1 = spec.avoid->desired(1);
        const int mode = log.Find(spec.follower + ".mode");
        if (mode >= 0 && log.columns[mode].is_text) l.mode = &log.columns[mode].text;
        l.avoid_role = "avoiding: l-l to " + lead + " and the obstacle" + law(spec.avoid->controller);
      }
      links_.push_back(l);
    }
    // Friction patches, shaded by how their friction compares with the ground's.
    const double ground_mu = world->ground.surface.friction;
    for (const FrictionPatch& p : world->ground.patches) {
      const Colour ground = Ground{}.colour;
      const double ratio = ground_mu > 0.0 ? p.surface.friction / ground_mu : 1.0;
      const Colour ice{0.50f, 0.70f, 0.92f, 1.0f}, grip{0.78f, 0.62f, 0.42f, 1.0f};
      const float k = static_cast<float>(ratio < 1.0 ? std::clamp(1.0 - ratio, 0.25, 0.9)
                                                     : std::clamp(ratio - 1.0, 0.25, 0.9));
      const Colour& tint = ratio < 1.0 ? ice : grip;
      const Colour c{ground.r + (tint.r - ground.r) * k, ground.g + (tint.g - ground.g) * k,
                     ground.b + (tint.b - ground.b) * k, 1.0f};
      patches_.push_back({p.x_min, p.y_min, p.x_max, p.y_max, c});
      char label[96];
      std::snprintf(label, sizeof label, "%s: friction %.3g (ground %.3g)", p.name.empty() ? "patch" : p.name.c_str(),
                    p.surface.friction, ground_mu);
      patch_legend_.push_back({LegendEntry::Symbol::kPatch, c, label});
    }
    for (std::size_t i = 0; i < robots_.size(); ++i) {
      Robot& r = robots_[i];
      if (!r.role.empty()) continue;
      const RobotSpec& spec = world->robots[i];
      bool leads = false;
      for (const Link& l : links_) leads = leads || l.leaders[0] == static_cast<int>(i) || l.leaders[1] == static_cast<int>(i);
      r.role = r.obstacle ? (spec.trajectory ? "moving obstacle" : "obstacle") : leads ? "leader" : spec.trajectory ? "moving" : "standing";
      if (spec.trajectory) r.role += std::string(" (") + TrajectoryName(*spec.trajectory) + ")";
    }
  } else {
    for (const RunLog::Column& c : log.columns) {
      const std::string& n = c.name;
      if (n.size() > 2 && n.compare(n.size() - 2, 2, ".x") == 0) {
        Robot r;
        r.name = n.substr(0, n.size() - 2);
        if (log.Find(r.name + ".y") < 0 || log.Find(r.name + ".theta") < 0) continue;
        columns(r);
        robots_.push_back(std::move(r));
      }
    }
    if (robots_.empty()) throw RenderError(log.source + ": no robot columns (R.x, R.y, R.theta)");
  }

  // Scale: robots a tenth of the smallest desired distance, unless told.
  double min_q = std::numeric_limits<double>::infinity(), max_q = 0.0;
  for (const Link& l : links_) {
    const double a = l.lpsi ? l.q0 : std::min(l.q0, l.q1), b = l.lpsi ? l.q0 : std::max(l.q0, l.q1);
    if (a > 0.0) min_q = std::min(min_q, a);
    max_q = std::max(max_q, b);
  }
  if (options.robot_radius > 0.0) {
    radius_ = options.robot_radius;
  } else if (std::isfinite(min_q)) {
    radius_ = 0.1 * min_q;
  } else {
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const Robot& r : robots_)
      for (std::size_t i = 0; i < t_.size(); ++i)
        x0 = std::min(x0, (*r.x)[i]), x1 = std::max(x1, (*r.x)[i]), y0 = std::min(y0, (*r.y)[i]),
        y1 = std::max(y1, (*r.y)[i]);
    radius_ = std::max(0.02 * std::hypot(x1 - x0, y1 - y0), 0.05);
  }
  follow_span_ = std::max(10.0 * radius_, 2.0 * max_q + 4.0 * radius_);

  // Who leads (the chase camera's target): a robot that leads but does not follow.
  leader_ = 0;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    bool follows = false, leads = false;
    for (const Link& l : links_) {
      follows = follows || l.follower == static_cast<int>(i);
      leads = leads || l.leaders[0] == static_cast<int>(i) || l.leaders[1] == static_cast<int>(i);
    }
    if (leads && !follows) {
      leader_ = static_cast<int>(i);
      break;
    }
  }
  if (robots_[leader_].obstacle)  // no formation: the first robot that is not an obstacle
    for (std::size_t i = 0; i < robots_.size(); ++i)
      if (!robots_[i].obstacle) {
        leader_ = static_cast<int>(i);
        break;
      }

  // Looks, trails and the legend.
  const double step = 0.05 * radius_;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    Robot& r = robots_[i];
    r.colour = r.obstacle ? Colour{0.42f, 0.40f, 0.38f, 1.0f} : PaletteColour(static_cast<int>(i));
    if (auto it = options.visuals.find(r.name); it != options.visuals.end() && !r.obstacle) {
      r.shape = MeshShape{TintParts(it->second, r.colour, RoleTint(it->second))};  // the role colour, whatever the URDF says
    } else {
      r.shape = SimpleShape{radius_, 0.5 * radius_};
    }
    if (r.obstacle && !(r.obstacle_radius > 0.0)) r.obstacle_radius = radius_;
    double lx = 0.0, ly = 0.0;
    for (std::size_t k = 0; k < t_.size(); ++k) {
      const double x = (*r.x)[k], y = (*r.y)[k];
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      if (r.trail_rows.empty() || std::hypot(x - lx, y - ly) >= step) {
        r.trail_rows.push_back(static_cast<int>(k));
        lx = x, ly = y;
      }
    }
    legend_.push_back({LegendEntry::Symbol::kBody, r.colour, r.role.empty() ? r.name : r.name + ": " + r.role});
  }
  if (!links_.empty())
    legend_.push_back({LegendEntry::Symbol::kGhost, {0.25f, 0.25f, 0.25f, 1.0f}, "desired position of point C"});
  legend_.push_back({LegendEntry::Symbol::kTrail, {0.25f, 0.25f, 0.25f, 1.0f}, "path so far"});
  legend_.insert(legend_.end(), patch_legend_.begin(), patch_legend_.end());
  for (const Robot& r : robots_)
    if (r.has_sensor && (std::isfinite(r.sensor_range) || r.sensor_fov < 2.0 * kPi - 1e-9)) {
      legend_.push_back({LegendEntry::Symbol::kSensor, {0.25f, 0.25f, 0.25f, 1.0f}, "sensor range and field of view"});
      break;
    }
  length_unit_ = log.Unit(robots_.front().name + ".x", "m");
  title_ = options.title;
  if (title_.empty() && world) title_ = std::filesystem::path(world->source).filename().string();
}

void LogScene::Locate(double t, int& row, double& f) const {
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  if (it == t_.begin()) {
    row = 0, f = 0.0;
    return;
  }
  row = static_cast<int>(it - t_.begin()) - 1;
  if (row + 1 >= static_cast<int>(t_.size())) {
    f = 0.0;
    return;
  }
  const double span = t_[row + 1] - t_[row];
  f = span > 0.0 ? std::clamp((t - t_[row]) / span, 0.0, 1.0) : 0.0;
}

double LogScene::Lerp(const std::vector<double>& v, int row, double f) const {
  if (f <= 0.0 || row + 1 >= static_cast<int>(v.size())) return v[row];
  return v[row] + f * (v[row + 1] - v[row]);
}

Pose2 LogScene::PoseAt(int robot, double t) const {
  int row = 0;
  double f = 0.0;
  Locate(t, row, f);
  const Robot& r = robots_[robot];
  Pose2 p{Lerp(*r.x, row, f), Lerp(*r.y, row, f), (*r.theta)[row]};
  if (f > 0.0 && row + 1 < static_cast<int>(t_.size()))
    p.theta = (*r.theta)[row] + f * WrapAngle((*r.theta)[row + 1] - (*r.theta)[row]);
  return p;
}

double LogScene::SmoothedHeading(int robot, double t, double window) const {
  constexpr int n = 24;
  double sx = 0.0, sy = 0.0;
  for (int k = 0; k < n; ++k) {
    const double tk = std::max(t_begin(), t - window * k / (n - 1));
    const double th = PoseAt(robot, tk).theta;
    sx += std::cos(th), sy += std::sin(th);
  }
  return std::hypot(sx, sy) > 1e-9 ? std::atan2(sy, sx) : PoseAt(robot, t).theta;
}

RenderScene LogScene::At(double t) const {
  RenderScene scene;
  int row = 0;
  double f = 0.0;
  Locate(t, row, f);
  // The row whose text columns (modes) apply at t: the nearer one.
  const int text_row = (f > 0.5 && row + 1 < static_cast<int>(t_.size())) ? row + 1 : row;
  std::vector<Pose2> poses(robots_.size());
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    const Robot& r = robots_[i];
    poses[i] = PoseAt(static_cast<int>(i), t);
    if (r.obstacle) {
      Obstacle o;
      o.pose = poses[i];
      o.kind = r.obstacle_box ? Obstacle::Kind::kBox : Obstacle::Kind::kCylinder;
      o.radius = r.obstacle_radius;
      o.size_x = r.box_x, o.size_y = r.box_y;
      o.height = r.obstacle_height > 0.0 ? r.obstacle_height : r.obstacle_radius;
      o.colour = r.colour;
      scene.obstacles.push_back(o);
    } else {
      scene.bodies.push_back({r.name, poses[i], r.colour, r.shape, r.d});
    }
    Trail trail{r.name, r.obstacle ? Colour{0.55f, 0.53f, 0.50f, 1.0f} : r.colour, {}, r.obstacle ? 1.6f : 2.5f};
    const auto end = std::upper_bound(r.trail_rows.begin(), r.trail_rows.end(), row);
    auto begin = r.trail_rows.begin();
    if (trail_seconds_ > 0.0)
      begin = std::lower_bound(r.trail_rows.begin(), end, t - trail_seconds_,
                               [this](int k, double tt) { return t_[k] < tt; });
    trail.points.reserve(static_cast<std::size_t>(end - begin) + 1);
    for (auto it = begin; it != end; ++it) trail.points.push_back({(*r.x)[*it], (*r.y)[*it]});
    if (std::isfinite(poses[i].x) && std::isfinite(poses[i].y)) trail.points.push_back({poses[i].x, poses[i].y});
    scene.trails.push_back(std::move(trail));
  }
  scene.legend = legend_;
  scene.patches = patches_;
  double max_q = 0.0;
  for (const Link& l : links_) max_q = std::max({max_q, l.q0, l.lpsi ? 0.0 : l.q1});
  for (const Link& l : links_) {
    const Pose2& f_pose = poses[l.follower];
    const Robot& fr = robots_[l.follower];
    const Point2 c{f_pose.x + fr.d * std::cos(f_pose.theta), f_pose.y + fr.d * std::sin(f_pose.theta)};
    const Pose2& p1 = poses[l.leaders[0]];
    const bool avoiding = l.mode && text_row < static_cast<int>(l.mode->size()) &&
                          (*l.mode)[text_row] == "leader_obstacle" && !l.obstacles.empty();
    Point2 desired;
    bool ok = true;
    if (avoiding) {
      int nearest = l.obstacles.front();
      for (int o : l.obstacles)
        if (std::hypot(poses[o].x - c.x, poses[o].y - c.y) < std::hypot(poses[nearest].x - c.x, poses[nearest].y - c.y))
          nearest = o;
      ok = IntersectCircles({p1.x, p1.y}, l.avoid_q0, {poses[nearest].x, poses[nearest].y}, l.avoid_q1, c, desired);
      scene.legend[l.follower].label = fr.name + ": " + l.avoid_role;
    } else if (l.lpsi) {
      desired = {p1.x + l.q0 * std::cos(p1.theta + l.q1), p1.y + l.q0 * std::sin(p1.theta + l.q1)};
    } else {
      const Pose2& p2 = poses[l.leaders[1]];
      ok = IntersectCircles({p1.x, p1.y}, l.q0, {p2.x, p2.y}, l.q1, c, desired);
    }
    if (ok) scene.ghosts.push_back({fr.name, fr.colour, desired, 0.45 * radius_});
  }
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    const Robot& r = robots_[i];
    if (!r.has_sensor) continue;
    const bool full = r.sensor_fov >= 2.0 * kPi - 1e-9;
    double range = r.sensor_range;
    if (!std::isfinite(range)) {
      if (full) continue;  // an ideal sensor: nothing to show
      range = std::max(1.5 * max_q, 6.0 * radius_);
    }
    const Pose2& p = poses[i];
    scene.sensors.push_back(
        {r.name, r.colour, {p.x + r.d * std::cos(p.theta), p.y + r.d * std::sin(p.theta), p.theta}, range, r.sensor_fov});
  }
  scene.time = t;
  scene.title = title_;
  scene.length_unit = length_unit_;
  return scene;
}

ReplayResult ReplayLog(const RunLog& log, const WorldSpec* world, const std::string& out_dir,
                       const ReplayOptions& options) {
  namespace fs = std::filesystem;
  const auto start = Clock::now();
  ReplayResult result;
  const LogScene scenes(log, world, options);
  for (double t : options.snapshot_times)
    if (!(t >= scenes.t_begin() - 1e-9 && t <= scenes.t_end() + 1e-9))
      throw RenderError("snapshot at t = " + FormatTime(t) + " s: outside the run (" + FormatTime(scenes.t_begin()) +
                        " .. " + FormatTime(scenes.t_end()) + " s)");
  if (options.video && (!(options.fps > 0.0) || !std::isfinite(options.fps)))
    throw RenderError("video frame rate must be > 0, not " + FormatTime(options.fps));
  if (options.video && (!(options.speed > 0.0) || !std::isfinite(options.speed)))
    throw RenderError("video speed must be > 0, not " + FormatTime(options.speed));
  if (options.video && VideoFrameCount(scenes.t_begin(), scenes.t_end(), options.fps, options.speed) > kMaxVideoFrames)
    throw RenderError("video.mp4: " + FormatTime(scenes.t_end() - scenes.t_begin()) + " s of run at speed " +
                      FormatTime(options.speed) + " and " + FormatTime(options.fps) + " fps would take more than " +
                      std::to_string(kMaxVideoFrames) + " frames; raise --speed, lower --fps or pass --no-video");
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw RenderError(out_dir + ": cannot create the output folder: " + ec.message());
  const fs::path dir(out_dir);

  // Plots need no OpenGL: make them first.
  if (options.plots) {
    const auto t0 = Clock::now();
    try {
      PlotOptions plot = options.plot;
      if (plot.title.empty()) plot.title = scenes.At(scenes.t_begin()).title;
      if (plot.log.empty() && fs::is_regular_file(log.source, ec)) plot.log = log.source;
      if (world && plot.patches.empty()) {
        for (const FrictionPatch& p : world->ground.patches)
          plot.patches.push_back({p.name, p.x_min, p.y_min, p.x_max, p.y_max, p.surface.friction});
        plot.ground_friction = world->ground.surface.friction;
      }
      for (std::string& f : PlotRun(out_dir, plot)) result.written.push_back(std::move(f));
    } catch (const RenderError& e) {
      if (options.require_plots) throw;
      result.skipped.push_back(std::string("plots skipped: ") + e.what());
    }
    result.plot_seconds = Seconds(t0);
  }

  OffscreenRenderer renderer(options.renderer);
  Image frame;
  auto render = [&](const RenderScene& scene, const Camera& camera) {
    const auto t0 = Clock::now();
    renderer.Render(scene, camera, frame);
    result.render_seconds += Seconds(t0);
  };
  auto chase = [&](double t) {
    ChaseCamera c;
    if (!scenes.is_obstacle(scenes.leader())) c.target = scenes.robot_name(scenes.leader());  // else the first body
    c.heading = scenes.SmoothedHeading(scenes.leader(), t);
    return c;
  };

  if (options.snapshots) {
    const RenderScene last = scenes.At(scenes.t_end());
    render(last, TopDownCamera{});
    WritePng((dir / "snapshot_final.png").string(), frame);
    result.written.push_back((dir / "snapshot_final.png").string());
    render(last, chase(scenes.t_end()));
    WritePng((dir / "snapshot_chase_final.png").string(), frame);
    result.written.push_back((dir / "snapshot_chase_final.png").string());
  }
  for (double t : options.snapshot_times) {
    const std::string path = (dir / ("snapshot_t" + FormatTime(t) + ".png")).string();
    render(scenes.At(std::clamp(t, scenes.t_begin(), scenes.t_end())), TopDownCamera{});
    WritePng(path, frame);
    result.written.push_back(path);
  }

  if (options.video) {
    const std::string path = (dir / "video.mp4").string();
    std::unique_ptr<VideoWriter> video;
    try {
      VideoOptions vo;
      vo.width = options.renderer.width;
      vo.height = options.renderer.height;
      vo.fps = options.fps;
      vo.ffmpeg = options.ffmpeg;
      vo.crf = options.video_crf;
      vo.preset = options.video_preset;
      video = std::make_unique<VideoWriter>(path, vo);
    } catch (const RenderError& e) {
      if (options.require_video) throw;
      result.skipped.push_back(std::string("video.mp4 skipped: ") + e.what());
    }
    if (video) {
      const int frames = VideoFrameCount(scenes.t_begin(), scenes.t_end(), options.fps, options.speed);
      TopDownCamera follow;
      follow.include_trails = false;
      follow.min_span = scenes.follow_span();
      Camera camera = follow;
      if (options.video_camera == ReplayOptions::VideoCamera::kWhole) {
        TopDownCamera whole;
        whole.region = ComputeView(scenes.At(scenes.t_end()), TopDownCamera{}, options.renderer.width,
                                   options.renderer.height).region;
        camera = whole;
      }
      auto next_progress = Clock::now() + std::chrono::seconds(2);
      for (int k = 0; k < frames; ++k) {
        const double t = std::min(scenes.t_begin() + k * options.speed / options.fps, scenes.t_end());
        if (options.video_camera == ReplayOptions::VideoCamera::kChase) camera = chase(t);
        render(scenes.At(t), camera);
        video->Write(frame);
        if (options.progress && Clock::now() > next_progress) {
          next_progress = Clock::now() + std::chrono::milliseconds(500);
          std::fprintf(stderr, "\rrendering: frame %d / %d (%3.0f %%)   ", k + 1, frames, 100.0 * (k + 1) / frames);
        }
      }
      if (options.progress && frames > 0) std::fprintf(stderr, "\rrendering: %d frames%20s\n", frames, "");
      video->Finish();
      result.encode_seconds = video->wait_seconds();
      result.encoder_cpu_seconds = video->encoder_cpu_seconds();
      result.video_frames = video->frames();
      result.written.push_back(path);
    }
  }
  result.wall_seconds = Seconds(start);
  return result;
}

}  // namespace formation::render
