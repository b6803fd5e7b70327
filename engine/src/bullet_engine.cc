#include "formation/engine/bullet_engine.h"

#include <cmath>
#include <map>
#include <mutex>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>

#include "formation/core/format.h"
#include "formation/core/geometry.h"
#include "formation/robots/presets.h"
#include "formation/robots/urdf.h"
#include "internal/bullet_robot.h"
#include "internal/threaded_world.h"

namespace formation {
namespace {

using internal::ColliderTag;
using internal::FromBt;
using internal::ToBt;

// ---- validation -----------------------------------------------------------

[[noreturn]] void Bad(const std::string& where, const char* field, double value, const char* expected) {
  throw std::invalid_argument("bullet world: " + where + (where.empty() ? "" : ": ") + field + " = " +
                              FormatNumber(value) + ": expected " + expected);
}

void AtLeastZero(const std::string& where, const char* field, double v) {
  if (!std::isfinite(v) || v < 0.0) Bad(where, field, v, "a finite value >= 0");
}
void Positive(const std::string& where, const char* field, double v) {
  if (!std::isfinite(v) || !(v > 0.0)) Bad(where, field, v, "a finite value > 0");
}
void Finite(const std::string& where, const char* field, double v) {
  if (!std::isfinite(v)) Bad(where, field, v, "a finite value");
}
void UnitInterval(const std::string& where, const char* field, double v) {
  if (!(v >= 0.0 && v <= 1.0)) Bad(where, field, v, "a value in [0, 1]");
}

void CheckSurface(const std::string& where, const SurfaceSpec& s) {
  AtLeastZero(where, "friction", s.friction);
  if (s.lateral_friction) AtLeastZero(where, "lateral_friction", *s.lateral_friction);
  AtLeastZero(where, "rolling_friction", s.rolling_friction);
  AtLeastZero(where, "spinning_friction", s.spinning_friction);
  UnitInterval(where, "restitution", s.restitution);
  AtLeastZero(where, "contact_stiffness", s.contact_stiffness);
  AtLeastZero(where, "contact_damping", s.contact_damping);
}

std::string Item(const char* list, std::size_t i, const std::string& name) {
  return std::string(list) + "[" + std::to_string(i) + "]" + (name.empty() ? "" : " '" + name + "'");
}

void CheckPose(const std::string& where, const Pose2& p) {
  Finite(where, "pose.x", p.x);
  Finite(where, "pose.y", p.y);
  Finite(where, "pose.theta", p.theta);
}

// ---- overlap filter -------------------------------------------------------

// Group/mask as Bullet does, and never two parts of the same robot: their
// pairs would be created and then rejected in the narrowphase every step.
class SameRobotFilter final : public btOverlapFilterCallback {
 public:
  bool needBroadphaseCollision(btBroadphaseProxy* p0, btBroadphaseProxy* p1) const override {
    if (!(p0->m_collisionFilterGroup & p1->m_collisionFilterMask) ||
        !(p1->m_collisionFilterGroup & p0->m_collisionFilterMask))
      return false;
    const auto* a = btMultiBodyLinkCollider::upcast(static_cast<const btCollisionObject*>(p0->m_clientObject));
    const auto* b = btMultiBodyLinkCollider::upcast(static_cast<const btCollisionObject*>(p1->m_clientObject));
    return !(a && b && a->m_multiBody == b->m_multiBody);
  }
};

bool Clamp(double& value, double bound) {
  if (value > bound) { value = bound; return true; }
  if (value < -bound) { value = -bound; return true; }
  return false;
}

std::string TemplateKey(const BulletRobotSpec& r) {
  std::ostringstream k;
  k << std::hexfloat << r.model.get() << '|' << r.payload_mass << '|' << r.payload_offset[0] << ',' << r.payload_offset[1]
    << ',' << r.payload_offset[2] << '|';
  const DriveOverrides& o = r.drive;
  for (const std::string& s : o.left_wheels) k << s << ',';
  k << '|';
  for (const std::string& s : o.right_wheels) k << s << ',';
  k << '|';
  if (o.casters) {
    k << 'c';
    for (const std::string& s : *o.casters) k << s << ',';
  }
  k << '|' << o.wheel_radius.value_or(-1) << '|' << o.track.value_or(-1) << '|' << o.wheel_effort.value_or(-1) << '|'
    << o.wheel_speed_limit.value_or(-1) << '|' << o.icr_expansion.value_or(-1) << '|' << o.effective_track.value_or(-1);
  return k.str();
}

}  // namespace

BulletRobotSpec TurtleBot3RobotSpec(const std::string& name, const Pose2& pose, TurtleBot3Model model) {
  static std::mutex mutex;
  static std::shared_ptr<const RobotModel> loaded[2];
  const int i = model == TurtleBot3Model::kBurger ? 0 : 1;
  BulletRobotSpec r;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (!loaded[i]) {
      UrdfOptions options;
      options.load_visual_meshes = false;
      loaded[i] = LoadRobotModel(TurtleBot3UrdfPath(model), options);
    }
    r.model = loaded[i];
  }
  r.body.name = name;
  r.body.initial = pose;
  const DrivePreset preset = *FindDrivePreset(i == 0 ? "turtlebot3_burger" : "turtlebot3_waffle_pi");
  r.body.limits.v_max = preset.v_max;
  r.body.limits.w_max = preset.w_max;
  r.drive = TurtleBot3DriveOverrides();
  return r;
}

