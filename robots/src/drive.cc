#include "formation/robots/drive.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

namespace formation {
namespace {

constexpr double kHorizontal = 0.1;  // |axis.z| below this: horizontal (~6 degrees)
constexpr double kLateral = 0.9;     // |axis.y| above this: lateral (~25 degrees)
constexpr double kCoaxial = 0.95;    // |cos| between a cylinder's axis and the joint axis

std::string Num(double v) {
  std::ostringstream out;
  out.precision(6);
  out << v;
  return out.str();
}

bool NamedCaster(const std::string& name) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  return lower.find("caster") != std::string::npos;
}

// True when no movable joint lies between `link` and the root.
bool RigidToRoot(const RobotModel& model, int link) {
  for (int l = link; model.link(l).parent_joint >= 0;) {
    const Joint& j = model.joint(model.link(l).parent_joint);
    if (j.movable()) return false;
    l = j.parent_link;
  }
  return true;
}

struct Candidate {
  int joint = -1;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // joint origin, root frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();   // root frame
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // wheel centre on the axis, root frame
  double radius = std::numeric_limits<double>::quiet_NaN();
  std::string reject;  // why it is not a wheel ("" if it is)
};

// Radius and centre from the wheel link's collision geometry; NaN radius if none fits.
void MeasureWheel(const RobotModel& model, Candidate& c) {
  const Joint& j = model.joint(c.joint);
  const Pose3& frame = model.rest_poses()[j.child_link];
  double best = -1.0;
  for (const Collision& col : model.link(j.child_link).collisions) {
    const Pose3 g = frame * col.origin;
    double r = -1.0;
    Eigen::Vector3d centre = g.position;
    switch (col.geometry.type) {
      case GeometryType::kCylinder: {
        const Eigen::Vector3d cyl_axis = g.R().col(2);
        if (std::abs(cyl_axis.dot(c.axis)) >= kCoaxial) r = col.geometry.radius;
        break;
      }
      case GeometryType::kSphere: r = col.geometry.radius; break;
      case GeometryType::kMesh: {
        if (!col.geometry.mesh) break;
        const TriangleMesh& m = *col.geometry.mesh;
        double lo = std::numeric_limits<double>::infinity(), hi = -lo, radial = 0.0;
        for (std::size_t v = 0; v < m.num_vertices(); ++v) {
          const Eigen::Vector3d p = g * m.vertex(v) - c.origin;
          const double along = p.dot(c.axis);
          lo = std::min(lo, along);
          hi = std::max(hi, along);
          radial = std::max(radial, (p - along * c.axis).norm());
        }
        if (m.num_vertices() > 0) {
          r = radial;
          centre = c.origin + 0.5 * (lo + hi) * c.axis;
        }
        break;
      }
      case GeometryType::kBox: break;
    }
    if (r > best) {
      best = r;
      // The centre is on the axis: project the geometry's centre onto it.
      c.centre = c.origin + (centre - c.origin).dot(c.axis) * c.axis;
    }
  }
  if (best > 0.0) c.radius = best;
}

Candidate MakeCandidate(const RobotModel& model, int joint) {
  Candidate c;
  c.joint = joint;
  const Joint& j = model.joint(joint);
  const Pose3& frame = model.rest_poses()[j.child_link];
  c.origin = frame.position;
  c.axis = (frame.rotation * j.axis).normalized();
  c.centre = c.origin;
  MeasureWheel(model, c);
  return c;
}

// An override's bad value: blamed on where it is set (a world file's key),
// else on the model's file.
[[noreturn]] void OverrideError(const DriveOverrides& o, const RobotModel& model, const std::string& field,
                                const std::string& what) {
  if (o.key_location.empty()) throw RobotError(model.source() + ": " + o.key_prefix + field + ": " + what);
  throw RobotError(o.key_location + ": " + o.key_prefix + field + ": " + what + " (in " + model.source() + ")");
}

// "set robots[1].drive.wheel_effort in world.yaml:12"
std::string SetHint(const DriveOverrides& o, const std::string& field) {
  return "set " + o.key_prefix + field + (o.key_location.empty() ? "" : " in " + o.key_location);
}

void CheckPositive(const std::optional<double>& v, const char* field, const DriveOverrides& o,
                   const RobotModel& model) {
  if (v && !(std::isfinite(*v) && *v > 0.0)) OverrideError(o, model, field, Num(*v) + ": expected a finite value > 0");
}

// Names of the model's joints that could be wheels, for messages.
std::string RotatingJoints(const RobotModel& model) {
  std::string out;
  for (const Joint& j : model.joints())
    if (j.type == JointType::kContinuous || j.type == JointType::kRevolute) out += (out.empty() ? "" : ", ") + j.name;
  return out.empty() ? "none" : out;
}

}  // namespace

