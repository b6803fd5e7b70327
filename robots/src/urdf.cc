#include "formation/robots/urdf.h"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include "formation/robots/shipped.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

// urdfdom reports through console_bridge, a process-wide logger: capture its
// messages (instead of printing them) while one parse runs.
class CaptureLog final : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && first_error_.empty()) first_error_ = text;
  }
  const std::string& message() const { return first_error_; }

 private:
  std::string first_error_;
};

std::mutex& ParseMutex() {
  static std::mutex m;
  return m;
}

std::string OneLine(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

Pose3 ToPose(const urdf::Pose& p) {
  Pose3 out;
  out.position = {p.position.x, p.position.y, p.position.z};
  out.rotation = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  const double n = out.rotation.norm();
  out.rotation = n > 0.0 ? Eigen::Quaterniond(out.rotation.coeffs() / n) : Eigen::Quaterniond::Identity();
  return out;
}

bool StartsWith(const std::string& s, std::string_view prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

// "source:line" (just "source" when the line is unknown).
std::string At(const std::string& source, int line) {
  std::string s = source;
  if (line > 0) {
    s += ':';
    s += std::to_string(line);
  }
  return s;
}

std::string Join(const fs::path& a, const std::string& rel) { return (a / rel).lexically_normal().string(); }

// Line numbers of <link name=...> and <joint name=...> elements, and
// their document order.
struct XmlIndex {
  std::vector<std::pair<std::string, int>> links;   // name, line
  std::vector<std::pair<std::string, int>> joints;  // name, line
};

XmlIndex IndexXml(const std::string& xml, const std::string& source) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error())
    throw RobotError(At(source, doc.ErrorRow()) + ": XML error: " + OneLine(doc.ErrorDesc()));
  const TiXmlElement* robot = doc.RootElement();
  if (!robot) throw RobotError(source + ": empty document, expected a <robot> element");
  if (std::string(robot->Value()) != "robot")
    throw RobotError(At(source, robot->Row()) + ": root element is <" + robot->Value() +
                     ">, expected <robot> (not a URDF)");
  XmlIndex index;
  for (const TiXmlElement* e = robot->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string tag = e->Value();
    const char* name = e->Attribute("name");
    if (!name) continue;
    if (tag == "link") index.links.emplace_back(name, e->Row());
    if (tag == "joint") index.joints.emplace_back(name, e->Row());
  }
  return index;
}

class Builder {
 public:
  Builder(const std::string& source, const std::string& base_dir, const UrdfOptions& options)
      : source_(source), base_dir_(base_dir), options_(options) {}

  std::shared_ptr<const RobotModel> Build(const urdf::ModelInterface& m, const XmlIndex& index) {
    std::vector<Link> links;
    std::map<std::string, int> link_index;
    for (const auto& [name, line] : index.links) {
      urdf::LinkConstSharedPtr ul = m.getLink(name);
      if (!ul || link_index.count(name)) continue;
      link_index[name] = static_cast<int>(links.size());
      links.push_back(ConvertLink(m, *ul, line));
    }
    std::vector<Joint> joints;
    for (const auto& [name, line] : index.joints) {
      urdf::JointConstSharedPtr uj = m.getJoint(name);
      if (!uj) continue;
      Joint j;
      j.name = name;
      j.line = line;
      switch (uj->type) {
        case urdf::Joint::REVOLUTE: j.type = JointType::kRevolute; break;
        case urdf::Joint::CONTINUOUS: j.type = JointType::kContinuous; break;
        case urdf::Joint::PRISMATIC: j.type = JointType::kPrismatic; break;
        case urdf::Joint::FLOATING: j.type = JointType::kFloating; break;
        case urdf::Joint::PLANAR: j.type = JointType::kPlanar; break;
        case urdf::Joint::FIXED: j.type = JointType::kFixed; break;
        default: throw RobotError(Where("joint", name, line) + ": unknown joint type");
      }
      auto parent = link_index.find(uj->parent_link_name);
      auto child = link_index.find(uj->child_link_name);
      if (parent == link_index.end() || child == link_index.end())
        throw RobotError(Where("joint", name, line) + ": parent or child link not found");
      j.parent_link = parent->second;
      j.child_link = child->second;
      j.origin = ToPose(uj->parent_to_joint_origin_transform);
      j.axis = {uj->axis.x, uj->axis.y, uj->axis.z};
      if (j.movable() && j.type != JointType::kFloating && j.type != JointType::kPlanar) {
        const double n = j.axis.norm();
        if (!(n > 1e-12)) throw RobotError(Where("joint", name, line) + ": axis must be a non-zero vector");
        j.axis /= n;
      }
      if (uj->limits) {
        j.effort = uj->limits->effort;
        j.velocity = uj->limits->velocity;
        if ((j.type == JointType::kRevolute || j.type == JointType::kPrismatic) &&
            uj->limits->lower < uj->limits->upper) {
          j.has_position_limits = true;
          j.lower = uj->limits->lower;
          j.upper = uj->limits->upper;
        }
        if (!(j.effort >= 0.0) || !(j.velocity >= 0.0))
          throw RobotError(Where("joint", name, line) + ": <limit> effort and velocity must be >= 0");
      }
      if (uj->dynamics) {
        j.damping = uj->dynamics->damping;
        j.friction = uj->dynamics->friction;
        if (!(j.damping >= 0.0) || !(j.friction >= 0.0))
          throw RobotError(Where("joint", name, line) + ": <dynamics> damping and friction must be >= 0");
      }
      joints.push_back(j);
    }
    return std::make_shared<const RobotModel>(m.getName(), source_, std::move(links), std::move(joints));
  }

