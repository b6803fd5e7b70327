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

RobotModel::RobotModel(std::string name, std::string source, std::vector<Link> links, std::vector<Joint> joints)
    : name_(std::move(name)), source_(std::move(source)), links_(std::move(links)), joints_(std::move(joints)) {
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
    if (!l.inertial) continue;
    const Inertial& in = *l.inertial;
    if (!std::isfinite(in.mass) || !(in.mass > 0.0))
      throw RobotError(WhereLink(i) + ": mass " + Num(in.mass) + ": expected a finite value > 0 kg");
    if (!in.inertia.allFinite()) throw RobotError(WhereLink(i) + ": inertia has a non-finite entry");
    const Eigen::Matrix3d sym = 0.5 * (in.inertia + in.inertia.transpose());
    const Eigen::Vector3d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(sym).eigenvalues();
    const double scale = std::max(1e-300, sym.diagonal().cwiseAbs().maxCoeff());
    if (eig.minCoeff() < -1e-9 * scale)
      throw RobotError(WhereLink(i) + ": inertia is not positive semi-definite (principal moments " + Num(eig(0)) +
                       ", " + Num(eig(1)) + ", " + Num(eig(2)) + " kg m^2)");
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

}  // namespace formation