bool DriveModel::skid_steer() const {
  for (const WheelInfo& w : wheels)
    if (std::abs(w.centre.x() - axle_centre.x()) > 1e-9) return true;
  return false;
}

double DriveModel::RimSpeed(const WheelInfo& wheel, double v, double w) const {
  const double side = wheel.side == WheelSide::kLeft ? -1.0 : 1.0;
  return v + side * w * effective_track() / 2;
}

int DriveModel::num_wheels(WheelSide side) const {
  return static_cast<int>(std::count_if(wheels.begin(), wheels.end(), [side](const WheelInfo& w) { return w.side == side; }));
}

DriveModel FindDrive(const RobotModel& model, const DriveOverrides& o) {
  const std::string& src = model.source();
  CheckPositive(o.wheel_radius, "wheel_radius", o, model);
  CheckPositive(o.track, "track", o, model);
  CheckPositive(o.wheel_effort, "wheel_effort", o, model);
  CheckPositive(o.wheel_speed_limit, "wheel_speed_limit", o, model);
  CheckPositive(o.icr_expansion, "icr_expansion", o, model);
  CheckPositive(o.effective_track, "effective_track", o, model);
  if (o.icr_expansion && o.effective_track)
    OverrideError(o, model, "effective_track", "give icr_expansion or effective_track, not both");
  if (o.left_wheels.empty() != o.right_wheels.empty())
    OverrideError(o, model, o.left_wheels.empty() ? "left_wheels" : "right_wheels",
                  "missing: name both left_wheels and right_wheels, or neither");

  std::vector<Candidate> left, right;
  std::string considered;  // for the "no drivable wheels" message
  auto note = [&considered, &model](const Candidate& c, const std::string& what) {
    considered += (considered.empty() ? "" : "; ") + std::string("joint '") + model.joint(c.joint).name + "' " + what;
  };

  if (!o.left_wheels.empty()) {
    auto take = [&](const std::vector<std::string>& names, const char* field, std::vector<Candidate>& out) {
      for (const std::string& name : names) {
        const int j = model.FindJoint(name);
        if (j < 0)
          OverrideError(o, model, field, "no joint named '" + name + "' (continuous and revolute joints: " +
                                             RotatingJoints(model) + ")");
        const JointType t = model.joint(j).type;
        if (t != JointType::kContinuous && t != JointType::kRevolute)
          OverrideError(o, model, field, "joint '" + name + "' (line " + std::to_string(model.joint(j).line) +
                                             ") is " + std::string(ToString(t)) +
                                             "; a wheel joint is continuous or revolute (these: " +
                                             RotatingJoints(model) + ")");
        out.push_back(MakeCandidate(model, j));
      }
    };
    take(o.left_wheels, "left_wheels", left);
    take(o.right_wheels, "right_wheels", right);
  } else {
    std::vector<Candidate> accepted;
    for (int j = 0; j < static_cast<int>(model.joints().size()); ++j) {
      const Joint& joint = model.joint(j);
      if (joint.type != JointType::kContinuous && joint.type != JointType::kRevolute) continue;
      Candidate c = MakeCandidate(model, j);
      if (NamedCaster(joint.name) || NamedCaster(model.link(joint.child_link).name)) {
        c.reject = "is named as a caster";
      } else if (!RigidToRoot(model, joint.parent_link)) {
        c.reject = "is mounted on a movable joint";
      } else if (std::abs(c.axis.z()) >= kHorizontal) {
        c.reject = "has an axis that is not horizontal";
      } else if (std::abs(c.axis.y()) <= kLateral) {
        c.reject = "has an axis that is not lateral";
      } else if (!o.wheel_radius && !(c.radius > 0.0)) {
        c.reject = "has no coaxial collision cylinder, sphere or loaded mesh to take a radius from";
      }
      if (c.reject.empty()) {
        accepted.push_back(c);
      } else {
        note(c, c.reject);
      }
    }
    double mean_y = 0.0;
    for (const Candidate& c : accepted) mean_y += c.centre.y() / static_cast<double>(accepted.size());
    for (const Candidate& c : accepted) {
      if (c.centre.y() > mean_y + 1e-9) {
        left.push_back(c);
        note(c, "is a left wheel");
      } else if (c.centre.y() < mean_y - 1e-9) {
        right.push_back(c);
        note(c, "is a right wheel");
      } else {
        note(c, "is on the centre line");
      }
    }
    if (left.empty() || right.empty()) {
      if (considered.empty()) considered = "no continuous or revolute joints";
      throw RobotError(src + ": robot '" + model.name() + "': no drivable wheels " +
                       (left.empty() && right.empty() ? "" : left.empty() ? "on the left " : "on the right ") +
                       "(need continuous or revolute joints with a horizontal, lateral axis on each side): " +
                       considered + "; name them with " + SetHint(o, "left_wheels") + " and right_wheels");
    }
  }

  DriveModel d;
  auto add = [&](const std::vector<Candidate>& side, WheelSide s) {
    for (const Candidate& c : side) {
      const Joint& joint = model.joint(c.joint);
      WheelInfo w;
      w.joint = c.joint;
      w.link = joint.child_link;
      w.side = s;
      w.radius = o.wheel_radius ? *o.wheel_radius : c.radius;
      if (!(w.radius > 0.0))
        throw RobotError(model.WhereJoint(c.joint) + ": no wheel radius (no coaxial collision cylinder, sphere or mesh on link '" +
                         model.link(w.link).name + "'): " + SetHint(o, "wheel_radius"));
      w.centre = c.centre;
      w.axis = c.axis;
      // A positive spin about `axis` rolls the wheel along axis x z.
      const double forward = c.axis.cross(Eigen::Vector3d::UnitZ()).x();
      if (std::abs(forward) < 0.1)
        throw RobotError(model.WhereJoint(c.joint) + ": the wheel axis does not point sideways, the wheel cannot drive the robot forward");
      w.forward_sign = forward > 0.0 ? 1.0 : -1.0;
      if (o.wheel_effort) {
        w.effort = *o.wheel_effort;
      } else if (joint.effort > 0.0) {
        w.effort = joint.effort;
      }
      if (o.wheel_speed_limit) {
        w.speed_limit = *o.wheel_speed_limit;
      } else if (joint.velocity > 0.0) {
        w.speed_limit = joint.velocity;
      }
      d.wheels.push_back(w);
    }
  };
  std::sort(left.begin(), left.end(), [](const Candidate& a, const Candidate& b) { return a.joint < b.joint; });
  std::sort(right.begin(), right.end(), [](const Candidate& a, const Candidate& b) { return a.joint < b.joint; });
  add(left, WheelSide::kLeft);
  add(right, WheelSide::kRight);

  Eigen::Vector3d mean_left = Eigen::Vector3d::Zero(), mean_right = Eigen::Vector3d::Zero();
  double radius_sum = 0.0;
  for (const WheelInfo& w : d.wheels) {
    (w.side == WheelSide::kLeft ? mean_left : mean_right) += w.centre;
    radius_sum += w.radius;
  }
  mean_left /= static_cast<double>(left.size());
  mean_right /= static_cast<double>(right.size());
  d.wheel_radius = radius_sum / static_cast<double>(d.wheels.size());
  d.axle_centre = 0.5 * (mean_left + mean_right);
  d.track = o.track ? *o.track : mean_left.y() - mean_right.y();
  if (!(d.track > 0.0))
    throw RobotError(src + ": robot '" + model.name() + "': the left wheels are not to the left (+y) of the right wheels (track " +
                     Num(d.track) + " m): swap " + o.key_prefix + "left_wheels and right_wheels, or " +
                     SetHint(o, "track"));

  if (o.effective_track) {
    d.icr_expansion = *o.effective_track / d.track;
  } else if (o.icr_expansion) {
    d.icr_expansion = *o.icr_expansion;
  } else {
    d.icr_expansion = EstimateIcrExpansion(model, d);
  }
  if (d.icr_expansion < 1.0) {
    const std::string what = "ICR expansion " + Num(d.icr_expansion) + " (effective track " +
                             Num(d.effective_track()) + " m, track " + Num(d.track) +
                             " m): expected at least 1, an effective track at least the track";
    if (o.effective_track || o.icr_expansion)
      OverrideError(o, model, o.effective_track ? "effective_track" : "icr_expansion", what);
    throw RobotError(src + ": robot '" + model.name() + "': " + what);
  }

  // Passive joints, and the casters: named links, and every link beyond a passive joint.
  std::vector<char> is_wheel_joint(model.joints().size(), 0), is_wheel_link(model.links().size(), 0);
  for (const WheelInfo& w : d.wheels) {
    is_wheel_joint[w.joint] = 1;
    is_wheel_link[w.link] = 1;
  }
  for (int j = 0; j < static_cast<int>(model.joints().size()); ++j)
    if (model.joint(j).movable() && !is_wheel_joint[j]) d.passive_joints.push_back(j);
  if (o.casters) {
    for (const std::string& name : *o.casters) {
      const int l = model.FindLink(name);
      if (l < 0) {
        std::string links;
        for (const Link& link : model.links()) links += (links.empty() ? "" : ", ") + link.name;
        OverrideError(o, model, "casters", "no link named '" + name + "' (links: " + links + ")");
      }
      if (is_wheel_link[l]) OverrideError(o, model, "casters", "link '" + name + "' is a wheel, not a caster");
      d.casters.push_back(l);
    }
  } else {
    for (int l = 0; l < static_cast<int>(model.links().size()); ++l) {
      if (is_wheel_link[l]) continue;
      bool caster = NamedCaster(model.link(l).name);
      for (int k = l; !caster && model.link(k).parent_joint >= 0;) {
        const int pj = model.link(k).parent_joint;
        if (model.joint(pj).movable() && !is_wheel_joint[pj]) caster = true;
        k = model.joint(pj).parent_link;
      }
      if (caster) d.casters.push_back(l);
    }
  }
  return d;
}

