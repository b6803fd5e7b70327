#include "internal/bullet_robot.h"

#include "internal/contact_solver.h"
#include "internal/threaded_world.h"

#include <BulletCollision/CollisionDispatch/btCollisionObjectWrapper.h>
#include <BulletCollision/CollisionDispatch/btManifoldResult.h>
#include <BulletCollision/CollisionShapes/btShapeHull.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <mutex>

namespace formation::internal {
namespace {

constexpr double kMargin = 0.001;     // m, collision margin of boxes, cylinders and hulls
constexpr int kMaxHullVertices = 64;  // convex hulls of meshes are simplified to at most this
constexpr double kMinInertia = 1e-9;  // kg m^2, floor of a principal moment

// A wheel's cylinder. On flat ground a cylinder touches along a line, and
// Bullet's support function then picks one end of that line: the contact
// sits at an edge of the tread, half a width off the wheel's mid-plane,
// which makes a turning robot slip (by w * width / 2). When the direction is
// within kFlat of perpendicular to the axis, this support point is taken on
// the mid-plane instead: the centre of the contact line.
class WheelCylinderShape final : public btCylinderShapeZ {
 public:
  using btCylinderShapeZ::btCylinderShapeZ;
  btVector3 localGetSupportingVertexWithoutMargin(const btVector3& dir) const override {
    btVector3 s = btCylinderShapeZ::localGetSupportingVertexWithoutMargin(dir);
    if (std::abs(dir.z()) <= kFlat * dir.length()) s.setZ(0.0);
    return s;
  }
  void batchedUnitVectorGetSupportingVertexWithoutMargin(const btVector3* dirs, btVector3* out, int n) const override {
    for (int i = 0; i < n; ++i) out[i] = localGetSupportingVertexWithoutMargin(dirs[i]);
  }

