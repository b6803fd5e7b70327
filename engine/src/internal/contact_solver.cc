#include "internal/contact_solver.h"

#include <BulletCollision/NarrowPhaseCollision/btPersistentManifold.h>
#include <BulletDynamics/ConstraintSolver/btSolverBody.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "internal/mass_matrix.h"

namespace formation::internal {

double JointMotor::RowTarget(double time_step) const {
  const double q = m_bodyA->getJointPosMultiDof(m_linkA)[0];
  const double qdot = m_bodyA->getJointVelMultiDof(m_linkA)[0];
  const double target = m_kp * (m_erp * (m_desiredPosition - q) / time_step) + qdot + m_kd * (m_desiredVelocity - qdot);
  return std::clamp(target, -m_rhsClamp, m_rhsClamp);
}

bool JointMotor::Finalized() {
  if (m_numDofsFinalized != m_jacSizeBoth) finalizeMultiDof();
  return m_numDofsFinalized == m_jacSizeBoth;
}

namespace {

// Bullet 3.24's multibody solver, with articulated warm starting on, starts
// each step's normal contact impulses and motor impulses from the last
// step's, but every friction impulse from zero, although it keeps the last
// step's friction impulses on the contact point. A robot rolling in a turn
// leans on its wheels' friction steadily (the centripetal force, the
// casters' drag), so with few iterations that friction never builds up in
// full: the wheels creep sideways and the robot turns short. This solver
// also starts the friction rows from the last step's impulses, scaled like
// the normals and kept inside the friction cone of the normal's warm start.
// (The directions are the same from step to step: Bullet derives them from
// the contact normal alone.)
//
// Building the rows is most of a step: per row, Bullet solves the robot's
// articulated-body equations once for the velocity change of a unit impulse
// along the row's Jacobian J, M^-1 J^T, 11 times per burger and step (three
// contacts of three rows, two wheel motors). With shared_inverse_mass the
// solver forms and inverts each robot's mass matrix once per step instead
// (MassMatrix, InvertSpd) and builds contact and JointMotor rows from M^-1,
// one product with it per side of a row. Every other field of a row is
// computed as Bullet's setupMultiBodyContactConstraint and
// btMultiBodyJointMotor::createConstraintRows compute it. Manifolds and
// constraints it does not cover go to Bullet's own code, in the same order.
class ContactSolver final : public btMultiBodyConstraintSolver {
 public:
  explicit ContactSolver(bool shared_inverse_mass) : shared_(shared_inverse_mass) {}

 protected:
  btScalar solveGroupCacheFriendlySetup(btCollisionObject** bodies, int num_bodies, btPersistentManifold** manifolds,
                                        int num_manifolds, btTypedConstraint** constraints, int num_constraints,
                                        const btContactSolverInfo& info, btIDebugDraw* debug) override {
    const btScalar r = btMultiBodyConstraintSolver::solveGroupCacheFriendlySetup(
        bodies, num_bodies, manifolds, num_manifolds, constraints, num_constraints, info, debug);
    if (info.m_solverMode & SOLVER_USE_ARTICULATED_WARMSTARTING) WarmStartFriction(info);
    return r;
  }

  void convertContacts(btPersistentManifold** manifolds, int num_manifolds, const btContactSolverInfo& info) override {
    if (!shared_) {
      btMultiBodyConstraintSolver::convertContacts(manifolds, num_manifolds, info);
      return;
    }
    slot_.clear();
    inverses_.clear();
    storage_.clear();
    for (int i = 0; i < num_manifolds; ++i) {
      btPersistentManifold* m = manifolds[i];
      if (!btMultiBodyLinkCollider::upcast(m->getBody0()) && !btMultiBodyLinkCollider::upcast(m->getBody1())) {
        convertContact(m, info);
      } else if (CanBuild(*m, info)) {
        ConvertManifold(*m, info);
      } else {
        convertMultiBodyContact(m, info);
      }
    }
    m_data.m_solverBodyPool = &m_tmpSolverBodyPool;
    m_data.m_fixedBodyId = m_fixedBodyId;
    for (int i = 0; i < m_tmpNumMultiBodyConstraints; ++i) {
      btMultiBodyConstraint* c = m_tmpMultiBodyConstraints[i];
      auto* motor = c->getConstraintType() == MULTIBODY_CONSTRAINT_1DOF_JOINT_MOTOR ? dynamic_cast<JointMotor*>(c)
                                                                                   : nullptr;
      if (motor && InverseOf(*motor->getMultiBodyA()).ok) {
        AddMotorRow(*motor, info);
      } else {
        c->createConstraintRows(m_multiBodyNonContactConstraints, m_data, info);
      }
    }
    WarmStartNonContact(info);
  }

