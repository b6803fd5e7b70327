// MuJoCo on the Bullet engine's benchmark scene (bullet_bench.cc's Grid(n)):
// N TurtleBot3 burgers on a square grid 1 m apart, each driving a circle at
// 0.1 m/s, 0.5 rad/s with wheel velocity servos, 1 kHz. The MuJoCo model is
// MJCF generated from the RobotModel the Bullet engine builds its bodies
// from (the shipped URDF, GroupRigidLinks, FindDrive with
// TurtleBot3DriveOverrides). Measured: MuJoCo's robot steps per second; its
// accuracy against the unicycle model; and, in one run, interleaved, the
// time of BulletEngine::Step() over mj_step on the same N. Results:
// BENCHMARKS.md, "MuJoCo on the same scene".
//
// FORMATION_BENCH_DUMP=DIR writes the one-robot MJCF (both wheel shapes) to
// DIR/burger_cylinder_wheels.xml and DIR/burger_sphere_wheels.xml.
#include <benchmark/benchmark.h>
#include <mujoco/mjxmacro.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "formation/core/format.h"
#include "formation/core/geometry.h"
#include "formation/engine/bullet_engine.h"
#include "formation/engine/kinematic_engine.h"
#include "formation/robots/shipped.h"
#include "formation/robots/urdf.h"
#include "grid_scene.h"