 private:
  static constexpr double kFlat = 0.01;  // ~0.6 degrees of camber
};

const SurfaceSpec& SurfaceAt(const ColliderTag& terrain, double x, double y) {
  if (terrain.patches) {
    const std::vector<FrictionPatch>& p = *terrain.patches;
    for (auto it = p.rbegin(); it != p.rend(); ++it)
      if (x >= it->x_min && x <= it->x_max && y >= it->y_min && y <= it->y_max) return it->surface;
  }
  return *terrain.surface;
}

// Gives a robot-terrain contact the coefficients of the terrain's surface
// under it (wheels) or of the robot part (casters, chassis). A wheel's
// point also keeps that surface (m_userPersistentData, which Bullet carries
// with the point and never reads while no contact-destroyed callback is
// set), for the lateral coefficient the solver's wheel rows use.
bool OnContactAdded(btManifoldPoint& cp, const btCollisionObjectWrapper* w0, int, int index0,
                    const btCollisionObjectWrapper* w1, int, int index1) {
  const auto* t0 = static_cast<const ColliderTag*>(w0->getCollisionObject()->getUserPointer());
  const auto* t1 = static_cast<const ColliderTag*>(w1->getCollisionObject()->getUserPointer());
  if (!t0 || !t1) return false;
  const ColliderTag* terrain;
  const ColliderTag* robot;
  int index;
  btVector3 at;
  if (t0->kind == ColliderTag::Kind::kTerrain && t1->kind == ColliderTag::Kind::kRobot) {
    terrain = t0, robot = t1, index = index1, at = cp.m_positionWorldOnA;
  } else if (t1->kind == ColliderTag::Kind::kTerrain && t0->kind == ColliderTag::Kind::kRobot) {
    terrain = t1, robot = t0, index = index0, at = cp.m_positionWorldOnB;
  } else {
    return false;
  }
  const SurfaceSpec& s = SurfaceAt(*terrain, at.x(), at.y());
  const std::vector<PartKind>& parts = *robot->parts;
  const PartKind part = (index >= 0 && index < static_cast<int>(parts.size())) ? parts[index] : parts.front();
  switch (part) {
    case PartKind::kWheel:
      cp.m_combinedFriction = s.friction;
      cp.m_combinedRollingFriction = s.rolling_friction;
      cp.m_combinedSpinningFriction = s.spinning_friction;
      cp.m_userPersistentData = const_cast<SurfaceSpec*>(&s);  // lateral_friction, for the solver
      break;
    case PartKind::kCaster:
      cp.m_combinedFriction = robot->caster_friction;
      cp.m_combinedRollingFriction = 0.0;
      cp.m_combinedSpinningFriction = 0.0;
      cp.m_userPersistentData = nullptr;
      break;
    case PartKind::kChassis:
      cp.m_combinedFriction = robot->chassis_friction;
      cp.m_combinedRollingFriction = 0.0;
      cp.m_combinedSpinningFriction = 0.0;
      cp.m_userPersistentData = nullptr;
      break;
  }
  cp.m_combinedRestitution = s.restitution;
  if (s.contact_stiffness > 0.0) {
    cp.m_combinedContactStiffness1 = s.contact_stiffness;
    cp.m_combinedContactDamping1 = s.contact_damping;
    cp.m_contactPointFlags |= BT_CONTACT_FLAG_CONTACT_STIFFNESS_DAMPING;
  } else {
    cp.m_contactPointFlags &= ~BT_CONTACT_FLAG_CONTACT_STIFFNESS_DAMPING;
  }
  return true;
}

// Principal axes of a symmetric inertia tensor, as a right-handed rotation.
// Nearly diagonal tensors keep their axes (no arbitrary rotation from
// round-off in the off-diagonal terms).
void PrincipalAxes(const Eigen::Matrix3d& inertia, Eigen::Matrix3d& axes, Eigen::Vector3d& moments) {
  const double off = std::max({std::abs(inertia(0, 1)), std::abs(inertia(0, 2)), std::abs(inertia(1, 2))});
  const double diag = inertia.diagonal().cwiseAbs().minCoeff();
  if (off <= 1e-3 * diag) {
    axes.setIdentity();
    moments = inertia.diagonal();
  } else {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(inertia);
    axes = es.eigenvectors();
    moments = es.eigenvalues();
    if (axes.determinant() < 0.0) axes.col(2) = -axes.col(2);
  }
  moments = moments.cwiseMax(kMinInertia);
}

btCollisionShape* MakeShape(const Geometry& g, bool wheel, RobotTemplate& t, const std::string& where) {
  std::unique_ptr<btCollisionShape> shape;
  switch (g.type) {
    case GeometryType::kBox: {
      auto box = std::make_unique<btBoxShape>(btVector3(g.box_size.x() / 2, g.box_size.y() / 2, g.box_size.z() / 2));
      box->setMargin(std::min(kMargin, 0.25 * g.box_size.minCoeff()));
      shape = std::move(box);
      break;
    }
    case GeometryType::kCylinder: {
      const btVector3 half(g.radius, g.radius, g.length / 2);
      std::unique_ptr<btCylinderShapeZ> cyl = wheel ? std::make_unique<WheelCylinderShape>(half)
                                                     : std::make_unique<btCylinderShapeZ>(half);
      cyl->setMargin(std::min({kMargin, 0.25 * g.radius, 0.25 * g.length}));
      shape = std::move(cyl);
      break;
    }
    case GeometryType::kSphere: shape = std::make_unique<btSphereShape>(g.radius); break;
    case GeometryType::kMesh: {
      if (!g.mesh)
        throw RobotError(where + ": collision mesh '" + g.mesh_uri +
                         "' was not loaded (UrdfOptions::load_collision_meshes is false)");
      auto hull = std::make_unique<btConvexHullShape>();
      for (std::size_t i = 0; i < g.mesh->num_vertices(); ++i) hull->addPoint(ToBt(g.mesh->vertex(i)), false);
      hull->recalcLocalAabb();
      hull->optimizeConvexHull();
      if (hull->getNumPoints() > kMaxHullVertices) {
        btShapeHull reduce(hull.get());
        reduce.buildHull(0.0);
        auto simple = std::make_unique<btConvexHullShape>();
        for (int i = 0; i < reduce.numVertices(); ++i) simple->addPoint(reduce.getVertexPointer()[i], false);
        simple->recalcLocalAabb();
        simple->optimizeConvexHull();
        hull = std::move(simple);
      }
      hull->setMargin(kMargin);
      shape = std::move(hull);
      break;
    }
  }
  btCollisionShape* raw = shape.get();
  t.owned_shapes.push_back(std::move(shape));
  return raw;
}

// Lowest point (z) of a convex shape placed at `pose`, margin included.
double LowestZ(const btConvexShape& shape, const btTransform& pose) {
  const btVector3 down_local = pose.getBasis().transpose() * btVector3(0, 0, -1);
  return (pose * shape.localGetSupportingVertex(down_local)).z();
}

}  // namespace

void InstallContactCallback() {
  static std::once_flag once;
  std::call_once(once, [] { gContactAddedCallback = &OnContactAdded; });
}

WorldParts::~WorldParts() = default;

std::shared_ptr<RobotTemplate> BuildRobotTemplate(std::shared_ptr<const RobotModel> model, const DriveModel& drive,
                                                  double payload_mass, const Eigen::Vector3d& payload_offset,
                                                  const std::string& who) {
  auto t = std::make_shared<RobotTemplate>();
  t->model = model;
  t->drive = drive;
  t->groups = GroupRigidLinks(*model);
  const RobotModel& m = *model;

  std::vector<int> group_of_link(m.links().size(), -1);
  for (int g = 0; g < static_cast<int>(t->groups.size()); ++g)
    for (int l : t->groups[g].links) group_of_link[l] = g;
  std::vector<char> is_wheel(m.links().size(), 0), is_caster(m.links().size(), 0);
  for (const WheelInfo& w : drive.wheels) is_wheel[w.link] = 1;
  for (int c : drive.casters) is_caster[c] = 1;

  t->total_mass = 0.0;
  t->lowest_z = std::numeric_limits<double>::infinity();
  for (int g = 0; g < static_cast<int>(t->groups.size()); ++g) {
    RigidGroup group = t->groups[g];
    if (g > 0) {
      const Joint& j = m.joint(group.joint);
      if (j.type == JointType::kFloating || j.type == JointType::kPlanar)
        throw RobotError(m.WhereJoint(group.joint) + ": robot '" + who + "': " + std::string(ToString(j.type)) +
                         " joints are not supported by the Bullet engine");
      if (!(group.mass > 0.0))
        throw RobotError(m.WhereLink(group.root_link) + ": robot '" + who + "': moved by joint '" + j.name +
                         "' but has no <inertial> mass");
    } else if (payload_mass > 0.0) {
      // Fold the payload (a point mass) into the base.
      const double total = group.mass + payload_mass;
      const Eigen::Vector3d com = (group.mass * group.com + payload_mass * payload_offset) / total;
      auto shift = [](double mass, const Eigen::Vector3d& d) {
        return Eigen::Matrix3d(mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose()));
      };
      group.inertia = group.inertia + shift(group.mass, group.com - com) + shift(payload_mass, payload_offset - com);
      group.mass = total;
      group.com = com;
    }
    if (g == 0 && !(group.mass > 0.0))
      throw RobotError(m.WhereLink(group.root_link) + ": robot '" + who +
                       "': the base (links welded to it by fixed joints) has no <inertial> mass");
    t->groups[g] = group;
    t->total_mass += group.mass;

    BodyTemplate body;
    body.mass = group.mass;
    Eigen::Matrix3d axes;
    Eigen::Vector3d moments;
    PrincipalAxes(group.inertia, axes, moments);
    body.inertia = ToBt(moments);
    body.com_frame.position = group.com;
    body.com_frame.rotation = Eigen::Quaterniond(axes).normalized();

    // Collision shapes, in the centre-of-mass frame.
    std::vector<std::pair<btTransform, btCollisionShape*>> children;
    const Pose3 com_inv = body.com_frame.Inverse();
    for (std::size_t k = 0; k < group.links.size(); ++k) {
      const int l = group.links[k];
      for (const Collision& c : m.link(l).collisions) {
        children.emplace_back(ToBt(com_inv * group.link_poses[k] * c.origin),
                              MakeShape(c.geometry, is_wheel[l] != 0, *t, m.WhereLink(l)));
        body.parts.push_back(is_wheel[l] ? PartKind::kWheel : is_caster[l] ? PartKind::kCaster : PartKind::kChassis);
      }
    }
    const Pose3 com_in_root = m.rest_poses()[group.root_link] * body.com_frame;
    for (const auto& [pose, shape] : children)
      t->lowest_z = std::min(t->lowest_z, LowestZ(*static_cast<btConvexShape*>(shape), ToBt(com_in_root) * pose));
    if (children.size() == 1 && children[0].first.getOrigin().length() < 1e-12 &&
        children[0].first.getRotation().getAngle() < 1e-12) {
      body.shape = children[0].second;
    } else if (!children.empty()) {
      auto compound = std::make_unique<btCompoundShape>(/*enableDynamicAabbTree=*/false,
                                                        static_cast<int>(children.size()));
      for (const auto& [pose, shape] : children) compound->addChildShape(pose, shape);
      body.shape = compound.get();
      t->owned_shapes.push_back(std::move(compound));
    }
    t->bodies.push_back(std::move(body));
  }