 private:
  // ---- friction warm start ------------------------------------------------

  void WarmStartFriction(const btContactSolverInfo& info) {
    const bool two = (info.m_solverMode & SOLVER_USE_2_FRICTION_DIRECTIONS) != 0;
    for (int i = 0; i < m_multiBodyNormalContactConstraints.size(); ++i) {
      const btMultiBodySolverConstraint& normal = m_multiBodyNormalContactConstraints[i];
      if (!(normal.m_appliedImpulse > 0.0)) continue;  // a new or changed contact: no warm start
      const auto* cp = static_cast<const btManifoldPoint*>(normal.m_originalContactPoint);
      btMultiBodySolverConstraint& f1 = m_multiBodyFrictionContactConstraints[normal.m_frictionIndex];
      btScalar l1 = cp->m_appliedImpulseLateral1 * info.m_articulatedWarmstartingFactor;
      btScalar l2 = two ? cp->m_appliedImpulseLateral2 * info.m_articulatedWarmstartingFactor : 0.0;
      const btScalar cone = f1.m_friction * normal.m_appliedImpulse;
      const btScalar size = std::sqrt(l1 * l1 + l2 * l2);
      if (size > cone) {
        l1 *= cone / size;
        l2 *= cone / size;
      }
      f1.m_appliedImpulse = l1;
      Apply(f1, l1);
      if (two) {
        btMultiBodySolverConstraint& f2 = m_multiBodyFrictionContactConstraints[normal.m_frictionIndex + 1];
        f2.m_appliedImpulse = l2;
        Apply(f2, l2);
      }
    }
  }

  // An impulse on a row into the solver's velocity changes of both sides
  // (and, for a multibody, its velocities), as Bullet warm-starts a row.
  void Apply(const btMultiBodySolverConstraint& c, btScalar impulse) {
    if (impulse == 0.0) return;
    ApplySide(c.m_multiBodyA, c.m_jacAindex, c.m_deltaVelAindex, c.m_solverBodyIdA, c.m_contactNormal1,
              c.m_angularComponentA, impulse);
    ApplySide(c.m_multiBodyB, c.m_jacBindex, c.m_deltaVelBindex, c.m_solverBodyIdB, c.m_contactNormal2,
              c.m_angularComponentB, impulse);
  }
  // One side: a multibody, else a solver body (solver_body >= 0), else none.
  void ApplySide(btMultiBody* mb, int jac_index, int delta_vel_index, int solver_body, const btVector3& normal,
                 const btVector3& angular, btScalar impulse) {
    if (mb) {
      btScalar* dv = &m_data.m_deltaVelocitiesUnitImpulse[jac_index];
      mb->applyDeltaVeeMultiDof2(dv, impulse);
      applyDeltaVee(dv, impulse, delta_vel_index, mb->getNumDofs() + 6);
    } else if (solver_body >= 0) {
      btSolverBody& b = m_tmpSolverBodyPool[solver_body];
      b.internalApplyImpulse(normal * b.internalGetInvMass(), angular, impulse);
    }
  }

  // Motors and other non-contact rows start from their last impulses (on
  // their multibody sides, as Bullet does).
  void WarmStartNonContact(const btContactSolverInfo& info) {
    const bool warm = (info.m_solverMode & SOLVER_USE_ARTICULATED_WARMSTARTING) != 0;
    const btVector3 none(0, 0, 0);
    for (int i = 0; i < m_multiBodyNonContactConstraints.size(); ++i) {
      btMultiBodySolverConstraint& c = m_multiBodyNonContactConstraints[i];
      c.m_appliedImpulse =
          warm ? c.m_orgConstraint->getAppliedImpulse(c.m_orgDofIndex) * info.m_articulatedWarmstartingFactor : 0.0;
      if (c.m_appliedImpulse == 0.0) continue;
      ApplySide(c.m_multiBodyA, c.m_jacAindex, c.m_deltaVelAindex, -1, none, none, c.m_appliedImpulse);
      ApplySide(c.m_multiBodyB, c.m_jacBindex, c.m_deltaVelBindex, -1, none, none, c.m_appliedImpulse);
    }
  }

