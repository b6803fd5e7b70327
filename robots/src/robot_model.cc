#include "formation/robots/robot_model.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <deque>
#include <sstream>

namespace formation {
namespace {

std::string Where(const std::string& source, int line, const char* kind, const std::string& name) {
  std::string s = source;
  if (line > 0) {
    s += ':';
    s += std::to_string(line);
  }
  s += ": ";
  s += kind;
  s += " '";
  s += name;
  s += '\'';
  return s;
}

std::string Num(double v) {
  std::ostringstream out;
  out.precision(6);
  out << v;
  return out.str();
}


// Throws unless the pose is finite and its offset within kMaxLength.
void CheckPose(const Pose3& p, const std::string& where, const char* what) {
  if (!p.position.allFinite() || !p.rotation.coeffs().allFinite())
    throw RobotError(where + ": " + what + " origin is not finite (xyz " + Num(p.position.x()) + " " +
                     Num(p.position.y()) + " " + Num(p.position.z()) + "): give finite xyz and rpy");
  if (p.position.cwiseAbs().maxCoeff() > kMaxLength)
    throw RobotError(where + ": " + what + " origin xyz " + Num(p.position.x()) + " " + Num(p.position.y()) + " " +
                     Num(p.position.z()) + " m is beyond " + Num(kMaxLength) + " m: check its units (metres)");
}

void CheckGeometry(const Geometry& g, const std::string& where) {
  auto size = [&](double v, const char* what) {
    if (!(v > 0.0 && v <= kMaxLength))
      throw RobotError(where + ": " + what + " " + Num(v) + ": expected a finite size in (0, " + Num(kMaxLength) +
                       "] m");
  };
  switch (g.type) {
    case GeometryType::kBox:
      for (int i = 0; i < 3; ++i) size(g.box_size(i), "box size");
      break;
    case GeometryType::kCylinder:
      size(g.radius, "cylinder radius");
      size(g.length, "cylinder length");
      break;
    case GeometryType::kSphere: size(g.radius, "sphere radius"); break;
    case GeometryType::kMesh:
      for (int i = 0; i < 3; ++i) {
        const double a = std::abs(g.mesh_scale(i));
        if (!(a >= kMinMeshScale && a <= kMaxLength))
          throw RobotError(where + ": mesh '" + g.mesh_uri + "' scale " + Num(g.mesh_scale.x()) + " " +
                           Num(g.mesh_scale.y()) + " " + Num(g.mesh_scale.z()) +
                           ": expected finite, non-zero factors of magnitude in [" + Num(kMinMeshScale) + ", " +
                           Num(kMaxLength) + "]");
      }
      break;
  }
}

std::string Moments(const Eigen::Vector3d& m) {
  return Num(m(0)) + ", " + Num(m(1)) + ", " + Num(m(2)) + " kg m^2";
}

}  // namespace

std::string_view ToString(JointType type) {
  switch (type) {
    case JointType::kFixed: return "fixed";
    case JointType::kRevolute: return "revolute";
    case JointType::kContinuous: return "continuous";
    case JointType::kPrismatic: return "prismatic";
    case JointType::kFloating: return "floating";
    case JointType::kPlanar: return "planar";
  }
  return "unknown";
}

RobotModel::RobotModel(std::string name, std::string source, std::vector<Link> links, std::vector<Joint> joints,
                       std::vector<std::string> warnings)
    : name_(std::move(name)),
      source_(std::move(source)),
      links_(std::move(links)),
      joints_(std::move(joints)),
      warnings_(std::move(warnings)) {
  if (links_.empty()) throw RobotError(source_ + ": robot '" + name_ + "' has no links");
  const int n = static_cast<int>(links_.size());
  for (Link& l : links_) {
    l.parent_joint = -1;
    l.child_joints.clear();
  }
  for (int j = 0; j < static_cast<int>(joints_.size()); ++j) {
    const Joint& joint = joints_[j];
    if (joint.parent_link < 0 || joint.parent_link >= n || joint.child_link < 0 || joint.child_link >= n)
      throw RobotError(WhereJoint(j) + ": parent or child link out of range");
    Link& child = links_[joint.child_link];
    if (child.parent_joint >= 0)
      throw RobotError(WhereJoint(j) + ": link '" + child.name + "' already has a parent joint");
    child.parent_joint = j;
    links_[joint.parent_link].child_joints.push_back(j);
    CheckPose(joint.origin, WhereJoint(j), "the joint's");
    if (joint.movable() && joint.type != JointType::kFloating && joint.type != JointType::kPlanar) {
      const double norm = joint.axis.norm();
      if (!(norm > 1e-12) || !std::isfinite(norm)) throw RobotError(WhereJoint(j) + ": axis must be a non-zero vector");
    }
  }
  for (int i = 0; i < n; ++i) {
    if (links_[i].parent_joint >= 0) continue;
    if (root_ >= 0)
      throw RobotError(source_ + ": robot '" + name_ + "' has two root links, '" + links_[root_].name + "' and '" +
                       links_[i].name + "'");
    root_ = i;
  }
  if (root_ < 0) throw RobotError(source_ + ": robot '" + name_ + "' has no root link (the joints form a cycle)");

  for (int i = 0; i < n; ++i) {
    const Link& l = links_[i];
    for (const Visual& v : l.visuals) {
      const std::string where = Where(source_, v.line > 0 ? v.line : l.line, "link", l.name) + ": visual";
      CheckPose(v.origin, where, "its");
      CheckGeometry(v.geometry, where);
    }
    for (const Collision& c : l.collisions) {
      const std::string where = Where(source_, c.line > 0 ? c.line : l.line, "link", l.name) + ": collision";
      CheckPose(c.origin, where, "its");
      CheckGeometry(c.geometry, where);
    }
    if (!l.inertial) continue;
    const Inertial& in = *l.inertial;
    CheckPose(in.origin, WhereLink(i), "the <inertial>");
    if (!std::isfinite(in.mass) || !(in.mass > 0.0) || in.mass > kMaxLinkMass)
      throw RobotError(WhereLink(i) + ": mass " + Num(in.mass) + ": expected a finite value > 0 kg and at most " +
                       Num(kMaxLinkMass) + " kg");
    if (!in.inertia.allFinite()) throw RobotError(WhereLink(i) + ": inertia has a non-finite entry");
    if (in.inertia.cwiseAbs().maxCoeff() > kMaxInertia)
      throw RobotError(WhereLink(i) + ": inertia entry " + Num(in.inertia.cwiseAbs().maxCoeff()) +
                       " kg m^2 is beyond " + Num(kMaxInertia) + " kg m^2: check its units (kg m^2)");
    const Eigen::Matrix3d sym = 0.5 * (in.inertia + in.inertia.transpose());
    const Eigen::Vector3d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(sym).eigenvalues();  // ascending
    const double scale = std::max(1e-300, sym.diagonal().cwiseAbs().maxCoeff());
    if (eig.minCoeff() < -1e-9 * scale)
      throw RobotError(WhereLink(i) + ": inertia is not positive semi-definite (principal moments " + Moments(eig) +
                       ")");
    // No rigid body has one principal moment larger than the other two together.
    const double shortfall = eig(2) > 0.0 ? (eig(2) - eig(0) - eig(1)) / eig(2) : 0.0;
    if (shortfall > 0.05)
      throw RobotError(WhereLink(i) + ": inertia is impossible for a rigid body: principal moments " + Moments(eig) +
                       " break the triangle inequality (" + Num(eig(0)) + " + " + Num(eig(1)) + " < " +
                       Num(eig(2)) + "): check ixx, iyy, izz");
    if (shortfall > 1e-6)
      warnings_.push_back(WhereLink(i) + ": principal moments " + Moments(eig) +
                          " break the triangle inequality by " + Num(100.0 * shortfall) +
                          " % (I1 + I2 < I3): simulated as given");
  }

  // Rest poses, breadth first from the root; every link must be reached.
  rest_poses_.assign(n, Pose3{});
  std::vector<char> seen(n, 0);
  std::deque<int> queue{root_};
  seen[root_] = 1;
  while (!queue.empty()) {
    const int i = queue.front();
    queue.pop_front();
    for (int j : links_[i].child_joints) {
      const int c = joints_[j].child_link;
      if (seen[c]) throw RobotError(WhereJoint(j) + ": the joints form a cycle");
      seen[c] = 1;
      rest_poses_[c] = rest_poses_[i] * joints_[j].origin;
      queue.push_back(c);
    }
  }
  for (int i = 0; i < n; ++i)
    if (!seen[i]) throw RobotError(WhereLink(i) + ": not connected to the root link '" + links_[root_].name + "'");
  for (std::string& w : MassPropertyWarnings(*this)) warnings_.push_back(std::move(w));
}

int RobotModel::FindLink(std::string_view name) const {
  for (int i = 0; i < static_cast<int>(links_.size()); ++i)
    if (links_[i].name == name) return i;
  return -1;
}

int RobotModel::FindJoint(std::string_view name) const {
  for (int i = 0; i < static_cast<int>(joints_.size()); ++i)
    if (joints_[i].name == name) return i;
  return -1;
}

int RobotModel::parent_link(int link) const {
  const int j = links_[link].parent_joint;
  return j < 0 ? -1 : joints_[j].parent_link;
}

double RobotModel::total_mass() const {
  double m = 0.0;
  for (const Link& l : links_)
    if (l.inertial) m += l.inertial->mass;
  return m;
}

std::string RobotModel::WhereLink(int link) const {
  return Where(source_, links_[link].line, "link", links_[link].name);
}

std::string RobotModel::WhereJoint(int joint) const {
  return Where(source_, joints_[joint].line, "joint", joints_[joint].name);
}

std::vector<RigidGroup> GroupRigidLinks(const RobotModel& model) {
  std::vector<RigidGroup> groups;
  std::deque<int> pending;  // group indices whose members are still to be collected

  auto start_group = [&](int root_link, int parent_group, int joint) {
    RigidGroup g;
    g.root_link = root_link;
    g.parent_group = parent_group;
    g.joint = joint;
    groups.push_back(std::move(g));
    pending.push_back(static_cast<int>(groups.size()) - 1);
  };
  start_group(model.root_link(), -1, -1);

  while (!pending.empty()) {
    const int gi = pending.front();
    pending.pop_front();
    // Collect the members: depth first through fixed joints.
    std::vector<std::pair<int, Pose3>> stack{{groups[gi].root_link, Pose3{}}};
    while (!stack.empty()) {
      auto [link, pose] = stack.back();
      stack.pop_back();
      groups[gi].links.push_back(link);
      groups[gi].link_poses.push_back(pose);
      const std::vector<int>& children = model.link(link).child_joints;
      for (int j : children)
        if (model.joint(j).movable()) start_group(model.joint(j).child_link, gi, j);
      for (auto it = children.rbegin(); it != children.rend(); ++it) {
        const Joint& j = model.joint(*it);
        if (!j.movable()) stack.push_back({j.child_link, pose * j.origin});
      }
    }
    // Combined inertial in the group frame.
    RigidGroup& g = groups[gi];
    double mass = 0.0;
    Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < g.links.size(); ++k) {
      const Link& l = model.link(g.links[k]);
      if (!l.inertial) continue;
      mass += l.inertial->mass;
      weighted += l.inertial->mass * (g.link_poses[k] * l.inertial->origin.position);
    }
    g.mass = mass;
    g.com = mass > 0.0 ? Eigen::Vector3d(weighted / mass) : Eigen::Vector3d::Zero();
    Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
    for (std::size_t k = 0; k < g.links.size(); ++k) {
      const Link& l = model.link(g.links[k]);
      if (!l.inertial) continue;
      const Pose3 frame = g.link_poses[k] * l.inertial->origin;
      const Eigen::Matrix3d R = frame.R();
      const Eigen::Vector3d d = frame.position - g.com;
      inertia += R * l.inertial->inertia * R.transpose() +
                 l.inertial->mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
    }
    g.inertia = 0.5 * (inertia + inertia.transpose());
  }
  return groups;
}