// ---- skid steer -------------------------------------------------------------

std::vector<double> StaticWheelLoads(const DriveModel& drive, double weight, const Eigen::Vector3d& com) {
  const int n = static_cast<int>(drive.wheels.size());
  std::vector<double> loads(n, n > 0 ? weight / n : 0.0);
  // Loads N with sum N = W, sum N x = W x_c, sum N y = W y_c and |N| least:
  // N = A^T (A A^T)^-1 W (1, x_c, y_c), A's rows 1, x_i, y_i.
  Eigen::MatrixXd A(3, n);
  for (int i = 0; i < n; ++i) A.col(i) << 1.0, drive.wheels[i].centre.x(), drive.wheels[i].centre.y();
  const Eigen::Matrix3d AAt = A * A.transpose();
  Eigen::FullPivLU<Eigen::Matrix3d> lu(AAt);
  if (lu.rank() < 3) return loads;
  const Eigen::VectorXd N = A.transpose() * lu.solve(Eigen::Vector3d(weight, weight * com.x(), weight * com.y()));
  for (int i = 0; i < n; ++i) loads[i] = std::max(N(i), 0.0);
  return loads;
}

namespace {

// The ground's pull on the wheels of a robot turning at w about the point
// (x0, 0) (root frame, from the axle centre) with rim speeds -1 (left), +1
// (right): each wheel's contact slips at s = (-w y - u, w (x - x0)) and is
// pushed back with the force of the friction ellipse that dissipates most,
// -N (mu^2 s_x, mu2^2 s_y) / |(mu s_x, mu2 s_y)|. The sideways sum of those
// forces and their yaw moment about the spin centre; `torques` (if not
// null): each wheel's motor torque, its friction along its rolling direction
// times its radius.
struct Pull {
  double sideways = 0.0, moment = 0.0;
};
Pull GroundPull(const DriveModel& d, const std::vector<double>& loads, double mu, double mu2, double w, double x0,
                std::vector<double>* torques = nullptr) {
  if (torques) torques->assign(d.wheels.size(), 0.0);
  Pull pull;
  for (std::size_t i = 0; i < d.wheels.size(); ++i) {
    const WheelInfo& wheel = d.wheels[i];
    const double x = wheel.centre.x() - d.axle_centre.x() - x0, y = wheel.centre.y() - d.axle_centre.y();
    const double u = wheel.side == WheelSide::kLeft ? -1.0 : 1.0;
    const double sx = -w * y - u, sy = w * x;
    const double norm = std::hypot(mu * sx, mu2 * sy);
    if (!(norm > 0.0)) continue;  // rolling without slip: no friction needed
    const double fx = -loads[i] * mu * mu * sx / norm, fy = -loads[i] * mu2 * mu2 * sy / norm;
    pull.sideways += fy;
    pull.moment += x * fy - y * fx;
    if (torques) (*torques)[i] = std::abs(fx) * wheel.radius;
  }
  return pull;
}

// Bisection for the root of a function increasing from f(lo) <= 0 to
// f(hi) >= 0.
template <class F>
double Root(F f, double lo, double hi) {
  for (int it = 0; it < 200 && hi - lo > 1e-14 * std::max(std::abs(lo), std::abs(hi)); ++it) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

SkidSteerSpin QuasiStaticSpin(const DriveModel& d, const std::vector<double>& loads, double mu, double mu2) {
  SkidSteerSpin s;
  double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
  for (const WheelInfo& wheel : d.wheels) {
    x_min = std::min(x_min, wheel.centre.x() - d.axle_centre.x());
    x_max = std::max(x_max, wheel.centre.x() - d.axle_centre.x());
  }
  // For a turn rate w, the spin centre is where the wheels' sideways pulls
  // cancel (they grow with x0, from all pulling one way with the centre at
  // the rearmost axle to the other at the frontmost); the rate is where the
  // yaw moment about it cancels (it falls from driving at w = 0, every wheel
  // spinning in place, to resisting at w = 2 / track, the rims rolling and
  // the wheels off the centre sliding sideways).
  auto centre = [&](double w) {
    return Root([&](double x0) { return GroundPull(d, loads, mu, mu2, w, x0).sideways; }, x_min, x_max);
  };
  const double w_max = 2.0 / d.track;
  double w = w_max;
  if (GroundPull(d, loads, mu, mu2, w_max, centre(w_max)).moment < 0.0)
    w = Root([&](double rate) { return -GroundPull(d, loads, mu, mu2, rate, centre(rate)).moment; }, 0.0, w_max);
  s.spin_centre_x = centre(w);
  s.icr_expansion = w_max / w;
  for (std::size_t i = 0; i < d.wheels.size(); ++i) {
    const WheelInfo& wheel = d.wheels[i];
    const Eigen::Vector2d r(wheel.centre.x() - d.axle_centre.x() - s.spin_centre_x,
                            wheel.centre.y() - d.axle_centre.y());
    s.drag_moment += mu * loads[i] * r.norm();
    s.drive_moment += wheel.effort / wheel.radius * std::abs(r.y());
  }
  std::vector<double> torques;
  GroundPull(d, loads, mu, mu2, w, s.spin_centre_x, &torques);
  s.reachable = true;
  for (std::size_t i = 0; i < d.wheels.size(); ++i) {
    s.motor_torque = std::max(s.motor_torque, torques[i]);
    if (!(d.wheels[i].effort >= torques[i])) s.reachable = false;  // an unknown (NaN) effort too
  }
  return s;
}

double EstimateIcrExpansion(const RobotModel& model, const DriveModel& drive) {
  if (!drive.skid_steer()) return 1.0;
  double mass = 0.0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (int l = 0; l < static_cast<int>(model.links().size()); ++l) {
    const std::optional<Inertial>& in = model.link(l).inertial;
    if (!in) continue;
    mass += in->mass;
    moment += in->mass * (model.rest_poses()[l] * in->origin.position);
  }
  if (!(mass > 0.0)) return 1.0;
  const std::vector<double> loads = StaticWheelLoads(drive, mass, moment / mass);
  return QuasiStaticSpin(drive, loads, 1.0, 1.0).icr_expansion;
}

void CheckPhysicalDrive(const RobotModel& model, const DriveModel& drive, const DriveOverrides& o) {
  for (const WheelInfo& w : drive.wheels) {
    if (!(w.effort > 0.0))
      throw RobotError(model.WhereJoint(w.joint) + ": wheel joint has no effort limit (<limit effort=...>): " +
                       SetHint(o, "wheel_effort") + " (N m per wheel)");
    if (model.link(w.link).collisions.empty())
      throw RobotError(model.WhereLink(w.link) +
                       ": wheel link has no <collision> geometry, it cannot touch the ground: give it a <collision>");
  }
  const std::vector<RigidGroup> groups = GroupRigidLinks(model);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const RigidGroup& group = groups[g];
    const Eigen::Vector3d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(group.inertia).eigenvalues();
    const std::string moments = Num(eig(0)) + ", " + Num(eig(1)) + ", " + Num(eig(2)) + " kg m^2";
    if (g == 0) {
      if (!(group.mass > 0.0))
        throw RobotError(model.WhereLink(group.root_link) +
                         ": the base (this root link and the links fixed to it) has no mass: give one of them an "
                         "<inertial> with a mass > 0");
      if (!(eig(0) > 1e-12 * eig(2)))
        throw RobotError(model.WhereLink(group.root_link) + ": the base's principal moments are " + moments +
                         ": a free body needs three positive moments: check the <inertia> of its links");
      continue;
    }
    const Joint& joint = model.joint(group.joint);
    const std::string where = model.WhereLink(group.root_link) + ": moves on joint '" + joint.name + "' (line " +
                              std::to_string(joint.line) + ")";
    if (!(group.mass > 0.0))
      throw RobotError(where + " but has no mass: give it (or a link fixed to it) an <inertial> with a mass > 0");
    const double about_axis = joint.axis.dot(group.inertia * joint.axis);
    if (joint.type != JointType::kPrismatic && !(about_axis > 1e-12 * std::max(eig(2), 1e-300)))
      throw RobotError(where + " but has no moment of inertia about its axis (principal moments " + moments +
                       "): check the <inertia>");
  }
}

}  // namespace formation
