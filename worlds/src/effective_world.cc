#include "formation/worlds/effective_world.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <sstream>

#include "formation/core/format.h"
#include "formation/robots/shipped.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

// A plain copy: aliases expanded, tags and styles dropped.
YAML::Node Copy(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Scalar: return YAML::Node(n.Scalar());
    case YAML::NodeType::Sequence: {
      YAML::Node out(YAML::NodeType::Sequence);
      for (const YAML::Node& child : n) out.push_back(Copy(child));
      return out;
    }
    case YAML::NodeType::Map: {
      YAML::Node out(YAML::NodeType::Map);
      for (auto it = n.begin(); it != n.end(); ++it) {
        const std::string key = it->first.Scalar();
        if (!out[key]) out[key] = Copy(it->second);  // the first of duplicate keys, as the parser reads it
      }
      return out;
    }
    default: return YAML::Node();
  }
}

// Block style, except short lists of scalars (poses, gains), which read best inline.
void SetStyle(YAML::Node node) {
  if (!node.IsMap() && !node.IsSequence()) return;
  bool leaves = node.IsSequence();
  for (auto it = node.begin(); it != node.end(); ++it) {
    YAML::Node child = node.IsMap() ? it->second : *it;
    if (!child.IsScalar()) leaves = false;
    SetStyle(child);
  }
  node.SetStyle(leaves && node.size() <= 4 ? YAML::EmitterStyle::Flow : YAML::EmitterStyle::Block);
}

bool Shipped(const std::string& urdf) { return FindShippedRobot(urdf).has_value(); }

}  // namespace

std::string ResolveWorldPath(const WorldSpec& world, const std::string& path) {
  const fs::path p(path);
  if (p.is_absolute()) return path;
  return fs::absolute(fs::path(world.source).parent_path() / p).lexically_normal().string();
}

std::string RerunFlags(const WorldSpec& world) {
  std::string flags;
  bool own_files = !world.package_path.empty() || !world.allowed_folders.empty();
  for (const RobotSpec& r : world.robots)
    if (r.physical && !r.physical->urdf.empty() && !Shipped(r.physical->urdf)) own_files = true;
  if (own_files)
    for (const std::string& root : world.read_roots) flags += " --allow-folder " + root;
  if (!world.plugins.empty()) flags += " --allow-plugins";
  return flags;
}

std::string EffectiveWorldText(const WorldSpec& world, const std::string& comment) {
  if (world.document.empty()) return "";
  YAML::Node root;
  try {
    root = Copy(YAML::Load(world.document));
  } catch (const YAML::Exception& e) {
    throw WorldError(world.source + ": not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw WorldError(world.source + ": expected a map of keys");
  root["seed"] = std::to_string(world.seed);
  root["duration"] = FormatNumber(world.duration);
  if (root["robots"] && root["robots"].IsSequence())
    for (YAML::Node robot : root["robots"])
      if (robot.IsMap() && robot["urdf"] && robot["urdf"].IsScalar() && !Shipped(robot["urdf"].Scalar()))
        robot["urdf"] = ResolveWorldPath(world, robot["urdf"].Scalar());
  if (root["package_path"] && root["package_path"].IsSequence()) {
    for (std::size_t i = 0; i < root["package_path"].size(); ++i) {
      YAML::Node entry = root["package_path"][i];
      if (!entry.IsScalar()) continue;
      const std::string text = entry.Scalar();
      const auto eq = text.find('=');
      root["package_path"][i] = eq == std::string::npos
                                    ? ResolveWorldPath(world, text)
                                    : text.substr(0, eq + 1) + ResolveWorldPath(world, text.substr(eq + 1));
    }
  } else if (root["package_path"] && root["package_path"].IsScalar()) {
    const std::string text = root["package_path"].Scalar();
    const auto eq = text.find('=');
    root["package_path"] = eq == std::string::npos ? ResolveWorldPath(world, text)
                                                   : text.substr(0, eq + 1) + ResolveWorldPath(world, text.substr(eq + 1));
  }
  // Plugins as the run found them (FORMATION_PLUGIN_PATH or the world's folder).
  if (root["plugins"] && root["plugins"].IsSequence() && root["plugins"].size() == world.plugins.size())
    for (std::size_t i = 0; i < world.plugins.size(); ++i)
      root["plugins"][i] = fs::absolute(world.plugins[i]).lexically_normal().string();
  if (root["allowed_folders"] && root["allowed_folders"].IsSequence())
    for (std::size_t i = 0; i < root["allowed_folders"].size(); ++i)
      if (root["allowed_folders"][i].IsScalar())
        root["allowed_folders"][i] = ResolveWorldPath(world, root["allowed_folders"][i].Scalar());
  SetStyle(root);
  YAML::Emitter out;
  out << root;
  std::string head;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) head += "# " + line + "\n";
  return head + out.c_str() + "\n";
}

}  // namespace formation