namespace {

// Points bounding a geometry (box corners; a cylinder's and a sphere's
// bounding-box corners; a loaded mesh's vertices), in the group frame.
void AddBoundingPoints(const Geometry& g, const Pose3& frame, std::vector<Eigen::Vector3d>& out) {
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  switch (g.type) {
    case GeometryType::kBox: half = 0.5 * g.box_size; break;
    case GeometryType::kCylinder: half = {g.radius, g.radius, 0.5 * g.length}; break;
    case GeometryType::kSphere: half = Eigen::Vector3d::Constant(g.radius); break;
    case GeometryType::kMesh:
      if (g.mesh)
        for (std::size_t v = 0; v < g.mesh->num_vertices(); ++v) out.push_back(frame * g.mesh->vertex(v));
      return;
  }
  for (int c = 0; c < 8; ++c)
    out.push_back(frame * Eigen::Vector3d((c & 1) ? half.x() : -half.x(), (c & 2) ? half.y() : -half.y(),
                                          (c & 4) ? half.z() : -half.z()));
}

}  // namespace

std::vector<std::string> MassPropertyWarnings(const RobotModel& model) {
  std::vector<std::string> warnings;
  for (const RigidGroup& g : GroupRigidLinks(model)) {
    if (!(g.mass > 0.0)) continue;
    std::vector<Eigen::Vector3d> points;
    for (bool collision : {true, false}) {
      for (std::size_t k = 0; k < g.links.size(); ++k) {
        const Link& l = model.link(g.links[k]);
        if (collision) {
          for (const Collision& c : l.collisions) AddBoundingPoints(c.geometry, g.link_poses[k] * c.origin, points);
        } else {
          for (const Visual& v : l.visuals) AddBoundingPoints(v.geometry, g.link_poses[k] * v.origin, points);
        }
      }
      if (!points.empty()) break;  // visual geometry only where there is no collision geometry
    }
    if (points.empty()) continue;
    double r2 = 0.0;
    for (const Eigen::Vector3d& p : points) r2 = std::max(r2, (p - g.com).squaredNorm());
    const Eigen::Vector3d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(g.inertia).eigenvalues();
    const double bound = g.mass * r2, largest = eig(2);
    if (!(bound > 0.0)) continue;
    std::string who = model.WhereLink(g.root_link);
    if (g.links.size() > 1) who += " (with the " + std::to_string(g.links.size() - 1) + " links fixed to it)";
    const std::string numbers = "largest principal moment " + Num(largest) + " kg m^2 for " + Num(g.mass) +
                                " kg within " + Num(std::sqrt(r2)) + " m of the centre of mass (m r^2 = " +
                                Num(bound) + " kg m^2)";
    if (largest > 2.0 * bound) {
      warnings.push_back(who + ": implausible inertia: " + numbers +
                         "; no body that size can exceed m r^2: check <inertia> (kg m^2, about the centre of mass)");
    } else if (largest < 1e-3 * bound) {
      warnings.push_back(who + ": implausible inertia: " + numbers +
                         "; a body that size has about m r^2 / 10: check <inertia> (kg m^2, about the centre of mass)");
    }
  }
  return warnings;
}

}  // namespace formation
