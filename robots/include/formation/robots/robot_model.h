// A robot description as the URDF states it, immutable once loaded: links
// with their inertials and their visual and collision geometry (primitives
// and meshes), and the joints that connect them into a tree. Loaded by
// LoadRobotModel (urdf.h); what moves lives in an engine's state, not here.
//
// Frames follow URDF: a joint's origin is the child link's frame in the
// parent link's frame at joint position 0; a geometry's or inertial's origin
// is its frame in its link's frame. Nothing here depends on a physics engine.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "formation/robots/mesh.h"

namespace formation {

// Every problem with a robot description a user can cause: a file that does
// not parse, a missing mesh, an impossible mass, no drivable wheels. The
// message is one line naming the file (and line, link or joint).
class RobotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A rigid transform: maps points of the frame it describes into its parent frame.
struct Pose3 {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();

  Eigen::Vector3d operator*(const Eigen::Vector3d& point) const { return rotation * point + position; }
  Pose3 operator*(const Pose3& child) const {
    return {rotation * child.position + position, (rotation * child.rotation).normalized()};
  }
  Pose3 Inverse() const {
    const Eigen::Quaterniond inv = rotation.conjugate();
    return {-(inv * position), inv};
  }
  Eigen::Matrix3d R() const { return rotation.toRotationMatrix(); }
};

struct Rgba {
  float r = 0.8f, g = 0.8f, b = 0.8f, a = 1.0f;
};

enum class GeometryType { kBox, kCylinder, kSphere, kMesh };

struct Geometry {
  GeometryType type = GeometryType::kBox;
  Eigen::Vector3d box_size = Eigen::Vector3d::Zero();  // kBox: full extents along x, y, z, m
  double radius = 0.0;                                  // kCylinder (axis z), kSphere, m
  double length = 0.0;                                  // kCylinder, along z, m
  std::string mesh_uri;                                 // kMesh: the filename as the URDF writes it
  std::string mesh_path;                                // kMesh: the file it resolved to
  Eigen::Vector3d mesh_scale = Eigen::Vector3d::Ones();  // kMesh: the URDF's scale
  // kMesh: vertices with mesh_scale applied, in the geometry's frame; null
  // when the loader was told not to load this kind of mesh.
  std::shared_ptr<const TriangleMesh> mesh;
};

struct Visual {
  std::string name;
  int line = 0;  // line of <visual> in the file (0 if unknown)
  Pose3 origin;  // in the link frame
  Geometry geometry;
  std::string material;  // the URDF material name ("" if none)
  Rgba color;            // the material's rgba, or the default grey when has_color is false
  bool has_color = false;
  std::string texture;  // the material's texture filename as written, if any
};

struct Collision {
  std::string name;
  int line = 0;  // line of <collision> in the file (0 if unknown)
  Pose3 origin;  // in the link frame
  Geometry geometry;
};

struct Inertial {
  double mass = 0.0;                                     // kg, > 0
  Pose3 origin;                                          // centre of mass and inertia axes, in the link frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();     // kg m^2, about the centre of mass, in `origin`'s axes
};

struct Link {
  std::string name;
  int line = 0;  // line of <link> in the file (0 if unknown)
  std::optional<Inertial> inertial;
  std::vector<Visual> visuals;
  std::vector<Collision> collisions;
  int parent_joint = -1;  // -1 for the root link
  std::vector<int> child_joints;
};

enum class JointType { kFixed, kRevolute, kContinuous, kPrismatic, kFloating, kPlanar };
std::string_view ToString(JointType type);

struct Joint {
  std::string name;
  int line = 0;
  JointType type = JointType::kFixed;
  int parent_link = -1;
  int child_link = -1;
  Pose3 origin;                                      // child frame in the parent link frame at position 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();    // unit, in the child (joint) frame
  bool has_position_limits = false;                   // revolute and prismatic joints: lower/upper apply
  double lower = 0.0, upper = 0.0;                    // rad or m
  double effort = 0.0;                                // N m or N; 0: the URDF gives none
  double velocity = 0.0;                              // rad/s or m/s; 0: the URDF gives none
  double damping = 0.0;                               // N m s/rad (URDF <dynamics>)
  double friction = 0.0;                              // N m (URDF <dynamics>)
  bool movable() const { return type != JointType::kFixed; }
};

// Bounds on the numbers of a robot description: beyond them a value is an
// error (a typo or an attack), not a robot.
inline constexpr double kMaxLinkMass = 1e5;      // kg
inline constexpr double kMaxLength = 1e3;        // m: any origin's offset, any size
inline constexpr double kMaxInertia = kMaxLinkMass * kMaxLength * kMaxLength;  // kg m^2, any entry
inline constexpr double kMinMeshScale = 1e-9;    // |scale| per axis, and at most kMaxLength

class RobotModel {
 public:
  // Checks the tree (one root, every link reachable, indices in range),
  // every pose, size and axis (finite, within kMaxLength), and every
  // inertial: mass finite in (0, kMaxLinkMass], inertia finite, symmetric
  // positive semi-definite, its principal moments obeying the triangle
  // inequality (I1 + I2 >= I3; more than 5 % short is an error, less a
  // warning). Throws RobotError naming source:line and the link or joint.
  // Adds to `warnings` an inertia implausible for its body's mass and size
  // (MassPropertyWarnings).
  RobotModel(std::string name, std::string source, std::vector<Link> links, std::vector<Joint> joints,
             std::vector<std::string> warnings = {});

  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }  // the URDF file (or "<string>")
  const std::vector<Link>& links() const { return links_; }
  const std::vector<Joint>& joints() const { return joints_; }
  const Link& link(int i) const { return links_[i]; }
  const Joint& joint(int i) const { return joints_[i]; }
  int root_link() const { return root_; }
  int FindLink(std::string_view name) const;   // -1 when there is none
  int FindJoint(std::string_view name) const;  // -1 when there is none