namespace formation {
namespace {

using bench::GridPoses;
using bench::Interleave;
using bench::kV;
using bench::kW;
using bench::SetRates;

constexpr double kDt = 1e-3;  // s

// The testbed's engine on bullet_bench.cc's scene.
std::unique_ptr<BulletEngine> Driving(int n) { return bench::Driving(bench::Grid(n)); }

// ---------------------------------------------------------------- MuJoCo settings

enum class WheelShape {
  kCylinder,  // the URDF's: MuJoCo's cylinder-plane contact is at the tread's edges (two points, or one)
  kSphere,    // a sphere of the wheel radius: one contact on the wheel's mid-plane, where the Bullet engine puts it
};

struct MuJoCoSettings {
  WheelShape wheels = WheelShape::kCylinder;
  // MuJoCo's fast settings: explicit (semi-implicit) Euler, sparse Jacobian.
  const char* integrator = "Euler";
  const char* jacobian = "sparse";
  const char* solver = "Newton";  // MuJoCo's default; CG and PGS: BM_MuJoCoVariant
  int iterations = 100;           // MuJoCo's default cap; Newton reaches the tolerance in about 2
  double tolerance = 1e-8;        // MuJoCo's default
  const char* cone = "pyramidal"; // MuJoCo's default
  // Contact impedance (solimp: dmin, dmax, width in m); MuJoCo's default.
  const char* impedance = "0.9 0.95 0.001";
  // Wheel armature, kg m^2 (the wheel's own inertia about its axle is
  // 2.1e-5): with it the explicit velocity servo is stable even with the
  // wheel off the ground, kv dt / (I + armature) = 0.83 < 1.
  double wheel_armature = 1e-4;
  double wheel_kv = 0.1;  // N m s/rad: servo torque = kv (target - speed), clipped at the effort limit
  // Contact time constant (solref[0]), s. MuJoCo's default 0.02 lets the
  // wheels sink 0.2-0.3 mm into the ground, the rolling radius shrinks by
  // half that and the burger drifts off its arc (BM_MuJoCoAccuracy); 0.004
  // is 4 steps (MuJoCo asks for at least 2).
  double contact_time_constant = 0.004;
  // One mjModel holds at most this many robots; a larger scene is several
  // models stepped in turn (the robots never touch, so the motion is the
  // same). MuJoCo 2.2 sizes every constraint array for njmax rows (efc_AR is
  // njmax^2 doubles) in one buffer whose size is an int (< 2 GiB): 1000
  // burgers (32 000 rows, a 25 GB mjData) do not fit in one model.
  int max_robots_per_model = 100;
};

MuJoCoSettings Settings(WheelShape wheels) {
  MuJoCoSettings s;
  s.wheels = wheels;
  return s;
}

const char* WheelLabel(WheelShape w) { return w == WheelShape::kCylinder ? "cylinder wheels" : "sphere wheels"; }

// ---------------------------------------------------------------- MJCF from the RobotModel

std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}
std::string Vec(const Eigen::Vector3d& v) { return Num(v.x()) + " " + Num(v.y()) + " " + Num(v.z()); }
std::string PoseAttributes(const Pose3& p) {  // MuJoCo's quaternion order: w x y z
  const Eigen::Quaterniond& q = p.rotation;
  return "pos=\"" + Vec(p.position) + "\" quat=\"" + Num(q.w()) + " " + Num(q.x()) + " " + Num(q.y()) + " " +
         Num(q.z()) + "\"";
}

// The burger as the Bullet engine builds it: model, drive, rigid groups and
// the part frictions of TurtleBot3RobotSpec.
struct Robot {
  BulletRobotSpec spec;
  DriveModel drive;
  std::vector<RigidGroup> groups;
  double lowest_z = 0.0;  // m, lowest point of the collision geometry in the root frame at rest
};

double LowestZ(const Geometry& g, const Pose3& pose, const std::string& where) {
  const Eigen::Matrix3d R = pose.R();
  switch (g.type) {
    case GeometryType::kBox:
      return pose.position.z() - 0.5 * (std::abs(R(2, 0)) * g.box_size.x() + std::abs(R(2, 1)) * g.box_size.y() +
                                        std::abs(R(2, 2)) * g.box_size.z());
    case GeometryType::kCylinder: {
      const double az = std::abs(R(2, 2));
      return pose.position.z() - 0.5 * g.length * az - g.radius * std::sqrt(std::max(0.0, 1.0 - az * az));
    }
    case GeometryType::kSphere: return pose.position.z() - g.radius;
    case GeometryType::kMesh: break;
  }
  throw std::runtime_error(where + ": mesh collision geometry is not converted to MJCF here");
}

Robot MakeRobot(const BulletRobotSpec& spec) {
  Robot r;
  r.spec = spec;
  r.drive = FindDrive(*r.spec.model, r.spec.drive);
    r.groups = GroupRigidLinks(*r.spec.model);
    r.lowest_z = std::numeric_limits<double>::infinity();
    const RobotModel& m = *r.spec.model;
    for (const RigidGroup& g : r.groups)
      for (int l : g.links)
        for (const Collision& c : m.link(l).collisions)
          r.lowest_z = std::min(r.lowest_z, LowestZ(c.geometry, m.rest_poses()[l] * c.origin, m.WhereLink(l)));
  return r;
}

const Robot& Burger() {
  static const Robot robot = MakeRobot(TurtleBot3RobotSpec("burger", {}));
  return robot;
}

// One robot: a body per rigid group (the base with caster and lidar welded
// on, free; each wheel on a hinge), each group's combined inertial, the
// URDF's collision boxes and cylinders. Robot geoms collide with the ground
// only (robots: contype 0, conaffinity 1; ground: contype 1, conaffinity 0).
// Frictions: wheels 1, the caster caster_friction, other parts
// chassis_friction; the ground's is 0, and MuJoCo takes the larger of two.
void AppendRobot(std::ostringstream& xml, const Robot& r, const std::string& name, const Pose2& axle_pose,
                 const MuJoCoSettings& s) {
  const RobotModel& m = *r.spec.model;
  std::vector<double> friction(m.links().size(), r.spec.chassis_friction);
  std::vector<char> is_wheel(m.links().size(), 0);
  for (int c : r.drive.casters) friction[c] = r.spec.caster_friction;
  for (const WheelInfo& w : r.drive.wheels) friction[w.link] = 1.0, is_wheel[w.link] = 1;

  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(axle_pose.theta, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d axle(r.drive.axle_centre.x(), r.drive.axle_centre.y(), 0.0);
  const Pose3 root{Eigen::Vector3d(axle_pose.x, axle_pose.y, -r.lowest_z) - yaw * axle, yaw};

  std::function<void(int, const Pose3&, int)> body = [&](int gi, const Pose3& frame, int depth) {
    const RigidGroup& g = r.groups[gi];
    const std::string indent(2 * depth + 4, ' ');
    xml << indent << "<body name=\"" << (gi == 0 ? name : name + "_" + m.link(g.root_link).name) << "\" "
        << PoseAttributes(frame) << ">\n";
    if (gi == 0) {
      xml << indent << "  <freejoint name=\"" << name << "\"/>\n";
    } else {
      const Joint& j = m.joint(g.joint);
      if (j.type != JointType::kRevolute && j.type != JointType::kContinuous && j.type != JointType::kPrismatic)
        throw std::runtime_error(m.WhereJoint(g.joint) + ": " + std::string(ToString(j.type)) +
                                 " joints are not converted to MJCF here");
      xml << indent << "  <joint name=\"" << name << "_" << j.name << "\" type=\""
          << (j.type == JointType::kPrismatic ? "slide" : "hinge") << "\" axis=\"" << Vec(j.axis) << "\"";
      if (is_wheel[g.root_link]) xml << " armature=\"" << Num(s.wheel_armature) << "\"";
      if (j.damping > 0.0) xml << " damping=\"" << Num(j.damping) << "\"";
      if (j.friction > 0.0) xml << " frictionloss=\"" << Num(j.friction) << "\"";
      if (j.has_position_limits) xml << " limited=\"true\" range=\"" << Num(j.lower) << " " << Num(j.upper) << "\"";
      xml << "/>\n";
    }
    const Eigen::Matrix3d& I = g.inertia;  // about the centre of mass, group axes
    xml << indent << "  <inertial pos=\"" << Vec(g.com) << "\" mass=\"" << Num(g.mass) << "\" fullinertia=\""
        << Num(I(0, 0)) << " " << Num(I(1, 1)) << " " << Num(I(2, 2)) << " " << Num(I(0, 1)) << " " << Num(I(0, 2))
        << " " << Num(I(1, 2)) << "\"/>\n";
    for (std::size_t k = 0; k < g.links.size(); ++k) {
      const int l = g.links[k];
      for (const Collision& c : m.link(l).collisions) {
        const Geometry& geo = c.geometry;
        xml << indent << "  <geom " << PoseAttributes(g.link_poses[k] * c.origin);
        if (geo.type == GeometryType::kBox) {
          xml << " type=\"box\" size=\"" << Vec(geo.box_size / 2) << "\"";
        } else if (geo.type == GeometryType::kCylinder && !(is_wheel[l] && s.wheels == WheelShape::kSphere)) {
          xml << " type=\"cylinder\" size=\"" << Num(geo.radius) << " " << Num(geo.length / 2) << "\"";
        } else if (geo.type == GeometryType::kCylinder || geo.type == GeometryType::kSphere) {
          xml << " type=\"sphere\" size=\"" << Num(geo.radius) << "\"";
        } else {
          throw std::runtime_error(m.WhereLink(l) + ": mesh collision geometry is not converted to MJCF here");
        }
        xml << " friction=\"" << Num(friction[l]) << " 0 0\"/>\n";
      }
    }
    for (int child = gi + 1; child < static_cast<int>(r.groups.size()); ++child) {
      if (r.groups[child].parent_group != gi) continue;
      const Joint& j = m.joint(r.groups[child].joint);
      Pose3 parent_link;  // the joint's parent link in this group's frame
      for (std::size_t k = 0; k < g.links.size(); ++k)
        if (g.links[k] == j.parent_link) parent_link = g.link_poses[k];
      body(child, parent_link * j.origin, depth + 1);
    }
    xml << indent << "</body>\n";
  };
  body(0, root, 0);
}

// Contacts one robot can have with the ground: per wheel 2 (cylinder: the
// tread's two edges) or 1 (sphere), the caster box 4 (its corners).
int MaxContactsPerRobot(const Robot& r, const MuJoCoSettings& s) {
  return (s.wheels == WheelShape::kCylinder ? 2 : 1) * static_cast<int>(r.drive.wheels.size()) + 4;
}

// mjModel sizes for n robots: room for every contact and constraint row
// (condim 3: 4 rows a contact with pyramidal cones, 3 elliptic), and a stack
// of 3 nv njmax (Newton and CG use up to 2 nv njmax: measured maxuse_stack
// 3.2 M at 100 robots) or 5 nv njmax for PGS.
struct Sizes {
  int nconmax = 0, njmax = 0, nstack = 0;
};
Sizes SizesFor(int n, const MuJoCoSettings& s, const Robot& r = Burger()) {
  const double nv = n * (6.0 + static_cast<double>(r.groups.size()) - 1.0);
  Sizes z;
  z.nconmax = MaxContactsPerRobot(r, s) * n;
  z.njmax = z.nconmax * (std::strcmp(s.cone, "pyramidal") == 0 ? 4 : 3);
  const double nstack = (std::strcmp(s.solver, "PGS") == 0 ? 5 : 3) * nv * z.njmax + 100000;
  z.nstack = static_cast<int>(std::min(nstack, 2e9));
  return z;
}

// The scene: a ground plane, the robots at `poses` and their wheel servos.
std::string SceneXml(const std::vector<Pose2>& poses, const MuJoCoSettings& s, const Sizes& z,
                     const Robot& r = Burger()) {
  const RobotModel& m = *r.spec.model;
  const int n = static_cast<int>(poses.size());
  std::ostringstream xml;
  xml << "<mujoco model=\"burgers\">\n"
      << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
      << "  <option timestep=\"" << Num(kDt) << "\" gravity=\"0 0 " << Num(-BulletWorldSpec{}.gravity)
      << "\" integrator=\"" << s.integrator << "\" jacobian=\"" << s.jacobian << "\" solver=\"" << s.solver
      << "\" iterations=\"" << s.iterations << "\" tolerance=\"" << Num(s.tolerance) << "\" cone=\"" << s.cone
      << "\"/>\n"
      << "  <size njmax=\"" << z.njmax << "\" nconmax=\"" << z.nconmax << "\" nstack=\"" << z.nstack << "\"/>\n"
      << "  <default><geom contype=\"0\" conaffinity=\"1\" condim=\"3\" solref=\"" << Num(s.contact_time_constant)
      << " 1\" solimp=\"" << s.impedance << "\"/></default>\n"
      << "  <worldbody>\n"
      << "    <geom name=\"ground\" type=\"plane\" size=\"0 0 1\" contype=\"1\" conaffinity=\"0\" friction=\"0 0 0\"/>\n";
  for (int i = 0; i < n; ++i) AppendRobot(xml, r, "r" + std::to_string(i), poses[i], s);
  xml << "  </worldbody>\n  <actuator>\n";
  for (int i = 0; i < n; ++i)
    for (const WheelInfo& w : r.drive.wheels)
      xml << "    <velocity joint=\"r" << i << "_" << m.joint(w.joint).name << "\" kv=\"" << Num(s.wheel_kv)
          << "\" forcelimited=\"true\" forcerange=\"" << Num(-w.effort) << " " << Num(w.effort) << "\"/>\n";
  xml << "  </actuator>\n</mujoco>\n";
  return xml.str();
}

// Loads MJCF text through MuJoCo's virtual file system.
mjModel* LoadFromString(const std::string& xml) {
  auto vfs = std::make_unique<mjVFS>();  // ~2 MB
  mj_defaultVFS(vfs.get());
  const char* file = "burgers.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("mj_makeEmptyFileVFS failed");
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), file)], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML(file, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (!m) throw std::runtime_error(std::string("mj_loadXML: ") + error);
  return m;
}