  // ---- rows from the shared inverse mass ----------------------------------

  // Contacts between robots, or a robot and a static object, with Coulomb
  // friction only: what ConvertManifold builds.
  bool CanBuild(const btPersistentManifold& m, const btContactSolverInfo& info) {
    if (info.m_solverMode & SOLVER_ENABLE_FRICTION_DIRECTION_CACHING) return false;
    for (const btCollisionObject* o : {m.getBody0(), m.getBody1()}) {
      if (o->hasAnisotropicFriction(btCollisionObject::CF_ANISOTROPIC_FRICTION |
                                    btCollisionObject::CF_ANISOTROPIC_ROLLING_FRICTION))
        return false;
      const btMultiBodyLinkCollider* link = btMultiBodyLinkCollider::upcast(o);
      if (link ? !InverseOf(*link->m_multiBody).ok : btRigidBody::upcast(o) != nullptr) return false;
    }
    for (int j = 0; j < m.getNumContacts(); ++j) {
      const btManifoldPoint& cp = m.getContactPoint(j);
      if (cp.m_combinedRollingFriction > 0 || cp.m_combinedSpinningFriction > 0 ||
          (cp.m_contactPointFlags & BT_CONTACT_FLAG_FRICTION_ANCHOR))
        return false;
    }
    return true;
  }

  // Where `mb`'s velocity changes live in this setup (Bullet's companion
  // id), allocated at its first row.
  int DeltaVelocityIndex(btMultiBody& mb) {
    int index = mb.getCompanionId();
    if (index < 0) {
      index = m_data.m_deltaVelocities.size();
      mb.setCompanionId(index);
      m_data.m_deltaVelocities.resize(index + 6 + mb.getNumDofs());
    }
    return index;
  }

  // What a multibody's rows are built from this setup: offsets in storage_
  // of its M^-1 (n x n), its bodies' Jacobians and rotations (MassMatrix).
  struct Inverse {
    bool ok = false;  // false: not HasInverseMass, or M not positive definite (Bullet builds its rows)
    std::size_t minv = 0, jacobians = 0, to_body = 0;
  };

  // `mb`'s, formed at its first row this setup.
  Inverse InverseOf(btMultiBody& mb) {
    const int index = DeltaVelocityIndex(mb);
    if (index >= static_cast<int>(slot_.size())) slot_.resize(index + 1, kNone);
    if (slot_[index] == kNone) {
      Inverse inv;
      if (HasInverseMass(mb)) {
        const std::size_t n = 6 + mb.getNumDofs(), bodies = 1 + mb.getNumLinks();
        inv.minv = storage_.size();
        inv.jacobians = inv.minv + n * n;
        inv.to_body = inv.jacobians + 6 * n * bodies;
        storage_.resize(inv.to_body + 9 * bodies);
        mass_.resize(n * n);
        MassMatrix(mb, scratch_, mass_.data(), storage_.data() + inv.jacobians, storage_.data() + inv.to_body);
        inv.ok = InvertSpd(mass_.data(), static_cast<int>(n), storage_.data() + inv.minv);
      }
      slot_[index] = inverses_.size();
      inverses_.push_back(inv);
    }
    return inverses_[slot_[index]];
  }

  // Appends one side of a row on `mb`: its Jacobian J (written by `fill`)
  // and the velocity change of a unit impulse along it, M^-1 J^T.
  template <class Fill>
  void AddSide(btMultiBody& mb, int& jac_index, int& delta_vel_index, Fill fill) {
    const int n = 6 + mb.getNumDofs();
    delta_vel_index = DeltaVelocityIndex(mb);
    const Inverse inv = InverseOf(mb);
    jac_index = m_data.m_jacobians.size();
    m_data.m_jacobians.resize(jac_index + n);
    m_data.m_deltaVelocitiesUnitImpulse.resize(jac_index + n);
    btScalar* jac = &m_data.m_jacobians[jac_index];
    fill(jac, inv);
    btScalar* delta = &m_data.m_deltaVelocitiesUnitImpulse[jac_index];
    const double* minv = storage_.data() + inv.minv;
    for (int i = 0; i < n; ++i) delta[i] = Dot(minv + static_cast<std::size_t>(i) * n, jac, n);  // M^-1 symmetric
  }

  static double Dot(const btScalar* a, const btScalar* b, int n) {
    double s = 0.0;
    for (int i = 0; i < n; ++i) s += a[i] * b[i];
    return s;
  }