 private:
  std::string Where(const char* kind, const std::string& name, int line) const {
    return At(source_, line) + ": " + kind + " '" + name + "'";
  }

  Geometry ConvertGeometry(const urdf::Geometry* g, const std::string& where, bool load) {
    Geometry out;
    if (!g) throw RobotError(where + ": geometry missing");
    switch (g->type) {
      case urdf::Geometry::BOX: {
        const auto* b = static_cast<const urdf::Box*>(g);
        out.type = GeometryType::kBox;
        out.box_size = {b->dim.x, b->dim.y, b->dim.z};
        if (!(out.box_size.minCoeff() > 0.0) || !out.box_size.allFinite())
          throw RobotError(where + ": box size must be > 0 on every axis");
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto* c = static_cast<const urdf::Cylinder*>(g);
        out.type = GeometryType::kCylinder;
        out.radius = c->radius;
        out.length = c->length;
        if (!(out.radius > 0.0) || !(out.length > 0.0) || !std::isfinite(out.radius) || !std::isfinite(out.length))
          throw RobotError(where + ": cylinder radius and length must be > 0");
        break;
      }
      case urdf::Geometry::SPHERE: {
        const auto* s = static_cast<const urdf::Sphere*>(g);
        out.type = GeometryType::kSphere;
        out.radius = s->radius;
        if (!(out.radius > 0.0) || !std::isfinite(out.radius))
          throw RobotError(where + ": sphere radius must be > 0");
        break;
      }
      case urdf::Geometry::MESH: {
        const auto* m = static_cast<const urdf::Mesh*>(g);
        out.type = GeometryType::kMesh;
        out.mesh_uri = m->filename;
        out.mesh_scale = {m->scale.x, m->scale.y, m->scale.z};
        const std::vector<std::string> tried = ResourceCandidates(out.mesh_uri, base_dir_, options_);
        for (const std::string& c : tried) {
          std::error_code ec;
          if (fs::is_regular_file(c, ec)) {
            out.mesh_path = c;
            break;
          }
        }
        if (out.mesh_path.empty()) {
          std::string list;
          for (const std::string& c : tried) list += (list.empty() ? "" : ", ") + c;
          throw RobotError(where + ": mesh '" + out.mesh_uri + "' not found; looked in: " +
                           (list.empty() ? "(nowhere: malformed URI)" : list));
        }
        if (load) {
          std::ostringstream key_text;
          key_text << std::hexfloat << out.mesh_path << '|' << out.mesh_scale.x() << ',' << out.mesh_scale.y() << ','
                   << out.mesh_scale.z();
          const std::string key = key_text.str();
          auto it = cache_.find(key);
          if (it == cache_.end()) {
            try {
              it = cache_.emplace(key, LoadMesh(out.mesh_path, out.mesh_scale)).first;
            } catch (const RobotError& e) {
              throw RobotError(where + ": mesh '" + out.mesh_uri + "': " + e.what());
            }
          }
          out.mesh = it->second;
        }
        break;
      }
      default: throw RobotError(where + ": unknown geometry type");
    }
    return out;
  }

  Link ConvertLink(const urdf::ModelInterface& m, const urdf::Link& ul, int line) {
    Link l;
    l.name = ul.name;
    l.line = line;
    const std::string where = Where("link", ul.name, line);
    if (ul.inertial) {
      Inertial in;
      in.mass = ul.inertial->mass;
      in.origin = ToPose(ul.inertial->origin);
      const urdf::Inertial& i = *ul.inertial;
      in.inertia << i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz;
      l.inertial = in;
    }
    for (const urdf::VisualSharedPtr& v : ul.visual_array) {
      if (!v) continue;
      Visual out;
      out.name = v->name;
      out.origin = ToPose(v->origin);
      out.geometry = ConvertGeometry(v->geometry.get(), where, options_.load_visual_meshes);
      out.material = v->material_name;
      urdf::MaterialConstSharedPtr mat = v->material;
      if (!mat && !v->material_name.empty()) mat = m.getMaterial(v->material_name);
      if (mat) {
        out.texture = mat->texture_filename;
        const bool blank = mat->color.r == 0.0f && mat->color.g == 0.0f && mat->color.b == 0.0f;
        if (!(blank && !mat->texture_filename.empty())) {
          out.has_color = true;
          out.color = {mat->color.r, mat->color.g, mat->color.b, mat->color.a};
        }
      }
      l.visuals.push_back(std::move(out));
    }
    for (const urdf::CollisionSharedPtr& c : ul.collision_array) {
      if (!c) continue;
      Collision out;
      out.name = c->name;
      out.origin = ToPose(c->origin);
      out.geometry = ConvertGeometry(c->geometry.get(), where, options_.load_collision_meshes);
      l.collisions.push_back(std::move(out));
    }
    return l;
  }