// Bytes of the mjData MuJoCo 2.2 allocates for `m`.
double DataBytes(const mjModel* m) {
  double bytes = static_cast<double>(m->nstack) * sizeof(mjtNum);
  MJDATA_POINTERS_PREAMBLE(m)
#define X(type, name, nr, nc) bytes += static_cast<double>(sizeof(type)) * (m->nr) * (nc);
  MJDATA_POINTERS
#undef X
  return bytes;
}

// ---------------------------------------------------------------- the MuJoCo scene

class MuJoCoScene {
 public:
  // Robots with their axle centres at `poses`, rolling at (v0, w0), servos
  // set to (v0, w0). Throws std::runtime_error when MuJoCo cannot load it.
  MuJoCoScene(const std::vector<Pose2>& poses, const MuJoCoSettings& s, double v0 = 0.0, double w0 = 0.0,
              const Robot& robot = Burger())
      : robot_(robot) {
    const int n = static_cast<int>(poses.size());
    try {
      for (int first = 0; first < n; first += s.max_robots_per_model) {
        const int count = std::min(s.max_robots_per_model, n - first);
        const std::vector<Pose2> part(poses.begin() + first, poses.begin() + first + count);
        parts_.push_back({LoadFromString(SceneXml(part, s, SizesFor(count, s, robot_), robot_)), nullptr, {}});
        parts_.back().data = mj_makeData(parts_.back().model);
        if (!parts_.back().data) throw std::runtime_error("mj_makeData failed");
        for (int i = 0; i < count; ++i) {
          Place(parts_.back(), i, part[i], v0, w0);
          robots_.push_back({static_cast<int>(parts_.size()) - 1, i});
        }
      }
    } catch (...) {
      Free();
      throw;
    }
    for (int i = 0; i < n; ++i) Command(i, v0, w0);
  }
  ~MuJoCoScene() { Free(); }
  MuJoCoScene(const MuJoCoScene&) = delete;
  MuJoCoScene& operator=(const MuJoCoScene&) = delete;