  // Bodies, links and contact point of a contact row.
  static void InitContactRow(btMultiBodySolverConstraint& row, const btPersistentManifold& m, int body_a, int body_b,
                             int friction_index, btManifoldPoint& cp) {
    const btMultiBodyLinkCollider* a = btMultiBodyLinkCollider::upcast(m.getBody0());
    const btMultiBodyLinkCollider* b = btMultiBodyLinkCollider::upcast(m.getBody1());
    row.m_orgConstraint = nullptr;
    row.m_orgDofIndex = -1;
    row.m_solverBodyIdA = body_a;
    row.m_solverBodyIdB = body_b;
    row.m_multiBodyA = a ? a->m_multiBody : nullptr;
    row.m_linkA = a ? a->m_link : -1;
    row.m_multiBodyB = b ? b->m_multiBody : nullptr;
    row.m_linkB = b ? b->m_link : -1;
    row.m_frictionIndex = friction_index;
    row.m_originalContactPoint = &cp;
  }

  // One side of a contact row, at world point `at` of a multibody's `link`
  // or of a static solver body, along `dir` (the row's normal on side A,
  // its negative on side B): the row's fields of that side, and its share
  // of the row's effective inverse mass J M^-1 J^T and of the relative
  // velocity.
  struct Side {
    btScalar denom = 0.0, rel_vel = 0.0;
  };
  Side SetupSide(btMultiBody* mb, int link, int solver_body, const btVector3& at, const btVector3& dir, int& jac_index,
                 int& delta_vel_index, btVector3& relpos_cross_normal, btVector3& contact_normal,
                 btVector3& angular_component) {
    Side side;
    contact_normal = dir;
    if (!mb) {
      relpos_cross_normal = (at - m_tmpSolverBodyPool[solver_body].getWorldTransform().getOrigin()).cross(dir);
      angular_component.setZero();
      return side;
    }
    const int n = 6 + mb->getNumDofs();
    const btVector3& com = link < 0 ? mb->getBasePos() : mb->getLink(link).m_cachedWorldTransform.getOrigin();
    relpos_cross_normal = (at - com).cross(dir);
    AddSide(*mb, jac_index, delta_vel_index, [&](btScalar* jac, const Inverse& inv) {
      PointJacobian(storage_.data() + inv.jacobians, storage_.data() + inv.to_body, n, link + 1, com, at, dir, jac);
    });
    const btScalar* jac = &m_data.m_jacobians[jac_index];
    side.denom = Dot(jac, &m_data.m_deltaVelocitiesUnitImpulse[jac_index], n);
    side.rel_vel = Dot(mb->getVelocityVector(), jac, n);
    return side;
  }