  for (const WheelInfo& w : drive.wheels) {
    const int g = group_of_link[w.link];
    const Joint& j = m.joint(w.joint);
    if (g <= 0 || t->groups[g].joint != w.joint)
      throw RobotError(m.WhereJoint(w.joint) + ": robot '" + who + "': wheel joint is not a movable joint of its own link");
    if (!(w.effort > 0.0))
      throw RobotError(m.WhereJoint(w.joint) + ": robot '" + who + "': wheel joint '" + j.name +
                       "' has no effort limit (<limit effort=...>): set DriveOverrides::wheel_effort");
    if (m.link(w.link).collisions.empty())
      throw RobotError(m.WhereLink(w.link) + ": robot '" + who + "': wheel link has no <collision> geometry, it cannot touch the ground");
    t->wheel_link.push_back(g - 1);
  }
  if (!std::isfinite(t->lowest_z))
    throw RobotError(m.source() + ": robot '" + who + "': no collision geometry");
  return t;
}

RobotInstance AddRobot(btMultiBodyDynamicsWorld& world, const RobotTemplate& t, const Pose2& axle_pose, double v0,
                       double w0, double time_step, const ColliderTag& robot_tag) {
  const RobotModel& m = *t.model;
  const int n_links = static_cast<int>(t.groups.size()) - 1;
  const BodyTemplate& base = t.bodies[0];
  RobotInstance r;
  r.mb = new btMultiBody(n_links, base.mass, base.inertia, /*fixedBase=*/false, /*canSleep=*/false);
  btMultiBody* mb = r.mb;

  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(axle_pose.theta, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d axle(t.drive.axle_centre.x(), t.drive.axle_centre.y(), 0.0);
  const Pose3 root{Eigen::Vector3d(axle_pose.x, axle_pose.y, -t.lowest_z) - yaw * axle, yaw};
  const Pose3 base_com = root * base.com_frame;
  mb->setBaseWorldTransform(ToBt(base_com));

  for (int g = 1; g <= n_links; ++g) {
    const RigidGroup& group = t.groups[g];
    const RigidGroup& parent = t.groups[group.parent_group];
    const Joint& j = m.joint(group.joint);
    Pose3 parent_link_pose;  // the joint's parent link in the parent group frame
    for (std::size_t k = 0; k < parent.links.size(); ++k)
      if (parent.links[k] == j.parent_link) parent_link_pose = parent.link_poses[k];
    const Pose3 in_a = t.bodies[group.parent_group].com_frame.Inverse() * parent_link_pose * j.origin;
    const Pose3 in_b = t.bodies[g].com_frame.Inverse();
    const btQuaternion parent_to_this = ToBt(Eigen::Quaterniond(in_b.rotation * in_a.rotation.conjugate()).normalized());
    const btVector3 axis = ToBt(in_b.rotation * j.axis);
    const BodyTemplate& body = t.bodies[g];
    if (j.type == JointType::kPrismatic) {
      mb->setupPrismatic(g - 1, body.mass, body.inertia, group.parent_group - 1, parent_to_this, axis,
                         ToBt(in_a.position), ToBt(-in_b.position), /*disableParentCollision=*/true);
    } else {
      mb->setupRevolute(g - 1, body.mass, body.inertia, group.parent_group - 1, parent_to_this, axis,
                        ToBt(in_a.position), ToBt(-in_b.position), /*disableParentCollision=*/true);
    }
  }
  mb->setHasSelfCollision(false);
  mb->setLinearDamping(0.0);
  mb->setAngularDamping(0.0);
  mb->setMaxCoordinateVelocity(1e3);
  mb->finalizeMultiDof();

  // Colliders, placed before they enter the broadphase.
  for (int g = 0; g <= n_links; ++g) {
    const BodyTemplate& body = t.bodies[g];
    if (!body.shape) continue;
    auto* col = new btMultiBodyLinkCollider(mb, g - 1);
    col->setCollisionShape(body.shape);
    const bool wheel = std::all_of(body.parts.begin(), body.parts.end(), [](PartKind k) { return k == PartKind::kWheel; });
    col->setFriction(wheel ? 1.0 : robot_tag.chassis_friction);
    col->setRollingFriction(0.0);
    col->setSpinningFriction(0.0);
    col->setRestitution(0.0);
    auto tag = std::make_unique<ColliderTag>(robot_tag);
    tag->kind = ColliderTag::Kind::kRobot;
    tag->parts = &body.parts;
    col->setUserPointer(tag.get());
    r.tags.push_back(std::move(tag));
    if (g == 0) {
      mb->setBaseCollider(col);
    } else {
      mb->getLink(g - 1).m_collider = col;
    }
    r.colliders.push_back(col);
  }

  // Initial motion: the axle centre at (v0, w0), the wheels rolling.
  const Eigen::Vector3d omega(0.0, 0.0, w0);
  const Eigen::Vector3d v_axle = yaw * Eigen::Vector3d(v0, 0.0, 0.0);
  const Eigen::Vector3d axle_world = root * t.drive.axle_centre;
  mb->setBaseVel(ToBt(v_axle + omega.cross(base_com.position - axle_world)));
  mb->setBaseOmega(ToBt(omega));
  for (std::size_t k = 0; k < t.drive.wheels.size(); ++k) {
    const WheelInfo& w = t.drive.wheels[k];
    mb->setJointVel(t.wheel_link[k], w.forward_sign * t.drive.RimSpeed(w, v0, w0) / w.radius);
  }

  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_m;
  mb->forwardKinematics(scratch_q, scratch_m);
  mb->updateCollisionObjectWorldTransforms(scratch_q, scratch_m);
  world.addMultiBody(mb, kRobotGroup, kRobotMask);
  for (btMultiBodyLinkCollider* col : r.colliders) world.addCollisionObject(col, kRobotGroup, kRobotMask);

  for (std::size_t k = 0; k < t.drive.wheels.size(); ++k) {
    const int link = t.wheel_link[k];
    auto* motor = new JointMotor(mb, link, mb->getJointVel(link), t.drive.wheels[k].effort * time_step);
    world.addMultiBodyConstraint(motor);
    r.wheel_motors.push_back(motor);
    r.constraints.push_back(motor);
  }
  for (int g = 1; g <= n_links; ++g) {
    const Joint& j = m.joint(t.groups[g].joint);
    if (j.has_position_limits) {
      auto* limit = new btMultiBodyJointLimitConstraint(mb, g - 1, j.lower, j.upper);
      world.addMultiBodyConstraint(limit);
      r.constraints.push_back(limit);
    }
    const bool wheel = std::find(t.wheel_link.begin(), t.wheel_link.end(), g - 1) != t.wheel_link.end();
    if (!wheel && j.friction > 0.0) {  // Coulomb joint friction: a zero-speed motor with that torque
      auto* friction = new JointMotor(mb, g - 1, 0.0, j.friction * time_step);
      world.addMultiBodyConstraint(friction);
      r.constraints.push_back(friction);
    }
    if (j.damping > 0.0) {
      r.damped_links.push_back(g - 1);
      r.damping.push_back(j.damping);
    }
  }
  return r;
}

void RemoveRobot(btMultiBodyDynamicsWorld& world, RobotInstance& robot) {
  for (btMultiBodyConstraint* c : robot.constraints) {
    world.removeMultiBodyConstraint(c);
    delete c;
  }
  robot.constraints.clear();
  robot.wheel_motors.clear();
  for (btMultiBodyLinkCollider* col : robot.colliders) {
    world.removeCollisionObject(col);
    delete col;
  }
  robot.colliders.clear();
  if (robot.mb) {
    world.removeMultiBody(robot.mb);
    delete robot.mb;
    robot.mb = nullptr;
  }
}

WorldParts MakeWorld(const BulletWorldSpec& spec) {
  WorldParts p;
  p.workers = std::make_unique<Workers>(spec.threads);
  p.config = std::make_unique<btDefaultCollisionConfiguration>();
  p.dispatcher = MakeDispatcher(p.config.get(), *p.workers);
  p.broadphase = std::make_unique<btDbvtBroadphase>();
  p.solver = MakeContactSolver(spec.shared_inverse_mass);
  const bool shared = spec.shared_inverse_mass;
  p.world = MakeMultiBodyWorld(p.dispatcher.get(), p.broadphase.get(), p.solver.get(), p.config.get(), *p.workers,
                               [shared] { return MakeContactSolver(shared); });
  p.world->setGravity(btVector3(0, 0, -spec.gravity));
  btContactSolverInfo& info = p.world->getSolverInfo();
  info.m_numIterations = spec.solver_iterations;
  info.m_erp2 = spec.contact_erp;
  // Two friction directions per contact: without the second, a multibody
  // contact resists sliding along one tangent only.
  info.m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;
  if (spec.randomize_solver_order) info.m_solverMode |= SOLVER_RANDMIZE_ORDER;
  // Contacts and motors start each step from the last step's impulses, in
  // full (friction too: internal/contact_solver.cc): a robot rolling steadily
  // needs the same impulses step after step, so the iterations only correct
  // the change. Bullet leaves this off (and at 0.85 when on). With it, 4
  // iterations are more accurate than 10 without (BENCHMARKS.md, "Solver
  // settings").
  if (spec.warm_start_contacts) {
    info.m_solverMode |= SOLVER_USE_ARTICULATED_WARMSTARTING;
    info.m_articulatedWarmstartingFactor = 1.0;
  }
  p.solver->setRandSeed(static_cast<unsigned long>(spec.seed));
  p.world->getSimulationIslandManager()->setSplitIslands(spec.split_islands);
  return p;
}

std::unique_ptr<btCollisionObject> MakeGround(btCollisionShape* plane) {
  auto ground = std::make_unique<btCollisionObject>();
  ground->setCollisionShape(plane);
  ground->setWorldTransform(btTransform::getIdentity());
  ground->setCollisionFlags(ground->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
  ground->setFriction(1.0);
  return ground;
}

}  // namespace formation::internal