  // Wheel speed targets for (v, w): w_wheel = (v -+ w chi track / 2) / r
  // (the drive model's, DriveModel::RimSpeed).
  void Command(int robot, double v, double w) {
    const auto [part, i] = robots_[robot];
    const int nw = static_cast<int>(robot_.drive.wheels.size());
    for (int k = 0; k < nw; ++k) parts_[part].data->ctrl[i * nw + k] = WheelRate(k, v, w);
  }
  void Step() {
    for (Part& p : parts_) mj_step(p.model, p.data);
  }
  double time() const { return parts_.front().data->time; }
  int num_robots() const { return static_cast<int>(robots_.size()); }
  int num_models() const { return static_cast<int>(parts_.size()); }
  // The axle centre on the ground plane, and the heading of the base's x axis.
  Pose2 AxlePose(int robot) const {
    const auto [part, i] = robots_[robot];
    const mjData* d = parts_[part].data;
    const int b = parts_[part].base[i];
    const Eigen::Map<const Eigen::Vector3d> p(d->xpos + 3 * b);
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->xmat + 9 * b);
    const Eigen::Vector3d a = p + R * robot_.drive.axle_centre;
    return {a.x(), a.y(), std::atan2(R(1, 0), R(0, 0))};
  }
  // Each wheel's rim speed, m/s, positive forward (joint speed x radius).
  std::vector<double> RimSpeeds(int robot) const {
    const auto [part, i] = robots_[robot];
    const Part& p = parts_[part];
    std::vector<double> rims;
    for (const WheelInfo& w : robot_.drive.wheels) {
      const std::string joint = "r" + std::to_string(i) + "_" + robot_.spec.model->joint(w.joint).name;
      rims.push_back(w.forward_sign * w.radius * p.data->qvel[p.model->jnt_dofadr[mj_name2id(p.model, mjOBJ_JOINT, joint.c_str())]]);
    }
    return rims;
  }
  // The ground's normal force on each wheel, N (its contacts' sum).
  std::vector<double> WheelLoads(int robot) const {
    const auto [part, i] = robots_[robot];
    const Part& p = parts_[part];
    std::vector<double> loads;
    for (const WheelInfo& w : robot_.drive.wheels) {
      const std::string body = "r" + std::to_string(i) + "_" + robot_.spec.model->link(w.link).name;
      const int id = mj_name2id(p.model, mjOBJ_BODY, body.c_str());
      double load = 0.0;
      for (int c = 0; c < p.data->ncon; ++c) {
        const mjContact& contact = p.data->contact[c];
        if (p.model->geom_bodyid[contact.geom1] != id && p.model->geom_bodyid[contact.geom2] != id) continue;
        mjtNum f[6];
        mj_contactForce(p.model, p.data, c, f);
        load += f[0];
      }
      loads.push_back(load);
    }
    return loads;
  }
  // Solver iterations of the last step, summed over the models.
  int SolverIterations() const {
    int it = 0;
    for (const Part& p : parts_) it += p.data->solver_iter;
    return it;
  }
  int Contacts() const {
    int c = 0;
    for (const Part& p : parts_) c += p.data->ncon;
    return c;
  }
  // A warning MuJoCo raised (a full contact or constraint list, a bad
  // number, a stack near its end), or "".
  std::string Warnings() const {
    static const std::pair<int, const char*> kChecked[] = {
        {mjWARN_CONTACTFULL, "contact list full"}, {mjWARN_CNSTRFULL, "constraint list full"},
        {mjWARN_BADQPOS, "bad qpos"},              {mjWARN_BADQVEL, "bad qvel"},
        {mjWARN_BADQACC, "bad qacc"},              {mjWARN_BADCTRL, "bad ctrl"}};
    for (const Part& p : parts_) {
      for (const auto& [w, what] : kChecked)
        if (p.data->warning[w].number > 0) return std::string("MuJoCo: ") + what;
      if (p.data->maxuse_stack > 0.9 * p.data->nstack) return "MuJoCo: stack 90 % used";
    }
    return "";
  }

 private:
  struct Part {
    mjModel* model = nullptr;
    mjData* data = nullptr;
    std::vector<int> base;  // body id of each robot's base
  };

  void Free() {
    for (Part& p : parts_) {
      if (p.data) mj_deleteData(p.data);
      mj_deleteModel(p.model);
    }
    parts_.clear();
  }
  void Place(Part& p, int i, const Pose2& pose, double v0, double w0) {
    const std::string name = "r" + std::to_string(i);
    const int b = mj_name2id(p.model, mjOBJ_BODY, name.c_str());
    p.base.push_back(b);
    const int dof = p.model->jnt_dofadr[p.model->body_jntadr[b]];
    // Free joint: the body origin's linear velocity in the world frame, the
    // angular velocity in the body frame (here the yaw rate on z).
    const DriveModel& d = robot_.drive;
    const Eigen::Quaterniond yaw(Eigen::AngleAxisd(pose.theta, Eigen::Vector3d::UnitZ()));
    const Eigen::Vector3d to_origin = -(yaw * Eigen::Vector3d(d.axle_centre.x(), d.axle_centre.y(), 0.0));
    const Eigen::Vector3d v = yaw * Eigen::Vector3d(v0, 0, 0) + Eigen::Vector3d(0, 0, w0).cross(to_origin);
    for (int k = 0; k < 3; ++k) p.data->qvel[dof + k] = v[k];
    p.data->qvel[dof + 5] = w0;
    for (std::size_t k = 0; k < d.wheels.size(); ++k) {
      const std::string joint = name + "_" + robot_.spec.model->joint(d.wheels[k].joint).name;
      p.data->qvel[p.model->jnt_dofadr[mj_name2id(p.model, mjOBJ_JOINT, joint.c_str())]] = WheelRate(k, v0, w0);
    }
  }
  double WheelRate(std::size_t k, double v, double w) const {
    const WheelInfo& wi = robot_.drive.wheels[k];
    return wi.forward_sign * robot_.drive.RimSpeed(wi, v, w) / wi.radius;
  }

  const Robot& robot_;
  std::vector<Part> parts_;
  std::vector<std::pair<int, int>> robots_;  // (part, index in the part)
};