void ValidateBulletWorld(const BulletWorldSpec& s) {
  Positive("", "time_step", s.time_step);
  Positive("", "gravity", s.gravity);
  if (s.solver_iterations < 1) Bad("", "solver_iterations", s.solver_iterations, "an integer >= 1");
  if (s.threads < 1 || s.threads > BulletWorldSpec::kMaxThreads)
    Bad("", "threads", s.threads, ("an integer in [1, " + std::to_string(BulletWorldSpec::kMaxThreads) + "]").c_str());
  if (!(s.contact_erp > 0.0 && s.contact_erp <= 1.0)) Bad("", "contact_erp", s.contact_erp, "a value in (0, 1]");
  CheckSurface("ground.surface", s.ground.surface);
  for (std::size_t i = 0; i < s.ground.patches.size(); ++i) {
    const FrictionPatch& p = s.ground.patches[i];
    const std::string w = Item("ground.patches", i, p.name);
    Finite(w, "x_min", p.x_min);
    Finite(w, "y_min", p.y_min);
    Finite(w, "x_max", p.x_max);
    Finite(w, "y_max", p.y_max);
    if (!(p.x_max > p.x_min)) Bad(w, "x_max", p.x_max, ("a value > x_min = " + FormatNumber(p.x_min)).c_str());
    if (!(p.y_max > p.y_min)) Bad(w, "y_max", p.y_max, ("a value > y_min = " + FormatNumber(p.y_min)).c_str());
    CheckSurface(w + ": surface", p.surface);
  }
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    const ObstacleSpec& o = s.obstacles[i];
    const std::string w = Item("obstacles", i, o.name);
    if (o.shape == ObstacleShape::kBox) {
      Positive(w, "size[0]", o.size[0]);
      Positive(w, "size[1]", o.size[1]);
      Positive(w, "size[2]", o.size[2]);
    } else {
      Positive(w, "radius", o.radius);
      Positive(w, "height", o.height);
    }
    CheckPose(w, o.pose);
    Finite(w, "velocity[0]", o.velocity[0]);
    Finite(w, "velocity[1]", o.velocity[1]);
    Finite(w, "yaw_rate", o.yaw_rate);
    AtLeastZero(w, "friction", o.friction);
    UnitInterval(w, "restitution", o.restitution);
  }
  for (std::size_t i = 0; i < s.bumps.size(); ++i) {
    const BumpSpec& b = s.bumps[i];
    const std::string w = Item("bumps", i, b.name);
    CheckPose(w, b.pose);
    Positive(w, "length", b.length);
    Positive(w, "width", b.width);
    Positive(w, "height", b.height);
    AtLeastZero(w, "ramp_length", b.ramp_length);
    CheckSurface(w + ": surface", b.surface);
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < s.robots.size(); ++i) {
    const BulletRobotSpec& r = s.robots[i];
    const std::string w = Item("robots", i, r.body.name);
    if (!r.model) throw std::invalid_argument("bullet world: " + w + ": model: missing (load one with LoadRobotModel)");
    if (r.body.name.empty()) throw std::invalid_argument("bullet world: " + w + ": body.name: must not be empty");
    if (!names.insert(r.body.name).second)
      throw std::invalid_argument("bullet world: " + w + ": body.name: '" + r.body.name + "' is used twice");
    CheckPose(w, r.body.initial);
    Finite(w, "body.v0", r.body.v0);
    Finite(w, "body.w0", r.body.w0);
    auto limit = [&w](const char* field, double v) {
      if (!(v > 0.0)) Bad(w, field, v, "a value > 0 (infinity: unlimited)");
    };
    limit("limits.v_max", r.body.limits.v_max);
    limit("limits.w_max", r.body.limits.w_max);
    limit("limits.a_max", r.body.limits.a_max);
    limit("limits.alpha_max", r.body.limits.alpha_max);
    const Disturbance& d = r.body.disturbance;
    if (d.has_speed_terms() || d.has_acceleration_terms())
      throw std::invalid_argument("bullet world: " + w +
                                  ": body.disturbance: speed and acceleration terms (v, w, a, alpha and their "
                                  "amplitudes) are not supported by the Bullet engine (it has masses: push the robot "
                                  "with force_x, force_y, torque and their amplitudes)");
    Finite(w, "body.disturbance.force_x", d.force_x);
    Finite(w, "body.disturbance.force_y", d.force_y);
    Finite(w, "body.disturbance.torque", d.torque);
    Finite(w, "body.disturbance.force_x_amplitude", d.force_x_amplitude);
    Finite(w, "body.disturbance.force_y_amplitude", d.force_y_amplitude);
    Finite(w, "body.disturbance.torque_amplitude", d.torque_amplitude);
    AtLeastZero(w, "body.disturbance.frequency", d.frequency);
    AtLeastZero(w, "payload_mass", r.payload_mass);
    Finite(w, "payload_offset[0]", r.payload_offset[0]);
    Finite(w, "payload_offset[1]", r.payload_offset[1]);
    Finite(w, "payload_offset[2]", r.payload_offset[2]);
    AtLeastZero(w, "caster_friction", r.caster_friction);
    AtLeastZero(w, "chassis_friction", r.chassis_friction);
  }
}

