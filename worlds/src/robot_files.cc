#include "formation/worlds/robot_files.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <set>

#include "formation/robots/shipped.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

std::string Resolve(const WorldSpec& world, const std::string& path) {
  const fs::path p(path);
  if (p.is_absolute()) return path;
  return (fs::path(world.source).parent_path() / p).lexically_normal().string();
}

// "file:line" (just "file" without a line).
std::string At(const std::string& file, int line) {
  std::string s = file;
  if (line > 0) {
    s += ':';
    s += std::to_string(line);
  }
  return s;
}

std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// Whether `path` (links resolved) lies in one of `folders` (each real).
bool InsideAny(const std::string& path, const std::vector<std::string>& folders) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(path), ec).lexically_normal();
  for (const std::string& folder : folders) {
    const fs::path f(folder);
    auto fi = f.begin(), pi = p.begin();
    for (; fi != f.end() && pi != p.end() && *fi == *pi; ++fi, ++pi) {
    }
    if (fi == f.end() || (std::next(fi) == f.end() && fi->empty())) return true;
  }
  return false;
}

const char* Kind(const fs::file_status& st) {
  switch (st.type()) {
    case fs::file_type::directory: return "a folder";
    case fs::file_type::fifo: return "a FIFO";
    case fs::file_type::character: return "a character device";
    case fs::file_type::block: return "a block device";
    case fs::file_type::socket: return "a socket";
    default: return "not a regular file";
  }
}

}  // namespace

UrdfOptions WorldUrdfOptions(const WorldSpec& world) {
  UrdfOptions o;
  o.load_visual_meshes = false;  // physics needs collision geometry only
  for (const std::string& entry : world.package_path) {
    const auto eq = entry.find('=');
    if (eq == std::string::npos) o.package_path.roots.push_back(Resolve(world, entry));
    else o.package_path.packages.emplace_back(entry.substr(0, eq), Resolve(world, entry.substr(eq + 1)));
  }
  for (const std::string& folder : world.allowed_folders) o.allowed_folders.push_back(Resolve(world, folder));
  // The folders the user allowed are read from as allowed_folders are; the
  // world's own folder only bounds them (its keys name folders inside it).
  if (world.read_roots.size() > 1)
    o.allowed_folders.insert(o.allowed_folders.end(), world.read_roots.begin() + 1, world.read_roots.end());
  o.confine_to = world.read_roots;
  return o;
}

std::string WorldUrdfPath(const WorldSpec& world, std::size_t index) {
  const RobotSpec& r = world.robots.at(index);
  const std::string value = r.physical ? r.physical->urdf : "";
  const std::string where = At(world.source, r.line) + ": robots[" + std::to_string(index) + "].urdf: ";
  const std::string path = Resolve(world, value);
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (fs::exists(st)) {
    if (!fs::is_regular_file(st)) throw WorldError(where + path + " is " + Kind(st) + ", not a URDF file");
    UrdfOptions confined;
    confined.confine_to = world.read_roots;
    const std::vector<std::string> roots = ConfinementRoots(confined);
    if (!roots.empty() && !InsideAny(path, roots))
      throw WorldError(where + path + " is outside the world file's folder " + world.read_roots.front() +
                       " and the folders allowed: to read it, pass --allow-folder " +
                       fs::weakly_canonical(fs::absolute(path), ec).parent_path().string());
    return path;
  }
  const bool bare = value.find('/') == std::string::npos && fs::path(value).extension().empty();
  if (bare) {
    std::string hint;
    const std::string names = ShippedRobotNames();
    for (std::size_t start = 0; start < names.size();) {
      const std::size_t end = std::min(names.find(", ", start), names.size());
      const std::string shipped = names.substr(start, end - start);
      if (hint.empty() && EditDistance(value, shipped) <= 3) hint = " (did you mean '" + shipped + "'?)";
      start = end + 2;
    }
    throw WorldError(where + "no shipped robot '" + value + "'" + hint + " and no file " + path +
                     ": give one of the shipped robots (" + ShippedRobotNames() +
                     ") or a URDF path relative to the world file");
  }
  throw WorldError(where + "no file " + path + " (a relative path is taken from the world file's folder)");
}

DriveOverrides WorldDriveOverrides(const WorldSpec& world, std::size_t index, DriveOverrides base) {
  const RobotSpec& r = world.robots.at(index);
  if (!r.physical) return base;
  const DriveOverrides& w = r.physical->drive;
  if (!w.left_wheels.empty()) {
    base.left_wheels = w.left_wheels;
    base.right_wheels = w.right_wheels;
  }
  if (w.casters) base.casters = w.casters;
  if (w.wheel_radius) base.wheel_radius = w.wheel_radius;
  if (w.track) base.track = w.track;
  if (w.wheel_effort) base.wheel_effort = w.wheel_effort;
  if (w.wheel_speed_limit) base.wheel_speed_limit = w.wheel_speed_limit;
  if (w.icr_expansion) base.icr_expansion = w.icr_expansion;
  if (w.effective_track) base.effective_track = w.effective_track;
  base.key_prefix = w.key_prefix;
  base.key_location = w.key_location;
  if (base.key_location.empty()) {
    base.key_prefix = "robots[" + std::to_string(index) + "].drive.";
    base.key_location = At(world.source, r.line);
  }
  return base;
}

void ReportRobotWarnings(const RobotModel& model) {
  static std::mutex mutex;
  static std::set<std::string> reported;
  std::lock_guard<std::mutex> lock(mutex);
  for (const std::string& w : model.warnings())
    if (reported.insert(w).second) std::fprintf(stderr, "formation: warning: %s\n", w.c_str());
}

}  // namespace formation