std::unique_ptr<MuJoCoScene> DrivingScene(int n, const MuJoCoSettings& s) {
  auto scene = std::make_unique<MuJoCoScene>(GridPoses(n), s);
  for (int i = 0; i < n; ++i) scene->Command(i, kV, kW);
  return scene;
}

// "" when robots 0 and n - 1 of a fresh scene, driven from rest for 2 s,
// have gone about 0.2 m along their arcs: within 0.03 m of the arc's point
// at 2 s and 0.15 rad of its heading (1 rad). Checked once per scene size
// and wheel shape.
std::string CheckDrivesCircle(int n, const MuJoCoSettings& s) {
  static std::map<std::pair<int, int>, std::string> checked;
  const std::pair<int, int> key{n, static_cast<int>(s.wheels)};
  if (auto it = checked.find(key); it != checked.end()) return it->second;
  const std::unique_ptr<MuJoCoScene> scene = DrivingScene(n, s);
  for (int k = 0; k < 2000; ++k) scene->Step();
  std::string error = scene->Warnings();
  const std::vector<Pose2> start = GridPoses(n);
  for (int i : {0, n - 1}) {
    const Pose2 ref = IntegrateUnicycle(start[i], kV, kW, 2.0);
    const Pose2 p = scene->AxlePose(i);
    const double off = std::hypot(p.x - ref.x, p.y - ref.y);
    if (error.empty() && (off > 0.03 || std::abs(WrapAngle(p.theta - ref.theta)) > 0.15)) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "robot %d does not drive its circle: after 2 s %.3f m off the arc, heading %.3f rad "
                    "(expected %.3f)",
                    i, off, p.theta, ref.theta);
      error = buf;
    }
  }
  return checked[key] = error;
}

// ---------------------------------------------------------------- benchmarks

// The settings of a benchmark with args (n, wheel shape: 0 cylinder, 1
// sphere), its label set; nullopt (the benchmark skipped with the reason)
// if MuJoCo's burger does not drive its circle with them.
std::optional<MuJoCoSettings> CheckedSettings(benchmark::State& state) {
  const MuJoCoSettings s = Settings(static_cast<WheelShape>(state.range(1)));
  state.SetLabel(WheelLabel(s.wheels));
  if (const std::string e = CheckDrivesCircle(static_cast<int>(state.range(0)), s); !e.empty()) {
    state.SkipWithError(e.c_str());
    return std::nullopt;
  }
  return s;
}

// One iteration: mj_step of every model of the n-robot scene (one model up
// to 100 robots). Args: n, wheel shape (0 cylinder, 1 sphere).
void BM_MuJoCoStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::optional<MuJoCoSettings> checked = CheckedSettings(state);
  if (!checked) return;
  const MuJoCoSettings& s = *checked;
  const std::unique_ptr<MuJoCoScene> scene = DrivingScene(n, s);
  for (int k = 0; k < 200; ++k) scene->Step();  // settle, reach speed
  double iterations = 0.0, contacts = 0.0;
  for (auto _ : state) {
    scene->Step();
    iterations += scene->SolverIterations();
    contacts += scene->Contacts();
  }
  if (const std::string e = scene->Warnings(); !e.empty()) state.SkipWithError(e.c_str());
  SetRates(state, n, kDt);
  const double steps = static_cast<double>(state.iterations()) * scene->num_models();
  state.counters["solver_iterations"] = iterations / steps;  // per model and step
  state.counters["contacts_per_robot"] = contacts / static_cast<double>(state.iterations()) / n;
  state.counters["models"] = scene->num_models();
}
BENCHMARK(BM_MuJoCoStep)
    ->ArgsProduct({{1, 10, 100, 1000}, {0, 1}})
    ->Repetitions(5)->ReportAggregatesOnly(true);

// Why BM_MuJoCoStep/1000 uses several models: 1000 burgers in one mjModel
// fail to load; the message gives the mjData size it would take (MuJoCo 2.2
// counts its buffer in an int: at most 2 GiB).
void BM_MuJoCoOneModel(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  MuJoCoSettings s;
  s.max_robots_per_model = n;
  // The size, from the same model loaded with room for a few rows only.
  Sizes small = SizesFor(1, s);
  small.nstack = -1;  // MuJoCo's own choice, enough for the compiler
  mjModel* m = LoadFromString(SceneXml(GridPoses(n), s, small));
  const Sizes full = SizesFor(n, s);
  m->njmax = full.njmax;
  m->nconmax = full.nconmax;
  m->nstack = full.nstack;
  char size[160];
  std::snprintf(size, sizeof size, " (one model of %d burgers, njmax %d: mjData %.1f GB)", n, full.njmax,
                DataBytes(m) / 1e9);
  mj_deleteModel(m);
  for (auto _ : state) {
    try {
      MuJoCoScene scene(GridPoses(n), s);
    } catch (const std::exception& e) {
      state.SkipWithError((e.what() + std::string(size)).c_str());
    }
  }
}
BENCHMARK(BM_MuJoCoOneModel)->Arg(1000)->Iterations(1)->Unit(benchmark::kMillisecond);