  // A normal or friction row along `normal` (Bullet's
  // setupMultiBodyContactConstraint, for multibody and static sides).
  void SetupContactRow(btMultiBodySolverConstraint& row, const btVector3& normal, btManifoldPoint& cp,
                       const btContactSolverInfo& info, bool friction) {
    const btScalar dt = info.m_timeStep;
    btScalar cfm = friction ? info.m_frictionCFM : info.m_globalCfm;
    btScalar erp = friction ? info.m_frictionERP : info.m_erp2;
    if (!friction) {
      if (cp.m_contactPointFlags & (BT_CONTACT_FLAG_HAS_CONTACT_CFM | BT_CONTACT_FLAG_HAS_CONTACT_ERP)) {
        if (cp.m_contactPointFlags & BT_CONTACT_FLAG_HAS_CONTACT_CFM) cfm = cp.m_contactCFM;
        if (cp.m_contactPointFlags & BT_CONTACT_FLAG_HAS_CONTACT_ERP) erp = cp.m_contactERP;
      } else if (cp.m_contactPointFlags & BT_CONTACT_FLAG_CONTACT_STIFFNESS_DAMPING) {
        const btScalar denom = std::max<btScalar>(dt * cp.m_combinedContactStiffness1 + cp.m_combinedContactDamping1,
                                                  SIMD_EPSILON);
        cfm = btScalar(1) / denom;
        erp = dt * cp.m_combinedContactStiffness1 / denom;
      }
    }
    cfm *= btScalar(1) / dt;

    const Side a = SetupSide(row.m_multiBodyA, row.m_linkA, row.m_solverBodyIdA, cp.getPositionWorldOnA(), normal,
                             row.m_jacAindex, row.m_deltaVelAindex, row.m_relpos1CrossNormal, row.m_contactNormal1,
                             row.m_angularComponentA);
    const Side b = SetupSide(row.m_multiBodyB, row.m_linkB, row.m_solverBodyIdB, cp.getPositionWorldOnB(), -normal,
                             row.m_jacBindex, row.m_deltaVelBindex, row.m_relpos2CrossNormal, row.m_contactNormal2,
                             row.m_angularComponentB);
    const btScalar rel_vel = a.rel_vel + b.rel_vel;
    const btScalar d = a.denom + b.denom + cfm;
    row.m_jacDiagABInv = d > SIMD_EPSILON ? info.m_sor / d : 0.0;  // 0: a singular (redundant) row, disabled
    row.m_friction = cp.m_combinedFriction;

    btScalar velocity_error = -rel_vel;
    btScalar positional_error = 0.0;
    if (friction) {
      row.m_lowerLimit = -row.m_friction;
      row.m_upperLimit = row.m_friction;
    } else {
      const btScalar restitution =
          std::max<btScalar>(restitutionCurve(rel_vel, cp.m_combinedRestitution, info.m_restitutionVelocityThreshold),
                             0.0);
      velocity_error = restitution - rel_vel;
      const btScalar distance = cp.getDistance() + info.m_linearSlop;
      if (distance > 0) {
        velocity_error -= distance / dt;  // apart: may close the gap this step, no more
      } else {
        positional_error = -distance * erp / dt;
      }
      row.m_lowerLimit = 0;
      row.m_upperLimit = 1e10;
    }
    row.m_rhs = positional_error * row.m_jacDiagABInv + velocity_error * row.m_jacDiagABInv;
    row.m_rhsPenetration = 0.0;
    row.m_cfm = cfm * row.m_jacDiagABInv;
    row.m_appliedPushImpulse = 0.0;
    row.m_appliedImpulse = 0.0;

    // Warm start (normals; friction: WarmStartFriction): the last impulse,
    // scaled by the change of the target, unless that changed by 2x or more.
    if (!friction && (info.m_solverMode & SOLVER_USE_ARTICULATED_WARMSTARTING) && std::abs(cp.m_prevRHS) > 1e-5 &&
        cp.m_prevRHS < 2 * row.m_rhs && row.m_rhs < 2 * cp.m_prevRHS) {
      row.m_appliedImpulse = std::max<btScalar>(
          cp.m_appliedImpulse / cp.m_prevRHS * row.m_rhs * info.m_articulatedWarmstartingFactor, 0.0);
      Apply(row, row.m_appliedImpulse);
    }
  }

  // A manifold's rows (Bullet's convertMultiBodyContact, for what CanBuild
  // accepts): per point within the processing threshold a normal row and one
  // or two friction rows along Bullet's fixed tangents of the normal.
  void ConvertManifold(btPersistentManifold& m, const btContactSolverInfo& info) {
    auto* obj0 = const_cast<btCollisionObject*>(m.getBody0());
    auto* obj1 = const_cast<btCollisionObject*>(m.getBody1());
    const int body_a = btMultiBodyLinkCollider::upcast(obj0) ? -1 : getOrInitSolverBody(*obj0, info.m_timeStep);
    const int body_b = btMultiBodyLinkCollider::upcast(obj1) ? -1 : getOrInitSolverBody(*obj1, info.m_timeStep);
    const bool two = (info.m_solverMode & SOLVER_USE_2_FRICTION_DIRECTIONS) != 0;
    for (int j = 0; j < m.getNumContacts(); ++j) {
      btManifoldPoint& cp = m.getContactPoint(j);
      if (!(cp.getDistance() <= m.getContactProcessingThreshold())) {
        cp.m_appliedImpulse = 0;  // no warm start when it comes back
        cp.m_prevRHS = 0;
        continue;
      }
      const int normal_index = m_multiBodyNormalContactConstraints.size();
      btMultiBodySolverConstraint& normal = m_multiBodyNormalContactConstraints.expandNonInitializing();
      InitContactRow(normal, m, body_a, body_b, m_multiBodyFrictionContactConstraints.size(), cp);
      SetupContactRow(normal, cp.m_normalWorldOnB, cp, info, false);

      btPlaneSpace1(cp.m_normalWorldOnB, cp.m_lateralFrictionDir1, cp.m_lateralFrictionDir2);
      cp.m_lateralFrictionDir1.normalize();
      cp.m_lateralFrictionDir2.normalize();
      for (int k = 0; k < (two ? 2 : 1); ++k) {
        btMultiBodySolverConstraint& f = m_multiBodyFrictionContactConstraints.expandNonInitializing();
        InitContactRow(f, m, body_a, body_b, normal_index, cp);
        SetupContactRow(f, k == 0 ? cp.m_lateralFrictionDir1 : cp.m_lateralFrictionDir2, cp, info, true);
      }
      if (two && (info.m_solverMode & SOLVER_DISABLE_VELOCITY_DEPENDENT_FRICTION_DIRECTION))
        cp.m_contactPointFlags |= BT_CONTACT_FLAG_LATERAL_FRICTION_INITIALIZED;
    }
  }