  // Each link's frame in the root link's frame with every joint at 0.
  const std::vector<Pose3>& rest_poses() const { return rest_poses_; }
  // The parent link of `link` (-1 for the root).
  int parent_link(int link) const;
  double total_mass() const;
  // What loaded but looks wrong, one line each ("source:line: link 'x': ..."):
  // a visual mesh not found, a simplified collision mesh, marginal or
  // implausible mass properties.
  const std::vector<std::string>& warnings() const { return warnings_; }
  // "source:line: link 'name'" for messages.
  std::string WhereLink(int link) const;
  std::string WhereJoint(int joint) const;

 private:
  std::string name_;
  std::string source_;
  std::vector<Link> links_;
  std::vector<Joint> joints_;
  int root_ = -1;
  std::vector<Pose3> rest_poses_;
  std::vector<std::string> warnings_;
};

// Links welded together by fixed joints, treated as one rigid body: what a
// physics engine builds one body (or multibody link) from.
struct RigidGroup {
  int root_link = -1;             // the group's frame is this link's frame
  std::vector<int> links;         // root_link first, then every link welded to it
  std::vector<Pose3> link_poses;  // each member's frame in the group frame (same order as links)
  int parent_group = -1;          // -1 for the base group
  int joint = -1;                 // the movable joint from parent_group to this group (-1 for the base)
  double mass = 0.0;              // kg, sum over members with an inertial
  Eigen::Vector3d com = Eigen::Vector3d::Zero();          // centre of mass, group frame (zero if massless)
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();      // about com, group-frame axes, kg m^2
};

// The rigid groups of the model: the first is the root's group (the base);
// a group always comes after its parent group.
std::vector<RigidGroup> GroupRigidLinks(const RobotModel& model);

// Bodies whose inertia is far from what their mass and size allow: for each
// rigid group with a mass and geometry (collision, else visual), its largest
// principal moment against m r^2, r the farthest point of the geometry from
// the centre of mass (no body of mass m inside that radius exceeds m r^2):
// above 2 m r^2, or below m r^2 / 1000, is a warning with the numbers.
std::vector<std::string> MassPropertyWarnings(const RobotModel& model);

}  // namespace formation