// The ratio in one run: blocks of steps (~20 ms) alternate between the
// testbed's BulletEngine (bullet_bench.cc's Driving(Grid(n))) and the MuJoCo
// scene of the same n, so machine noise hits both alike. Reported time is
// the engine's; engine_over_mujoco is the median over blocks of engine time
// / MuJoCo time (below 1: the engine is faster), _total the ratio of the
// totals. Args: n, MuJoCo's wheel shape (0 cylinder, 1 sphere).
void BM_EngineOverMuJoCo(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::optional<MuJoCoSettings> checked = CheckedSettings(state);
  if (!checked) return;
  const MuJoCoSettings& s = *checked;
  const int block = std::max(2, 2000 / n);
  auto e = Driving(n);
  const std::unique_ptr<MuJoCoScene> mj = DrivingScene(n, s);
  for (int k = 0; k < 200; ++k) {
    e->Step();
    mj->Step();
  }
  const bench::Interleaved t = Interleave(state, block, [&] { e->Step(); }, [&] { mj->Step(); });
  if (const std::string w = mj->Warnings(); !w.empty()) state.SkipWithError(w.c_str());
  if (!std::isfinite(e->State(0).pose.x)) state.SkipWithError("engine: non-finite pose");
  bench::SetInterleaved(state, t, block, n, "engine_over_mujoco", "engine", "mujoco");
}
BENCHMARK(BM_EngineOverMuJoCo)
    ->ArgsProduct({{1, 10, 100, 1000}, {0, 1}})
    ->UseManualTime()->MinTime(1.0)->Repetitions(5)->ReportAggregatesOnly(true);

// Accuracy against the unicycle model, as BM_UnicycleAccuracy in
// bullet_bench.cc: one burger rolling at (0.2 m/s, 0.5 rad/s) from the
// start, 10 s; maximum error of the axle-centre pose from the exact arc.
struct Variant {
  const char* label;
  std::function<void(MuJoCoSettings&)> change;
};
const std::vector<Variant>& AccuracyVariants() {
  static const std::vector<Variant> v = {
      {"cylinder wheels", [](MuJoCoSettings&) {}},
      {"sphere wheels", [](MuJoCoSettings& s) { s.wheels = WheelShape::kSphere; }},
      {"cylinder wheels, contact time constant 0.02 (default)",
       [](MuJoCoSettings& s) { s.contact_time_constant = 0.02; }},
      {"sphere wheels, contact time constant 0.02 (default)",
       [](MuJoCoSettings& s) { s.wheels = WheelShape::kSphere, s.contact_time_constant = 0.02; }},
      {"cylinder wheels, kv 0.5", [](MuJoCoSettings& s) { s.wheel_kv = 0.5; }},
      {"sphere wheels, kv 0.2", [](MuJoCoSettings& s) { s.wheels = WheelShape::kSphere, s.wheel_kv = 0.2; }},
      {"sphere wheels, CG", [](MuJoCoSettings& s) { s.wheels = WheelShape::kSphere, s.solver = "CG"; }},
      {"sphere wheels, PGS", [](MuJoCoSettings& s) { s.wheels = WheelShape::kSphere, s.solver = "PGS"; }},
      {"sphere wheels, CG 5 iterations",
       [](MuJoCoSettings& s) { s.wheels = WheelShape::kSphere, s.solver = "CG", s.iterations = 5; }},
      {"sphere wheels, PGS 10 iterations",
       [](MuJoCoSettings& s) { s.wheels = WheelShape::kSphere, s.solver = "PGS", s.iterations = 10; }},
      {"sphere wheels, Newton 1 iteration",
       [](MuJoCoSettings& s) { s.wheels = WheelShape::kSphere, s.iterations = 1; }},
  };
  return v;
}

constexpr int kModelsOf10 = 100;  // BM_MuJoCoVariant: sphere wheels, at most 10 robots per model

MuJoCoSettings VariantSettings(int i) {
  MuJoCoSettings s;
  AccuracyVariants()[i].change(s);
  return s;
}