  std::string source_;
  std::string base_dir_;
  const UrdfOptions& options_;
  std::map<std::string, std::shared_ptr<const TriangleMesh>> cache_;
};

}  // namespace

std::vector<std::string> ResourceCandidates(const std::string& uri, const std::string& urdf_dir,
                                            const UrdfOptions& options) {
  std::vector<std::string> out;
  auto add = [&out](const std::string& p) {
    for (const std::string& e : out)
      if (e == p) return;
    out.push_back(p);
  };
  constexpr std::string_view kPackage = "package://";
  constexpr std::string_view kFile = "file://";
  if (StartsWith(uri, kPackage)) {
    const std::string rest = uri.substr(kPackage.size());
    const auto slash = rest.find('/');
    if (slash == std::string::npos || slash == 0) return out;
    const std::string name = rest.substr(0, slash);
    const std::string rel = rest.substr(slash + 1);
    for (const auto& [pkg, dir] : options.package_path.packages)
      if (pkg == name) add(Join(dir, rel));
    for (const std::string& root : options.package_path.roots) add(Join(fs::path(root) / name, rel));
    if (options.use_environment) {
      if (const char* env = std::getenv("FORMATION_PACKAGE_PATH")) {
        for (const std::string& entry : Split(env, ':')) {
          if (entry.empty()) continue;
          const auto eq = entry.find('=');
          if (eq != std::string::npos) {
            if (entry.substr(0, eq) == name) add(Join(entry.substr(eq + 1), rel));
          } else {
            add(Join(fs::path(entry) / name, rel));
          }
        }
      }
    }
    if (!urdf_dir.empty()) {
      for (fs::path p = fs::absolute(urdf_dir).lexically_normal(); !p.empty(); p = p.parent_path()) {
        if (p.filename() == name) add(Join(p, rel));
        if (p == p.root_path()) break;
      }
    }
    if (options.use_shipped_packages)
      for (const auto& [pkg, dir] : ShippedPackages())
        if (pkg == name) add(Join(dir, rel));
    return out;
  }
  if (StartsWith(uri, kFile)) {
    add(fs::path(uri.substr(kFile.size())).lexically_normal().string());
    return out;
  }
  if (fs::path(uri).is_absolute()) {
    add(fs::path(uri).lexically_normal().string());
  } else {
    add(Join(urdf_dir.empty() ? fs::current_path() : fs::path(urdf_dir), uri));
  }
  return out;
}

std::string ResolveResource(const std::string& uri, const std::string& urdf_dir, const UrdfOptions& options) {
  const std::vector<std::string> candidates = ResourceCandidates(uri, urdf_dir, options);
  for (const std::string& c : candidates) {
    std::error_code ec;
    if (fs::is_regular_file(c, ec)) return c;
  }
  std::string list;
  for (const std::string& c : candidates) list += (list.empty() ? "" : ", ") + c;
  throw RobotError("'" + uri + "' not found; looked in: " + (list.empty() ? "(nowhere: malformed URI)" : list));
}

std::shared_ptr<const RobotModel> ParseRobotModel(std::string_view urdf_xml, const std::string& base_dir,
                                                  const UrdfOptions& options, const std::string& source) {
  // TinyXML steps over a UTF-8 lead byte by its sequence's length, past the
  // terminator when the text ends inside a sequence; NULs after the text keep
  // that read inside the buffer (both parsers stop at the first NUL).
  std::string xml(urdf_xml);
  xml.append(8, '\0');
  const XmlIndex index = IndexXml(xml, source);
  urdf::ModelInterfaceSharedPtr model;
  std::string message;
  {
    std::lock_guard<std::mutex> lock(ParseMutex());
    CaptureLog capture;
    console_bridge::useOutputHandler(&capture);
    try {
      model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      message = e.what();
    }
    console_bridge::restorePreviousOutputHandler();
    if (message.empty()) message = capture.message();
  }
  if (!model)
    throw RobotError(source + ": not a valid URDF: " + (message.empty() ? "urdfdom rejected it" : OneLine(message)));
  Builder builder(source, base_dir, options);
  return builder.Build(*model, index);
}

std::shared_ptr<const RobotModel> LoadRobotModel(const std::string& path, const UrdfOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RobotError(path + ": cannot open URDF file");
  std::ostringstream text;
  text << in.rdbuf();
  const fs::path dir = fs::absolute(fs::path(path)).parent_path();
  return ParseRobotModel(text.str(), dir.string(), options, path);
}

}  // namespace formation