// ---- the engine -----------------------------------------------------------

namespace {

struct RobotRuntime {
  std::shared_ptr<internal::RobotTemplate> tmpl;
  internal::RobotInstance inst;
  DriveLimits limits;
  Command command;
  double v_ref = 0.0, w_ref = 0.0;  // the speeds the wheels are driven to, after limits
  std::vector<double> target;       // joint speed target per wheel, rad/s
  bool saturated = false;
  Pose3 root_in_com;  // the root link frame in the base's centre-of-mass frame
  Disturbance disturbance;   // its forces only (the spec's speed terms are rejected)
  DisturbanceForce applied;  // over the last step, body frame
};

struct StaticObject {
  std::unique_ptr<btCollisionShape> shape;
  std::unique_ptr<btDefaultMotionState> motion;
  std::unique_ptr<btCollisionObject> object;  // a btRigidBody when moving
  ColliderTag tag;
  double z = 0.0;  // height of the centre
};

}  // namespace

struct BulletEngine::Impl {
  BulletWorldSpec spec;
  SameRobotFilter filter;
  internal::WorldParts parts;
  btStaticPlaneShape plane{btVector3(0, 0, 1), 0};
  std::unique_ptr<btCollisionObject> ground;
  ColliderTag ground_tag;
  std::vector<std::unique_ptr<StaticObject>> obstacles;
  std::vector<std::unique_ptr<StaticObject>> bumps;
  std::vector<RobotRuntime> robots;
  long long steps = 0;