void BM_MuJoCoAccuracy(benchmark::State& state) {
  const int variant = static_cast<int>(state.range(0));
  const MuJoCoSettings s = VariantSettings(variant);
  state.SetLabel(AccuracyVariants()[variant].label);
  bench::ArcError err;
  std::string warnings;
  for (auto _ : state) {
    MuJoCoScene scene({Pose2{}}, s, 0.2, 0.5);
    err = bench::ArcErrors([&] { scene.Step(); }, [&] { return scene.AxlePose(0); }, 0.2, 0.5, kDt, 10000);
    warnings = scene.Warnings();
  }
  if (!warnings.empty()) state.SkipWithError(warnings.c_str());
  state.counters["max_position_error_mm"] = err.position * 1e3;
  state.counters["max_heading_error_mrad"] = err.heading * 1e3;
  state.counters["steps_per_s"] = benchmark::Counter(10000.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MuJoCoAccuracy)
    ->DenseRange(0, static_cast<int>(AccuracyVariants().size()) - 1)
    ->Unit(benchmark::kMillisecond)->Iterations(1);

// The testbed's engine on the same test, at its default settings.
void BM_EngineAccuracy(benchmark::State& state) {
  bench::ArcError err;
  BulletWorldSpec spec;
  for (auto _ : state) {
    BulletRobotSpec r = TurtleBot3RobotSpec("r", {});
    r.body.v0 = 0.2;
    r.body.w0 = 0.5;
    spec.robots = {r};
    BulletEngine e(spec);
    e.ApplyCommand(0, {Command::Mode::kVelocity, 0.2, 0.5});
    err = bench::ArcErrors([&] { e.Step(); }, [&] { return e.State(0).pose; }, 0.2, 0.5, kDt, 10000);
  }
  state.counters["max_position_error_mm"] = err.position * 1e3;
  state.counters["max_heading_error_mrad"] = err.heading * 1e3;
  state.counters["solver_iterations"] = spec.solver_iterations;
  state.counters["steps_per_s"] = benchmark::Counter(10000.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EngineAccuracy)->Unit(benchmark::kMillisecond)->Iterations(1);

// Other MuJoCo settings against the default (sphere wheels, Newton), in one
// run as BM_EngineOverMuJoCo does: blocks alternate between the two scenes.
// variant_over_default is the median over blocks of the variant's time / the
// default's. Args: variant (index into AccuracyVariants), n.
void BM_MuJoCoVariant(benchmark::State& state) {
  const int variant = static_cast<int>(state.range(0));
  const int n = static_cast<int>(state.range(1));
  MuJoCoSettings s = Settings(WheelShape::kSphere);
  if (variant == kModelsOf10) {
    s.max_robots_per_model = 10;
  } else {
    s = VariantSettings(variant);
  }
  state.SetLabel(variant == kModelsOf10 ? "sphere wheels, models of 10 robots" : AccuracyVariants()[variant].label);
  const std::unique_ptr<MuJoCoScene> base = DrivingScene(n, Settings(WheelShape::kSphere));
  const std::unique_ptr<MuJoCoScene> other = DrivingScene(n, s);
  for (int k = 0; k < 200; ++k) {
    base->Step();
    other->Step();
  }
  const int block = std::max(2, 2000 / n);
  double iterations = 0.0;
  const bench::Interleaved t = Interleave(
      state, block,
      [&] {
        other->Step();
        iterations += other->SolverIterations();
      },
      [&] { base->Step(); });
  for (const MuJoCoScene* sc : {base.get(), other.get()})
    if (const std::string e = sc->Warnings(); !e.empty()) state.SkipWithError(e.c_str());
  const double steps = static_cast<double>(state.iterations()) * block * n;
  state.counters["variant_over_default"] = t.median_ratio;
  state.counters["variant_robot_steps_per_s"] = steps / t.a_seconds;
  state.counters["default_robot_steps_per_s"] = steps / t.b_seconds;
  state.counters["solver_iterations"] = iterations / (static_cast<double>(state.iterations()) * block) / other->num_models();
  state.counters["robots"] = n;
}
BENCHMARK(BM_MuJoCoVariant)
    ->ArgsProduct({{6, 7, 8, 9, kModelsOf10}, {100}})
    ->Args({kModelsOf10, 1000})
    ->UseManualTime()->MinTime(1.0)->Repetitions(3)->ReportAggregatesOnly(true);

// ---------------------------------------------------------------- skid steer

// A skid steer turning, on three models of the same robot
// (robots/skid_steer, from its URDF), with the same wheel speed targets (the
// drive's ICR model, DriveModel::RimSpeed) on mu = 1: the testbed's engine
// on rigid ground and on a compliant one (contact springs of 1e5 N/m), and
// MuJoCo with elliptic friction cones (condim 3: the Coulomb disc), sphere
// wheels (one contact on each wheel's mid-plane, where the engine has it),
// the implicit integrator and stiff wheel servos (kv 50 N m s/rad: a speed
// error of 0.025 rad/s at the 1.2 N m the turn takes). MuJoCo's contact
// impedance starts at 0 at zero penetration (solimp 0 0.95 0.001): with its
// default (0.9 at once) its convex contact model lifts sliding wheels off
// the ground (the optimiser buys friction with normal force) and the robot
// hops along, every wheel out of contact most of the time, turning at a
// third of the rate; a small impratio stops the hopping but leaves the
// friction far inside the cone, a creep law. Each from rest for 3 s, then
// over 2 s: the turn rate w, the turning radius v / w, chi = (v_r - v_l) /
// (w track) from the measured rim speeds, MuJoCo's wheel loads, and the
// quasi-static Coulomb model's chi (QuasiStaticSpin) for the static loads
// (the drive's estimate) and for MuJoCo's. Args: robot (0: 4 wheels, 1: 6
// wheels), command (0: in place at 1 rad/s, 1: 0.4 m/s and 0.5 rad/s, 2:
// 0.3 m/s and -1 rad/s).
const Robot& SkidSteer(int wheels) {
  static const auto make = [](const char* file) {
    BulletRobotSpec spec;
    spec.body.name = "skid";
    spec.body.limits.v_max = spec.body.limits.w_max = 10.0;
    UrdfOptions o;
    o.load_visual_meshes = false;
    spec.model = LoadRobotModel(ShippedRobotsDir() + "/skid_steer/urdf/" + file, o);
    return MakeRobot(spec);
  };
  static const Robot four = make("skid_steer_4wd.urdf"), six = make("skid_steer_6wd.urdf");
  return wheels == 4 ? four : six;
}

struct TurnMeasure {
  double w = 0.0, v = 0.0, chi = 0.0;
};

// Mean turn rate and speed of the axle centre (finite differences of its
// pose) and chi from the mean rim speeds, over the last `window` of `steps`.
template <class Step, class Pose, class Rims>
TurnMeasure MeasureTurn(const DriveModel& d, Step&& step, Pose&& pose, Rims&& rims, int steps, int window) {
  TurnMeasure m;
  Pose2 last = pose();
  double left = 0.0, right = 0.0;
  for (int k = 0; k < steps; ++k) {
    step();
    const Pose2 p = pose();
    if (k >= steps - window) {
      m.w += WrapAngle(p.theta - last.theta) / kDt / window;
      m.v += ((p.x - last.x) * std::cos(p.theta) + (p.y - last.y) * std::sin(p.theta)) / kDt / window;
      const std::vector<double> r = rims();
      for (std::size_t i = 0; i < r.size(); ++i)
        (d.wheels[i].side == WheelSide::kLeft ? left : right) +=
            r[i] / window / d.num_wheels(d.wheels[i].side);
    }
    last = p;
  }
  m.chi = (right - left) / (m.w * d.track);
  return m;
}

void BM_SkidSteerTurn(benchmark::State& state) {
  const Robot& robot = SkidSteer(state.range(0) == 0 ? 4 : 6);
  static const std::pair<double, double> kCommands[] = {{0.0, 1.0}, {0.4, 0.5}, {0.3, -1.0}};
  const auto [v, w] = kCommands[state.range(1)];
  const DriveModel& d = robot.drive;
  constexpr int kSteps = 5000, kWindow = 2000;
  auto bullet = [&](double stiffness) {
    BulletWorldSpec spec;
    spec.ground.surface.contact_stiffness = stiffness;
    spec.ground.surface.contact_damping = stiffness > 0.0 ? 1e3 : 0.0;
    spec.robots = {robot.spec};
    BulletEngine e(spec);
    e.ApplyCommand(0, {Command::Mode::kVelocity, v, w});
    return MeasureTurn(
        d, [&] { e.Step(); }, [&] { return e.State(0).pose; },
        [&] {
          std::vector<double> r;
          for (const WheelSlip& s : e.Slips(0)) r.push_back(s.rim_speed);
          return r;
        },
        kSteps, kWindow);
  };
  TurnMeasure rigid, soft, mj;
  std::vector<double> mj_loads;  // MuJoCo's mean wheel loads over the window
  double airborne = 0.0;         // the fraction of wheel-steps without contact in it
  std::string warnings;
  for (auto _ : state) {
    rigid = bullet(0.0);
    soft = bullet(1e5);
    MuJoCoSettings s = Settings(WheelShape::kSphere);
    s.cone = "elliptic";
    s.integrator = "implicit";
    s.wheel_kv = 50.0;
    s.impedance = "0 0.95 0.001";
    MuJoCoScene scene({Pose2{}}, s, 0.0, 0.0, robot);
    scene.Command(0, v, w);
    mj_loads.assign(d.wheels.size(), 0.0);
    airborne = 0.0;
    int k = 0;
    mj = MeasureTurn(
        d,
        [&] {
          scene.Step();
          if (++k <= kSteps - kWindow) return;
          const std::vector<double> l = scene.WheelLoads(0);
          for (std::size_t i = 0; i < l.size(); ++i) mj_loads[i] += l[i] / kWindow;
          for (double load : l) airborne += load > 0.0 ? 0.0 : 1.0 / (kWindow * l.size());
        },
        [&] { return scene.AxlePose(0); }, [&] { return scene.RimSpeeds(0); }, kSteps, kWindow);
    warnings = scene.Warnings();
  }
  if (!warnings.empty()) state.SkipWithError(warnings.c_str());
  const std::vector<double> loads = StaticWheelLoads(d, 9.81 * robot.spec.model->total_mass(), Eigen::Vector3d::Zero());
  state.counters["model_chi"] = QuasiStaticSpin(d, loads, 1.0, 1.0).icr_expansion;
  state.counters["model_chi_mujoco_loads"] = QuasiStaticSpin(d, mj_loads, 1.0, 1.0).icr_expansion;
  double low = mj_loads.empty() ? 0.0 : mj_loads[0], high = low;
  for (double l : mj_loads) low = std::min(low, l), high = std::max(high, l);
  state.counters["mujoco_wheels_off_ground"] = airborne;
  state.counters["mujoco_load_min"] = low;
  state.counters["mujoco_load_max"] = high;
  state.counters["commanded_w"] = w;
  state.counters["commanded_radius"] = v / w;
  for (const auto& [name, m] : {std::pair{"engine", rigid}, std::pair{"engine_compliant", soft}, std::pair{"mujoco", mj}}) {
    state.counters[std::string(name) + "_w"] = m.w;
    state.counters[std::string(name) + "_radius"] = m.v / m.w;
    state.counters[std::string(name) + "_chi"] = m.chi;
  }
  state.SetLabel(std::to_string(d.wheels.size()) + " wheels, (" + FormatNumber(v) + " m/s, " + FormatNumber(w) +
                 " rad/s)");
}
BENCHMARK(BM_SkidSteerTurn)->ArgsProduct({{0, 1}, {0, 1, 2}})->Unit(benchmark::kMillisecond)->Iterations(1);

void DumpMjcf() {
  const char* dir = std::getenv("FORMATION_BENCH_DUMP");
  if (!dir || !*dir) return;
  std::filesystem::create_directories(dir);
  for (WheelShape w : {WheelShape::kCylinder, WheelShape::kSphere}) {
    const MuJoCoSettings s = Settings(w);
    std::ofstream out(std::filesystem::path(dir) /
                      (w == WheelShape::kCylinder ? "burger_cylinder_wheels.xml" : "burger_sphere_wheels.xml"));
    out << SceneXml({Pose2{}}, s, SizesFor(1, s));
  }
}

}  // namespace
}  // namespace formation

int main(int argc, char** argv) {
  benchmark::AddCustomContext("mujoco", mj_versionString());
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  formation::DumpMjcf();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