  // A one-dof joint motor's row (btMultiBodyJointMotor::createConstraintRows
  // through btMultiBodyConstraint::fillMultiBodyConstraint): side A the unit
  // Jacobian of the joint's speed, side B (the same multibody) zero.
  void AddMotorRow(JointMotor& motor, const btContactSolverInfo& info) {
    if (!motor.Finalized() || motor.getMaxAppliedImpulse() == 0.0) return;
    btMultiBody& mb = *motor.getMultiBodyA();
    const btMultibodyLink& link = mb.getLink(motor.getLinkA());
    const int n = 6 + mb.getNumDofs();
    const int dof = 6 + link.m_dofOffset;
    btMultiBodySolverConstraint& row = m_multiBodyNonContactConstraints.expandNonInitializing();
    row.m_multiBodyA = row.m_multiBodyB = &mb;
    row.m_linkA = motor.getLinkA();
    row.m_linkB = motor.getLinkB();
    row.m_solverBodyIdA = row.m_solverBodyIdB = -1;
    row.m_originalContactPoint = nullptr;
    AddSide(mb, row.m_jacAindex, row.m_deltaVelAindex, [&](btScalar* jac, const Inverse&) {
      std::fill(jac, jac + n, 0.0);
      jac[dof] = 1.0;
    });
    AddSide(mb, row.m_jacBindex, row.m_deltaVelBindex,
            [&](btScalar* jac, const Inverse&) { std::fill(jac, jac + n, 0.0); });
    const btScalar d = m_data.m_deltaVelocitiesUnitImpulse[row.m_jacAindex + dof];
    row.m_jacDiagABInv = d > SIMD_EPSILON ? 1.0 / d : 0.0;
    const btScalar rel_vel = mb.getVelocityVector()[dof];
    row.m_friction = 0.0;
    row.m_appliedImpulse = 0.0;
    row.m_appliedPushImpulse = 0.0;
    row.m_rhs = 0.0 * row.m_jacDiagABInv + (motor.RowTarget(info.m_timeStep) - rel_vel) * row.m_jacDiagABInv;
    row.m_rhsPenetration = 0.0;
    row.m_cfm = 0.0;
    row.m_lowerLimit = -motor.getMaxAppliedImpulse();
    row.m_upperLimit = motor.getMaxAppliedImpulse();
    row.m_orgConstraint = &motor;
    row.m_orgDofIndex = 0;
    const btQuaternion& to_world = link.m_cachedWorldTransform.getRotation();
    if (link.m_jointType == btMultibodyLink::ePrismatic) {
      const btVector3 axis = quatRotate(to_world, link.m_axes[0].m_bottomVec);
      row.m_contactNormal1 = axis;
      row.m_contactNormal2 = -axis;
      row.m_relpos1CrossNormal.setZero();
      row.m_relpos2CrossNormal.setZero();
    } else {
      const btVector3 axis = quatRotate(to_world, link.m_axes[0].m_topVec);
      row.m_contactNormal1.setZero();
      row.m_contactNormal2.setZero();
      row.m_relpos1CrossNormal = axis;
      row.m_relpos2CrossNormal = -axis;
    }
  }

  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  const bool shared_;
  std::vector<std::size_t> slot_;  // per delta-velocity index: that multibody's entry in inverses_, or kNone
  std::vector<Inverse> inverses_;
  std::vector<double> storage_;    // what inverses_ point to, column-major
  std::vector<double> mass_;       // scratch: one M
  MassScratch scratch_;
};

}  // namespace

std::unique_ptr<btMultiBodyConstraintSolver> MakeContactSolver(bool shared_inverse_mass) {
  return std::make_unique<ContactSolver>(shared_inverse_mass);
}

}  // namespace formation::internal