  ~Impl() {
    if (!parts.world) return;
    btMultiBodyDynamicsWorld& w = *parts.world;
    for (RobotRuntime& r : robots) internal::RemoveRobot(w, r.inst);
    for (auto& o : obstacles) w.removeCollisionObject(o->object.get());
    for (auto& b : bumps) w.removeCollisionObject(b->object.get());
    if (ground) w.removeCollisionObject(ground.get());
  }

  btTransform ObstacleTransform(const StaticObject& o, const ObstacleSpec& s, double t) const {
    const double yaw = s.pose.theta + s.yaw_rate * t;
    btTransform tr;
    tr.setIdentity();
    tr.setOrigin(btVector3(s.pose.x + s.velocity[0] * t, s.pose.y + s.velocity[1] * t, o.z));
    tr.setRotation(btQuaternion(btVector3(0, 0, 1), yaw));
    return tr;
  }

  void AddObstacle(const ObstacleSpec& s) {
    auto o = std::make_unique<StaticObject>();
    if (s.shape == ObstacleShape::kBox) {
      auto box = std::make_unique<btBoxShape>(btVector3(s.size[0] / 2, s.size[1] / 2, s.size[2] / 2));
      box->setMargin(std::min(0.001, 0.25 * std::min({s.size[0], s.size[1], s.size[2]})));
      o->shape = std::move(box);
      o->z = s.size[2] / 2;
    } else {
      auto cyl = std::make_unique<btCylinderShapeZ>(btVector3(s.radius, s.radius, s.height / 2));
      cyl->setMargin(std::min(0.001, 0.25 * std::min(s.radius, s.height)));
      o->shape = std::move(cyl);
      o->z = s.height / 2;
    }
    o->tag.kind = ColliderTag::Kind::kObstacle;
    const btTransform start = ObstacleTransform(*o, s, 0.0);
    if (s.moving()) {
      o->motion = std::make_unique<btDefaultMotionState>(start);
      btRigidBody::btRigidBodyConstructionInfo info(0.0, o->motion.get(), o->shape.get());
      auto body = std::make_unique<btRigidBody>(info);
      body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
      body->setActivationState(DISABLE_DEACTIVATION);
      o->object = std::move(body);
    } else {
      o->object = std::make_unique<btCollisionObject>();
      o->object->setCollisionShape(o->shape.get());
      o->object->setWorldTransform(start);
      o->object->setCollisionFlags(o->object->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
    }
    o->object->setFriction(s.friction);
    o->object->setRestitution(s.restitution);
    o->object->setUserPointer(&o->tag);
    if (s.moving()) {
      parts.world->addRigidBody(static_cast<btRigidBody*>(o->object.get()), btBroadphaseProxy::KinematicFilter,
                                internal::kTerrainMask);
    } else {
      parts.world->addCollisionObject(o->object.get(), btBroadphaseProxy::StaticFilter, internal::kTerrainMask);
    }
    obstacles.push_back(std::move(o));
  }

  void AddBump(const BumpSpec& s) {
    auto b = std::make_unique<StaticObject>();
    const double half_l = s.length / 2, half_w = s.width / 2;
    if (s.ramp_length > 0.0) {
      auto hull = std::make_unique<btConvexHullShape>();
      const double foot = half_l + s.ramp_length;
      for (double y : {-half_w, half_w}) {
        hull->addPoint(btVector3(-foot, y, 0), false);
        hull->addPoint(btVector3(foot, y, 0), false);
        hull->addPoint(btVector3(-half_l, y, s.height), false);
        hull->addPoint(btVector3(half_l, y, s.height), false);
      }
      hull->recalcLocalAabb();
      hull->setMargin(std::min(0.001, 0.25 * s.height));
      b->shape = std::move(hull);
      b->z = 0.0;
    } else {
      auto box = std::make_unique<btBoxShape>(btVector3(half_l, half_w, s.height / 2));
      box->setMargin(std::min(0.001, 0.25 * std::min({s.length, s.width, s.height})));
      b->shape = std::move(box);
      b->z = s.height / 2;
    }
    b->tag.kind = ColliderTag::Kind::kTerrain;
    b->tag.surface = &s.surface;
    b->object = std::make_unique<btCollisionObject>();
    b->object->setCollisionShape(b->shape.get());
    btTransform tr;
    tr.setIdentity();
    tr.setOrigin(btVector3(s.pose.x, s.pose.y, b->z));
    tr.setRotation(btQuaternion(btVector3(0, 0, 1), s.pose.theta));
    b->object->setWorldTransform(tr);
    b->object->setCollisionFlags(b->object->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT |
                                 btCollisionObject::CF_CUSTOM_MATERIAL_CALLBACK);
    b->object->setFriction(s.surface.friction);
    b->object->setUserPointer(&b->tag);
    parts.world->addCollisionObject(b->object.get(), internal::kTerrainGroup, internal::kTerrainMask);
    bumps.push_back(std::move(b));
  }

  // Limits, then wheel speed targets, for one robot.
  void Actuate(RobotRuntime& r, double dt) {
    const DriveLimits& lim = r.limits;
    const Command& cmd = r.command;
    bool clipped = false;
    if (cmd.mode == Command::Mode::kVelocity) {
      double v = cmd.a, w = cmd.b;
      clipped |= Clamp(v, lim.v_max);
      clipped |= Clamp(w, lim.w_max);
      double dv = v - r.v_ref, dw = w - r.w_ref;
      clipped |= Clamp(dv, lim.a_max * dt);
      clipped |= Clamp(dw, lim.alpha_max * dt);
      r.v_ref += dv;
      r.w_ref += dw;
    } else {
      double a = cmd.a, alpha = cmd.b;
      clipped |= Clamp(a, lim.a_max);
      clipped |= Clamp(alpha, lim.alpha_max);
      r.v_ref += a * dt;
      r.w_ref += alpha * dt;
      clipped |= Clamp(r.v_ref, lim.v_max);
      clipped |= Clamp(r.w_ref, lim.w_max);
    }
    const DriveModel& d = r.tmpl->drive;
    double scale = 1.0;
    for (std::size_t k = 0; k < d.wheels.size(); ++k) {
      const WheelInfo& w = d.wheels[k];
      r.target[k] = w.forward_sign * d.RimSpeed(w, r.v_ref, r.w_ref) / w.radius;
      if (std::abs(r.target[k]) > w.speed_limit) scale = std::min(scale, w.speed_limit / std::abs(r.target[k]));
    }
    if (scale < 1.0) {
      clipped = true;
      r.v_ref *= scale;
      r.w_ref *= scale;
      for (double& t : r.target) t *= scale;
    }
    for (std::size_t k = 0; k < d.wheels.size(); ++k) r.inst.wheel_motors[k]->setVelocityTarget(r.target[k]);
    for (std::size_t k = 0; k < r.inst.damped_links.size(); ++k) {
      const int link = r.inst.damped_links[k];
      r.inst.mb->addJointTorque(link, -r.inst.damping[k] * r.inst.mb->getJointVel(link));
    }
    r.saturated = clipped;
  }

  // The disturbance's force and torque on the base for the step starting at
  // `t`, its sinusoidal part taken at the middle of the step.
  void Disturb(RobotRuntime& r, double t, double dt) const {
    const Disturbance& d = r.disturbance;
    if (!d.has_forces()) return;
    const double phase = std::sin(2.0 * std::numbers::pi * d.frequency * (t + 0.5 * dt));
    r.applied = {d.force_x + d.force_x_amplitude * phase, d.force_y + d.force_y_amplitude * phase,
                 d.torque + d.torque_amplitude * phase};
    const Eigen::Vector3d x_axis = Root(r).R().col(0);
    Eigen::Vector3d heading(x_axis.x(), x_axis.y(), 0.0);
    if (heading.norm() < 1e-9) return;  // the robot stands on its nose: no heading to push along
    heading.normalize();
    const Eigen::Vector3d left(-heading.y(), heading.x(), 0.0);
    r.inst.mb->addBaseForce(ToBt(r.applied.force_x * heading + r.applied.force_y * left));
    r.inst.mb->addBaseTorque(btVector3(0.0, 0.0, r.applied.torque));
  }

  Pose3 Root(const RobotRuntime& r) const {
    return FromBt(r.inst.mb->getBaseWorldTransform()) * r.root_in_com;
  }

  // Velocity of a world point rigidly attached to the base.
  Eigen::Vector3d BasePointVelocity(const RobotRuntime& r, const Eigen::Vector3d& p) const {
    const btMultiBody& mb = *r.inst.mb;
    const Eigen::Vector3d com = FromBt(mb.getBasePos());
    return FromBt(mb.getBaseVel()) + FromBt(mb.getBaseOmega()).cross(p - com);
  }
};

BulletEngine::BulletEngine(const BulletWorldSpec& spec) : impl_(std::make_unique<Impl>()) {
  ValidateBulletWorld(spec);
  Impl& m = *impl_;
  m.spec = spec;
  internal::InstallContactCallback();
  m.parts = internal::MakeWorld(m.spec);
  m.parts.world->getPairCache()->setOverlapFilterCallback(&m.filter);

  m.ground = internal::MakeGround(&m.plane);
  m.ground->setCollisionFlags(m.ground->getCollisionFlags() | btCollisionObject::CF_CUSTOM_MATERIAL_CALLBACK);
  m.ground_tag.kind = ColliderTag::Kind::kTerrain;
  m.ground_tag.surface = &m.spec.ground.surface;
  m.ground_tag.patches = &m.spec.ground.patches;
  m.ground->setUserPointer(&m.ground_tag);
  m.parts.world->addCollisionObject(m.ground.get(), internal::kTerrainGroup, internal::kTerrainMask);

  for (const ObstacleSpec& o : m.spec.obstacles) m.AddObstacle(o);
  for (const BumpSpec& b : m.spec.bumps) m.AddBump(b);

  std::map<std::string, std::shared_ptr<internal::RobotTemplate>> templates;
  m.robots.reserve(m.spec.robots.size());
  for (const BulletRobotSpec& rs : m.spec.robots) {
    std::shared_ptr<internal::RobotTemplate>& t = templates[TemplateKey(rs)];
    if (!t) {
      const DriveModel drive = FindDrive(*rs.model, rs.drive);
      t = internal::BuildRobotTemplate(rs.model, drive, rs.payload_mass,
                                       Eigen::Vector3d(rs.payload_offset[0], rs.payload_offset[1], rs.payload_offset[2]),
                                       rs.body.name);
    }
    RobotRuntime r;
    r.tmpl = t;
    r.limits = rs.body.limits;
    r.command = {Command::Mode::kVelocity, rs.body.v0, rs.body.w0};
    r.v_ref = rs.body.v0;
    r.w_ref = rs.body.w0;
    r.target.assign(t->drive.wheels.size(), 0.0);
    r.root_in_com = t->bodies[0].com_frame.Inverse();
    r.disturbance = rs.body.disturbance;
    ColliderTag tag;
    tag.caster_friction = rs.caster_friction;
    tag.chassis_friction = rs.chassis_friction;
    r.inst = internal::AddRobot(*m.parts.world, *t, rs.body.initial, rs.body.v0, rs.body.w0, m.spec.time_step, tag);
    m.robots.push_back(std::move(r));
  }
}

BulletEngine::~BulletEngine() = default;

int BulletEngine::num_bodies() const { return static_cast<int>(impl_->robots.size()); }
double BulletEngine::time() const { return static_cast<double>(impl_->steps) * impl_->spec.time_step; }
double BulletEngine::time_step() const { return impl_->spec.time_step; }
const BulletWorldSpec& BulletEngine::spec() const { return impl_->spec; }

void BulletEngine::ApplyCommand(int body, const Command& command) { impl_->robots.at(body).command = command; }

void BulletEngine::Step() {
  Impl& m = *impl_;
  const double dt = m.spec.time_step;
  const double t = static_cast<double>(m.steps) * dt;
  // Each robot's limits, motor targets and pushes touch that robot alone.
  m.parts.workers->For(static_cast<int>(m.robots.size()), 64, [&m, dt, t](int begin, int end, int) {
    for (int i = begin; i < end; ++i) {
      m.Actuate(m.robots[i], dt);
      m.Disturb(m.robots[i], t, dt);
    }
  });
  // Kinematic obstacles: Bullet takes their velocity from the pose they
  // reach at the end of the step.
  const double t_next = static_cast<double>(m.steps + 1) * dt;
  for (std::size_t i = 0; i < m.obstacles.size(); ++i) {
    const ObstacleSpec& s = m.spec.obstacles[i];
    if (s.moving()) m.obstacles[i]->motion->setWorldTransform(m.ObstacleTransform(*m.obstacles[i], s, t_next));
  }
  // maxSubSteps = 0: exactly one step of dt (no interpolation, no accumulator).
  m.parts.world->stepSimulation(dt, 0, dt);
  ++m.steps;
}

BodyState BulletEngine::State(int body) const {
  const RobotRuntime& r = impl_->robots.at(body);
  const Pose3 root = impl_->Root(r);
  const Eigen::Vector3d axle = root * r.tmpl->drive.axle_centre;
  const Eigen::Vector3d x_axis = root.R().col(0);
  const double yaw = std::atan2(x_axis.y(), x_axis.x());
  const Eigen::Vector3d v = impl_->BasePointVelocity(r, axle);
  BodyState s;
  s.pose = {axle.x(), axle.y(), yaw};
  s.v = v.x() * std::cos(yaw) + v.y() * std::sin(yaw);
  s.w = r.inst.mb->getBaseOmega().z();
  return s;
}

Odometry BulletEngine::ReadOdometry(int body) const {
  const RobotRuntime& r = impl_->robots.at(body);
  const DriveModel& d = r.tmpl->drive;
  double left = 0.0, right = 0.0;
  int n_left = 0, n_right = 0;
  for (std::size_t k = 0; k < d.wheels.size(); ++k) {
    const WheelInfo& w = d.wheels[k];
    const double rim = w.forward_sign * w.radius * r.inst.mb->getJointVel(r.tmpl->wheel_link[k]);
    if (w.side == WheelSide::kLeft) {
      left += rim;
      ++n_left;
    } else {
      right += rim;
      ++n_right;
    }
  }
  left /= n_left;
  right /= n_right;
  return {(left + right) / 2, (right - left) / d.effective_track()};
}

bool BulletEngine::Saturated(int body) const { return impl_->robots.at(body).saturated; }

const DriveModel& BulletEngine::drive(int body) const { return impl_->robots.at(body).tmpl->drive; }
const RobotModel& BulletEngine::model(int body) const { return *impl_->robots.at(body).tmpl->model; }
double BulletEngine::mass(int body) const { return impl_->robots.at(body).tmpl->total_mass; }
int BulletEngine::num_wheels(int body) const { return static_cast<int>(drive(body).wheels.size()); }

Odometry BulletEngine::Reference(int body) const {
  const RobotRuntime& r = impl_->robots.at(body);
  return {r.v_ref, r.w_ref};
}

DisturbanceForce BulletEngine::AppliedDisturbance(int body) const { return impl_->robots.at(body).applied; }

WheelSlip BulletEngine::Slip(int body, int wheel) const {
  const RobotRuntime& r = impl_->robots.at(body);
  const WheelInfo& w = r.tmpl->drive.wheels.at(wheel);
  const Pose3 root = impl_->Root(r);
  const Eigen::Vector3d centre = root * w.centre;
  const Eigen::Vector3d axis = root.rotation * (w.forward_sign * w.axis);
  Eigen::Vector3d heading = axis.cross(Eigen::Vector3d::UnitZ());
  heading.z() = 0.0;
  heading.normalize();
  const Eigen::Vector3d across = Eigen::Vector3d::UnitZ().cross(heading);
  const Eigen::Vector3d v = impl_->BasePointVelocity(r, centre);
  WheelSlip s;
  s.commanded_rim_speed = w.forward_sign * w.radius * r.target[wheel];
  s.rim_speed = w.forward_sign * w.radius * r.inst.mb->getJointVel(r.tmpl->wheel_link[wheel]);
  s.longitudinal_speed = v.dot(heading);
  s.lateral_speed = v.dot(across);
  constexpr double kSlow = 1e-3;  // m/s
  auto ratio = [&](double rim) {
    const double scale = std::max(std::abs(rim), std::abs(s.longitudinal_speed));
    return scale < kSlow ? 0.0 : (rim - s.longitudinal_speed) / scale;
  };
  s.slip_ratio = ratio(s.commanded_rim_speed);
  s.rim_slip_ratio = ratio(s.rim_speed);
  return s;
}

std::vector<WheelSlip> BulletEngine::Slips(int body) const {
  std::vector<WheelSlip> out;
  for (int k = 0; k < num_wheels(body); ++k) out.push_back(Slip(body, k));
  return out;
}

Pose3 BulletEngine::RootPose(int body) const { return impl_->Root(impl_->robots.at(body)); }

Pose3 BulletEngine::LinkPose(int body, int link) const {
  const RobotRuntime& r = impl_->robots.at(body);
  const internal::RobotTemplate& t = *r.tmpl;
  for (std::size_t g = 0; g < t.groups.size(); ++g) {
    const RigidGroup& group = t.groups[g];
    for (std::size_t k = 0; k < group.links.size(); ++k) {
      if (group.links[k] != link) continue;
      btTransform com;
      if (g == 0) {
        com = r.inst.mb->getBaseWorldTransform();
      } else {
        btAlignedObjectArray<btQuaternion> q;
        btAlignedObjectArray<btVector3> o;
        r.inst.mb->forwardKinematics(q, o);
        com = r.inst.mb->getLink(static_cast<int>(g) - 1).m_cachedWorldTransform;
      }
      return FromBt(com) * t.bodies[g].com_frame.Inverse() * group.link_poses[k];
    }
  }
  throw std::out_of_range("BulletEngine::LinkPose: robot " + std::to_string(body) + " has no link " +
                          std::to_string(link));
}

int BulletEngine::num_obstacles() const { return static_cast<int>(impl_->obstacles.size()); }

ObstacleState BulletEngine::Obstacle(int obstacle) const {
  const ObstacleSpec& s = impl_->spec.obstacles.at(obstacle);
  const btTransform tr = impl_->ObstacleTransform(*impl_->obstacles[obstacle], s, time());
  ObstacleState o;
  btScalar yaw, pitch, roll;
  tr.getBasis().getEulerZYX(yaw, pitch, roll);
  o.pose = {tr.getOrigin().x(), tr.getOrigin().y(), WrapAngle(yaw)};
  o.vx = s.velocity[0];
  o.vy = s.velocity[1];
  o.yaw_rate = s.yaw_rate;
  return o;
}

const btMultiBodyDynamicsWorld& internal::EngineAccess::World(const BulletEngine& engine) {
  return *engine.impl_->parts.world;
}

}  // namespace formation
