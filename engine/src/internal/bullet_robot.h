// Internal to formation_engine_bullet (and its benchmark): building Bullet
// worlds and robots' btMultiBody from RobotModel. Built in double precision
// (BT_USE_DOUBLE_PRECISION, Debian's -float64 libraries).
#pragma once

#include <btBulletDynamicsCommon.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "formation/engine/bullet_engine.h"
#include "formation/robots/drive.h"
#include "formation/robots/robot_model.h"
#include "internal/workers.h"

namespace formation::internal {

static_assert(sizeof(btScalar) == sizeof(double), "formation_engine_bullet is built against double-precision Bullet");

inline btVector3 ToBt(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
inline btQuaternion ToBt(const Eigen::Quaterniond& q) { return {q.x(), q.y(), q.z(), q.w()}; }
inline btTransform ToBt(const Pose3& p) { return btTransform(ToBt(p.rotation), ToBt(p.position)); }
inline Eigen::Vector3d FromBt(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
inline Pose3 FromBt(const btTransform& t) {
  const btQuaternion q = t.getRotation();
  return {FromBt(t.getOrigin()), Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z())};
}

// What a robot part is, for its contact with the terrain.
enum class PartKind : std::uint8_t { kWheel, kCaster, kChassis };

// Hung on every collision object's user pointer; read by the contact callback.
struct ColliderTag {
  enum class Kind : std::uint8_t { kTerrain, kRobot, kObstacle };
  Kind kind = Kind::kObstacle;
  // kTerrain: the surface, and the patches that override it (ground only).
  const SurfaceSpec* surface = nullptr;
  const std::vector<FrictionPatch>* patches = nullptr;
  // kRobot: the part of each compound child (one entry for a plain shape).
  const std::vector<PartKind>* parts = nullptr;
  double caster_friction = 0.0;
  double chassis_friction = 0.0;
};

// Installs the contact callback that gives terrain contacts their surface
// (once per process; idempotent).
void InstallContactCallback();

// One rigid group (links welded by fixed joints) ready for Bullet.
struct BodyTemplate {
  double mass = 0.0;
  btVector3 inertia{0, 0, 0};  // principal moments, kg m^2
  Pose3 com_frame;             // centre-of-mass frame (principal axes), in the group frame
  btCollisionShape* shape = nullptr;  // in the com frame; null: no collision geometry
  std::vector<PartKind> parts;        // per compound child (or one)
};

// Everything about a robot model that robots of that model share: shapes
// (Bullet lets many objects share one), mass properties, the drive.
struct RobotTemplate {
  std::shared_ptr<const RobotModel> model;
  DriveModel drive;
  std::vector<RigidGroup> groups;
  std::vector<BodyTemplate> bodies;  // per group; [0] the base (payload included)
  std::vector<int> wheel_link;       // per drive wheel: its multibody link index
  double lowest_z = 0.0;             // lowest collision point, root frame, at rest
  double total_mass = 0.0;           // kg, payload included
  std::vector<std::unique_ptr<btCollisionShape>> owned_shapes;
};

// Builds the template; throws RobotError naming `who` (the robot) when a
// wheel has no effort limit, a movable group has no mass, or a joint type is
// not supported (floating, planar).
std::shared_ptr<RobotTemplate> BuildRobotTemplate(std::shared_ptr<const RobotModel> model, const DriveModel& drive,
                                                  double payload_mass, const Eigen::Vector3d& payload_offset,
                                                  const std::string& who);

// One robot in a world.
struct RobotInstance {
  btMultiBody* mb = nullptr;
  std::vector<btMultiBodyLinkCollider*> colliders;
  std::vector<btMultiBodyJointMotor*> wheel_motors;  // per drive wheel
  std::vector<btMultiBodyConstraint*> constraints;   // every constraint added (motors, limits, joint friction)
  std::vector<int> damped_links;                     // links with URDF joint damping
  std::vector<double> damping;                       // N m s/rad, per damped link
  std::vector<std::unique_ptr<ColliderTag>> tags;    // one per collider (their user pointers)
};

// Adds a robot: its axle centre at `axle_pose`, its lowest point on z = 0,
// moving at (v0, w0) with its wheels rolling. Each collider's user pointer
// is a copy of `robot_tag` (caster and chassis friction) with its parts.
// Motors start with the matching wheel speeds. `t` must outlive the robot.
RobotInstance AddRobot(btMultiBodyDynamicsWorld& world, const RobotTemplate& t, const Pose2& axle_pose, double v0,
                       double w0, double time_step, const ColliderTag& robot_tag);
// Removes it from the world and deletes its Bullet objects.
void RemoveRobot(btMultiBodyDynamicsWorld& world, RobotInstance& robot);

// A multibody world with the solver settings of `spec` (the parts Bullet
// needs kept alive, in destruction order).
struct WorldParts {
  std::unique_ptr<Workers> workers;  // spec.threads
  std::unique_ptr<btDefaultCollisionConfiguration> config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btBroadphaseInterface> broadphase;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  ~WorldParts();
  WorldParts() = default;
  WorldParts(WorldParts&&) = default;
  WorldParts& operator=(WorldParts&&) = default;
};
WorldParts MakeWorld(const BulletWorldSpec& spec);

// The ground plane z = 0 as a static object (the caller owns both).
std::unique_ptr<btCollisionObject> MakeGround(btCollisionShape* plane);

// Collision filter groups.
constexpr int kTerrainGroup = btBroadphaseProxy::StaticFilter;
constexpr int kTerrainMask = btBroadphaseProxy::AllFilter ^ (btBroadphaseProxy::StaticFilter | btBroadphaseProxy::KinematicFilter);
constexpr int kRobotGroup = btBroadphaseProxy::DefaultFilter;
constexpr int kRobotMask = btBroadphaseProxy::AllFilter;

}  // namespace formation::internal
