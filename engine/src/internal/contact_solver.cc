#include "internal/contact_solver.h"

#include <BulletCollision/NarrowPhaseCollision/btPersistentManifold.h>
#include <BulletDynamics/ConstraintSolver/btSolverBody.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "internal/bullet_robot.h"
#include "internal/coulomb.h"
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

// ---- friction directions -----------------------------------------------------
//
// Coulomb friction is isotropic: the ground resists a sliding contact with
// mu N against the slip, whichever way it slides. Bullet 3.24 lays each
// multibody contact's two friction rows along btPlaneSpace1(normal), on flat
// ground the world's x and y axes, and solves them as two rows from the same
// velocity, each with its own effective mass, then scales the pair back into
// the disc |f| <= mu N (resolveConeFrictionConstraintRows). The limit is a
// disc, but the step inside it is not: a wheel is light along its rolling
// direction (it spins) and heavy across it, so in world axes the per-row
// steps point the friction off the slip, by an amount that depends on the
// heading. A stopped burger pushed along the world's diagonal slid against
// 0.71 mu N of friction, along an axis against mu N; a 4-wheel skid steer
// commanded to spin turned at heading-dependent rates. Here, instead:
// - a wheel's rows lie in the wheel's own frame: t1 its rolling direction
//   (axle x normal; Gazebo and ODE's fdir1), t2 its axle projected on the
//   tangent plane, with their own coefficients, mu along t1 and mu2 (the
//   surface's lateral_friction) along t2; any other contact's rows (casters, chassis,
//   robot-robot, obstacles) lie along the axes of the robot part's own frame
//   projected on the tangent plane, with mu both ways;
// - the pair is one 2-D block: each iteration solves the contact's 2x2
//   system exactly and, when that impulse leaves the disc (ellipse), the
//   boundary point where the slip left opposes the friction (maximal
//   dissipation; CoulombImpulse, internal/coulomb.h).
// The rows turn with the robot, and for an isotropic surface the block's
// solution does not depend on the basis at all: the same scene at any
// heading gives the same motion to rounding
// (tests/engine/contact_solver_test.cc).
//
// Warm starting: Bullet 3.24's multibody solver, with articulated warm
// starting on, starts each step's normal contact impulses and motor impulses
// from the last step's, but every friction impulse from zero. A robot
// rolling in a turn leans on its wheels' friction steadily (the centripetal
// force, the casters' drag), so with few iterations that friction never
// builds up in full. This solver also starts the friction pair from the last
// step's, scaled like the normals and kept inside the friction ellipse of
// the normal's warm start. Between steps a point keeps its friction impulse
// as a world vector, stored in the point's btPlaneSpace1 axes (they depend
// on the normal only, and Bullet keeps the lateral impulses, not the
// directions, when it replaces a point): each step re-expresses it in the
// rows' new directions.

// The robot part of a collision object (its ColliderTag), for child `index`
// of a compound, if it is a robot's.
const PartKind* PartOf(const btCollisionObject* o, int index) {
  const auto* tag = static_cast<const ColliderTag*>(o->getUserPointer());
  if (!tag || tag->kind != ColliderTag::Kind::kRobot || !tag->parts || tag->parts->empty()) return nullptr;
  const std::vector<PartKind>& parts = *tag->parts;
  return index >= 0 && index < static_cast<int>(parts.size()) ? &parts[index] : &parts.front();
}

// The world axle of a wheel (a robot's wheel part on a revolute link), or
// false.
bool WheelAxle(const btCollisionObject* o, int index, btVector3& axle) {
  const btMultiBodyLinkCollider* link = btMultiBodyLinkCollider::upcast(o);
  const PartKind* part = PartOf(o, index);
  if (!link || link->m_link < 0 || !part || *part != PartKind::kWheel) return false;
  const btMultibodyLink& l = link->m_multiBody->getLink(link->m_link);
  if (l.m_jointType != btMultibodyLink::eRevolute) return false;
  axle = quatRotate(l.m_cachedWorldTransform.getRotation(), l.m_axes[0].m_topVec);
  return true;
}

// The friction rows of a contact point: their directions and coefficients.
struct FrictionFrame {
  btVector3 t1, t2;  // unit, orthogonal, in the tangent plane
  btScalar mu1 = 0.0, mu2 = 0.0;
};

FrictionFrame FrameOf(const btPersistentManifold& m, const btManifoldPoint& cp) {
  const btVector3& n = cp.m_normalWorldOnB;
  FrictionFrame f;
  f.mu1 = f.mu2 = cp.m_combinedFriction;
  btVector3 axle;
  if (WheelAxle(m.getBody0(), cp.m_index0, axle) || WheelAxle(m.getBody1(), cp.m_index1, axle)) {
    const btVector3 rolling = axle.cross(n);
    if (rolling.length2() > 0.01) {  // the axle more than ~6 degrees off the normal
      f.t1 = rolling.normalized();
      f.t2 = n.cross(f.t1);
      if (const auto* surface = static_cast<const SurfaceSpec*>(cp.m_userPersistentData))
        f.mu2 = surface->lateral_friction.value_or(surface->friction);
      return f;
    }
  }
  // The axes of the moving side's frame (body 0 unless it is static),
  // projected on the tangent plane: x, or y when x is within 30 degrees of
  // the normal.
  const btCollisionObject* side = m.getBody0()->isStaticOrKinematicObject() ? m.getBody1() : m.getBody0();
  const btMatrix3x3& axes = side->getWorldTransform().getBasis();
  btVector3 u = axes.getColumn(0) - n * n.dot(axes.getColumn(0));
  if (u.length2() < 0.25) u = axes.getColumn(1) - n * n.dot(axes.getColumn(1));
  f.t1 = u.normalized();
  f.t2 = n.cross(f.t1);
  return f;
}

// Sets a point's friction directions for this step and re-expresses its
// last friction impulse (kept in its btPlaneSpace1 axes) along them.
FrictionFrame OrientFriction(const btPersistentManifold& m, btManifoldPoint& cp) {
  const FrictionFrame f = FrameOf(m, cp);
  btVector3 p, q;
  btPlaneSpace1(cp.m_normalWorldOnB, p, q);
  const btVector3 last = cp.m_appliedImpulseLateral1 * p + cp.m_appliedImpulseLateral2 * q;
  cp.m_appliedImpulseLateral1 = last.dot(f.t1);
  cp.m_appliedImpulseLateral2 = last.dot(f.t2);
  cp.m_lateralFrictionDir1 = f.t1;
  cp.m_lateralFrictionDir2 = f.t2;
  return f;
}

// Building the rows is most of a step: per row, Bullet solves the robot's
// articulated-body equations once for the velocity change of a unit impulse
// along the row's Jacobian J, M^-1 J^T, 11 times per burger and step (three
// contacts of three rows, two wheel motors). With shared_inverse_mass the
// solver forms and inverts each robot's mass matrix once per step instead
// (MassMatrix, InvertSpd) and builds contact and JointMotor rows from M^-1,
// one product with it per side of a row. Every other field of a row is
// computed as Bullet's setupMultiBodyContactConstraint and
// btMultiBodyJointMotor::createConstraintRows compute it. Manifolds and
// constraints it does not cover go to Bullet's row setup, in the same order,
// with the same friction directions.
class ContactSolver final : public btMultiBodyConstraintSolver {
 public:
  explicit ContactSolver(bool shared_inverse_mass) : shared_(shared_inverse_mass) {}

 protected:
  btScalar solveGroupCacheFriendlySetup(btCollisionObject** bodies, int num_bodies, btPersistentManifold** manifolds,
                                        int num_manifolds, btTypedConstraint** constraints, int num_constraints,
                                        const btContactSolverInfo& info, btIDebugDraw* debug) override {
    const btScalar r = btMultiBodyConstraintSolver::solveGroupCacheFriendlySetup(
        bodies, num_bodies, manifolds, num_manifolds, constraints, num_constraints, info, debug);
    if (Pairs(info)) {
      SetUpPairs(info);
      if (info.m_solverMode & SOLVER_USE_ARTICULATED_WARMSTARTING) WarmStartFriction(info);
    }
    return r;
  }

  void convertContacts(btPersistentManifold** manifolds, int num_manifolds, const btContactSolverInfo& info) override {
    if (!(info.m_solverMode & SOLVER_USE_2_FRICTION_DIRECTIONS)) {  // one friction row: Bullet's, as it is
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
      } else if (shared_ && CanBuild(*m)) {
        ConvertManifold(*m, info);
      } else {
        ConvertManifoldWithBullet(*m, info);
      }
    }
    m_data.m_solverBodyPool = &m_tmpSolverBodyPool;
    m_data.m_fixedBodyId = m_fixedBodyId;
    for (int i = 0; i < m_tmpNumMultiBodyConstraints; ++i) {
      btMultiBodyConstraint* c = m_tmpMultiBodyConstraints[i];
      auto* motor = shared_ && c->getConstraintType() == MULTIBODY_CONSTRAINT_1DOF_JOINT_MOTOR
                        ? dynamic_cast<JointMotor*>(c)
                        : nullptr;
      if (motor && InverseOf(*motor->getMultiBodyA()).ok) {
        AddMotorRow(*motor, info);
      } else {
        c->createConstraintRows(m_multiBodyNonContactConstraints, m_data, info);
      }
    }
    WarmStartNonContact(info);
  }

  // Bullet's multibody iteration (btMultiBodyConstraintSolver::
  // solveSingleIteration: rigid bodies' rows, joint rows, normals, spinning
  // and rolling friction, friction) with two changes. Each contact's
  // friction pair is one block (SolveFrictionPair) instead of
  // resolveConeFrictionConstraintRows. And the joint rows (wheel motors,
  // limits, joint friction) come after the contacts, not before, so that a
  // step ends with them met: both orders converge to the same impulses, but
  // with few iterations the rows solved last are the ones met, and a wheel's
  // rolling-direction friction and its motor both act on the wheel's light
  // spin. Motors last, a burger turning at 0.5 rad/s stays within 0.19 mm
  // of the unicycle arc over 10 s at 4 iterations; motors first, 1.2 mm.
  btScalar solveSingleIteration(int iteration, btCollisionObject** bodies, int num_bodies,
                                btPersistentManifold** manifolds, int num_manifolds, btTypedConstraint** constraints,
                                int num_constraints, const btContactSolverInfo& info, btIDebugDraw* debug) override {
    if (!Pairs(info))
      return btMultiBodyConstraintSolver::solveSingleIteration(iteration, bodies, num_bodies, manifolds, num_manifolds,
                                                               constraints, num_constraints, info, debug);
    btScalar residual = btSequentialImpulseConstraintSolver::solveSingleIteration(
        iteration, bodies, num_bodies, manifolds, num_manifolds, constraints, num_constraints, info, debug);
    auto note = [&residual](btScalar r) { residual = std::max(residual, r * r); };
    if (iteration < info.m_numIterations) SolveContacts(note);
    const int non_contact = m_multiBodyNonContactConstraints.size();
    for (int j = 0; j < non_contact; ++j) {
      btMultiBodySolverConstraint& c = m_multiBodyNonContactConstraints[iteration & 1 ? j : non_contact - 1 - j];
      note(resolveSingleConstraintRowGeneric(c));
      Moved(c);
    }
    return residual;
  }

  template <class Note>
  void SolveContacts(Note& note) {
    for (int j = 0; j < m_multiBodyNormalContactConstraints.size(); ++j) {
      btMultiBodySolverConstraint& c = m_multiBodyNormalContactConstraints[j];
      note(resolveSingleConstraintRowGeneric(c));
      Moved(c);
    }
    for (int j = 0; j < m_multiBodySpinningFrictionContactConstraints.size(); ++j) {
      btMultiBodySolverConstraint& c = m_multiBodySpinningFrictionContactConstraints[j];
      const btScalar normal = m_multiBodyNormalContactConstraints[c.m_frictionIndex].m_appliedImpulse;
      if (!(normal > 0.0)) continue;
      c.m_lowerLimit = -c.m_friction * normal;
      c.m_upperLimit = c.m_friction * normal;
      note(resolveSingleConstraintRowGeneric(c));
      Moved(c);
    }
    for (int j = 0; j + 1 < m_multiBodyTorsionalFrictionContactConstraints.size(); j += 2) {
      btMultiBodySolverConstraint& a = m_multiBodyTorsionalFrictionContactConstraints[j];
      btMultiBodySolverConstraint& b = m_multiBodyTorsionalFrictionContactConstraints[j + 1];
      const btScalar normal = m_multiBodyNormalContactConstraints[a.m_frictionIndex].m_appliedImpulse;
      if (!(normal > 0.0) || a.m_frictionIndex != b.m_frictionIndex) continue;
      for (btMultiBodySolverConstraint* c : {&a, &b}) {
        c->m_lowerLimit = -c->m_friction * normal;
        c->m_upperLimit = c->m_friction * normal;
      }
      note(resolveConeFrictionConstraintRows(a, b));
      Moved(a);
    }
    for (std::size_t p = 0; p < pairs_.size(); ++p) note(SolveFrictionPair(p));
  }

  // Bullet's write-back, then each point's friction impulse into its
  // btPlaneSpace1 axes (OrientFriction reads it from there next step).
  btScalar solveGroupCacheFriendlyFinish(btCollisionObject** bodies, int num_bodies,
                                         const btContactSolverInfo& info) override {
    const btScalar r = btMultiBodyConstraintSolver::solveGroupCacheFriendlyFinish(bodies, num_bodies, info);
    if (info.m_solverMode & SOLVER_USE_2_FRICTION_DIRECTIONS) {
      for (int i = 0; i < m_multiBodyNormalContactConstraints.size(); ++i) {
        auto* cp = static_cast<btManifoldPoint*>(m_multiBodyNormalContactConstraints[i].m_originalContactPoint);
        const btVector3 impulse =
            cp->m_appliedImpulseLateral1 * cp->m_lateralFrictionDir1 + cp->m_appliedImpulseLateral2 * cp->m_lateralFrictionDir2;
        btPlaneSpace1(cp->m_normalWorldOnB, cp->m_lateralFrictionDir1, cp->m_lateralFrictionDir2);
        cp->m_appliedImpulseLateral1 = impulse.dot(cp->m_lateralFrictionDir1);
        cp->m_appliedImpulseLateral2 = impulse.dot(cp->m_lateralFrictionDir2);
      }
    }
    return r;
  }

 private:
  // Two friction rows per contact, solved as a pair (the engine's settings).
  static bool Pairs(const btContactSolverInfo& info) {
    return (info.m_solverMode & SOLVER_USE_2_FRICTION_DIRECTIONS) &&
           !(info.m_solverMode & SOLVER_DISABLE_IMPLICIT_CONE_FRICTION);
  }

  static void Moved(const btMultiBodySolverConstraint& c) {
    if (c.m_multiBodyA) c.m_multiBodyA->setPosUpdated(false);
    if (c.m_multiBodyB) c.m_multiBodyB->setPosUpdated(false);
  }

  // ---- friction pairs -------------------------------------------------------

  // A contact's two friction rows (m_multiBodyFrictionContactConstraints[2p],
  // [2p + 1]) and their 2x2 inverse effective mass, cfm included.
  struct FrictionPair {
    Eigen::Matrix2d K = Eigen::Matrix2d::Identity();
  };

  void SetUpPairs(const btContactSolverInfo& info) {
    const int rows = m_multiBodyFrictionContactConstraints.size();
    pairs_.resize(static_cast<std::size_t>(rows / 2));
    for (std::size_t p = 0; p < pairs_.size(); ++p) {
      const btMultiBodySolverConstraint& a = m_multiBodyFrictionContactConstraints[2 * static_cast<int>(p)];
      const btMultiBodySolverConstraint& b = m_multiBodyFrictionContactConstraints[2 * static_cast<int>(p) + 1];
      Eigen::Matrix2d& K = pairs_[p].K;
      // Each row's diagonal as Bullet's row setup has it (J M^-1 J^T + cfm,
      // times 1 / m_sor); 0 for a disabled row.
      K(0, 0) = a.m_jacDiagABInv > 0.0 ? info.m_sor / a.m_jacDiagABInv : 0.0;
      K(1, 1) = b.m_jacDiagABInv > 0.0 ? info.m_sor / b.m_jacDiagABInv : 0.0;
      K(0, 1) = K(1, 0) = Coupling(a, b);
    }
  }

  // J_a M^-1 J_b^T over both sides of two rows at the same contact point.
  btScalar Coupling(const btMultiBodySolverConstraint& a, const btMultiBodySolverConstraint& b) const {
    btScalar s = 0.0;
    if (a.m_multiBodyA) {
      s += Dot(&m_data.m_jacobians[a.m_jacAindex], &m_data.m_deltaVelocitiesUnitImpulse[b.m_jacAindex],
               a.m_multiBodyA->getNumDofs() + 6);
    } else if (a.m_solverBodyIdA >= 0) {
      const btSolverBody& body = m_tmpSolverBodyPool[a.m_solverBodyIdA];
      s += (a.m_contactNormal1 * body.internalGetInvMass()).dot(b.m_contactNormal1) +
           a.m_relpos1CrossNormal.dot(b.m_angularComponentA);
    }
    if (a.m_multiBodyB) {
      s += Dot(&m_data.m_jacobians[a.m_jacBindex], &m_data.m_deltaVelocitiesUnitImpulse[b.m_jacBindex],
               a.m_multiBodyB->getNumDofs() + 6);
    } else if (a.m_solverBodyIdB >= 0) {
      const btSolverBody& body = m_tmpSolverBodyPool[a.m_solverBodyIdB];
      s += (a.m_contactNormal2 * body.internalGetInvMass()).dot(b.m_contactNormal2) +
           a.m_relpos2CrossNormal.dot(b.m_angularComponentB);
    }
    return s;
  }

  // The velocity a row's target leaves (positive: the contact still slips
  // along the row), softened by the row's cfm: J v - target + cfm lambda.
  btScalar Residual(const btMultiBodySolverConstraint& c) {
    btScalar dv = 0.0;
    if (c.m_multiBodyA) {
      dv += Dot(&m_data.m_jacobians[c.m_jacAindex], &m_data.m_deltaVelocities[c.m_deltaVelAindex],
                c.m_multiBodyA->getNumDofs() + 6);
    } else if (c.m_solverBodyIdA >= 0) {
      btSolverBody& body = m_tmpSolverBodyPool[c.m_solverBodyIdA];
      dv += c.m_contactNormal1.dot(body.internalGetDeltaLinearVelocity()) +
            c.m_relpos1CrossNormal.dot(body.internalGetDeltaAngularVelocity());
    }
    if (c.m_multiBodyB) {
      dv += Dot(&m_data.m_jacobians[c.m_jacBindex], &m_data.m_deltaVelocities[c.m_deltaVelBindex],
                c.m_multiBodyB->getNumDofs() + 6);
    } else if (c.m_solverBodyIdB >= 0) {
      btSolverBody& body = m_tmpSolverBodyPool[c.m_solverBodyIdB];
      dv += c.m_contactNormal2.dot(body.internalGetDeltaLinearVelocity()) +
            c.m_relpos2CrossNormal.dot(body.internalGetDeltaAngularVelocity());
    }
    // Bullet's row update is (rhs - lambda cfm - dv jacDiagABInv): this
    // times -1 / jacDiagABInv.
    return dv - (c.m_rhs - c.m_appliedImpulse * c.m_cfm) / c.m_jacDiagABInv;
  }

  // One contact's friction: the pair's impulse that stops its slip, or the
  // point of the ellipse mu_i N where the slip left opposes it, with the
  // other rows as they stand (CoulombImpulse); N the normal's impulse now.
  btScalar SolveFrictionPair(std::size_t p) {
    btMultiBodySolverConstraint& a = m_multiBodyFrictionContactConstraints[2 * static_cast<int>(p)];
    btMultiBodySolverConstraint& b = m_multiBodyFrictionContactConstraints[2 * static_cast<int>(p) + 1];
    const btScalar normal = m_multiBodyNormalContactConstraints[a.m_frictionIndex].m_appliedImpulse;
    const btScalar limit_a = a.m_friction * std::max<btScalar>(normal, 0.0);
    const btScalar limit_b = b.m_friction * std::max<btScalar>(normal, 0.0);
    a.m_lowerLimit = -limit_a, a.m_upperLimit = limit_a;
    b.m_lowerLimit = -limit_b, b.m_upperLimit = limit_b;
    const Eigen::Vector2d now(a.m_appliedImpulse, b.m_appliedImpulse);
    Eigen::Vector2d next = Eigen::Vector2d::Zero();  // no normal force (a point apart): no friction
    if (limit_a > 0.0 || limit_b > 0.0) {
      const Eigen::Matrix2d& K = pairs_[p].K;
      // A disabled row (jacDiagABInv 0, no effective mass) gets no impulse.
      const bool on_a = a.m_jacDiagABInv > 0.0, on_b = b.m_jacDiagABInv > 0.0;
      const Eigen::Vector2d slip(on_a ? Residual(a) : 0.0, on_b ? Residual(b) : 0.0);
      next = CoulombImpulse(K, slip - K * now, on_a ? limit_a : 0.0, on_b ? limit_b : 0.0);
    }
    const Eigen::Vector2d delta = next - now;
    a.m_appliedImpulse = next(0);
    b.m_appliedImpulse = next(1);
    Apply(a, delta(0));
    Apply(b, delta(1));
    Moved(a);
    // Bullet's measure of the change: the velocity it made along the rows.
    return (a.m_jacDiagABInv > 0.0 ? delta(0) / a.m_jacDiagABInv : 0.0) +
           (b.m_jacDiagABInv > 0.0 ? delta(1) / b.m_jacDiagABInv : 0.0);
  }

  // ---- warm starts ----------------------------------------------------------

  void WarmStartFriction(const btContactSolverInfo& info) {
    for (int i = 0; i < m_multiBodyNormalContactConstraints.size(); ++i) {
      const btMultiBodySolverConstraint& normal = m_multiBodyNormalContactConstraints[i];
      if (!(normal.m_appliedImpulse > 0.0)) continue;  // a new or changed contact: no warm start
      const auto* cp = static_cast<const btManifoldPoint*>(normal.m_originalContactPoint);
      btMultiBodySolverConstraint& f1 = m_multiBodyFrictionContactConstraints[normal.m_frictionIndex];
      btMultiBodySolverConstraint& f2 = m_multiBodyFrictionContactConstraints[normal.m_frictionIndex + 1];
      const Eigen::Vector2d last(cp->m_appliedImpulseLateral1, cp->m_appliedImpulseLateral2);
      const Eigen::Vector2d start = ScaleIntoEllipse(last * info.m_articulatedWarmstartingFactor,
                                                     f1.m_friction * normal.m_appliedImpulse,
                                                     f2.m_friction * normal.m_appliedImpulse);
      f1.m_appliedImpulse = start(0);
      f2.m_appliedImpulse = start(1);
      Apply(f1, start(0));
      Apply(f2, start(1));
    }
  }

  // An impulse on a row into the solver's velocity changes of both sides
  // (and, for a multibody, its velocities), as Bullet applies a row's.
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
  bool CanBuild(const btPersistentManifold& m) {
    for (const btCollisionObject* o : {m.getBody0(), m.getBody1()}) {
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
  // accepts): per point within the processing threshold a normal row and two
  // friction rows along the point's FrictionFrame.
  void ConvertManifold(btPersistentManifold& m, const btContactSolverInfo& info) {
    auto* obj0 = const_cast<btCollisionObject*>(m.getBody0());
    auto* obj1 = const_cast<btCollisionObject*>(m.getBody1());
    const int body_a = btMultiBodyLinkCollider::upcast(obj0) ? -1 : getOrInitSolverBody(*obj0, info.m_timeStep);
    const int body_b = btMultiBodyLinkCollider::upcast(obj1) ? -1 : getOrInitSolverBody(*obj1, info.m_timeStep);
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

      const FrictionFrame frame = OrientFriction(m, cp);
      for (int k = 0; k < 2; ++k) {
        btMultiBodySolverConstraint& f = m_multiBodyFrictionContactConstraints.expandNonInitializing();
        InitContactRow(f, m, body_a, body_b, normal_index, cp);
        SetupContactRow(f, k == 0 ? frame.t1 : frame.t2, cp, info, true);
        f.m_friction = k == 0 ? frame.mu1 : frame.mu2;
      }
      if (info.m_solverMode & SOLVER_DISABLE_VELOCITY_DEPENDENT_FRICTION_DIRECTION)
        cp.m_contactPointFlags |= BT_CONTACT_FLAG_LATERAL_FRICTION_INITIALIZED;
    }
  }

  // The same with Bullet's row setup (setupMultiBodyContactConstraint, an
  // articulated-body pass per row), for every manifold ConvertManifold does
  // not take: convertMultiBodyContact's rows in its order (normal, spinning
  // and rolling friction on the manifold's first point, friction), the
  // friction and rolling-friction rows along the point's FrictionFrame
  // instead of btPlaneSpace1. (Collision objects' anisotropic-friction flags
  // and friction direction caching, which the engine never sets, are not
  // read: a surface's lateral_friction is the anisotropy.)
  void ConvertManifoldWithBullet(btPersistentManifold& m, const btContactSolverInfo& info) {
    auto* obj0 = const_cast<btCollisionObject*>(m.getBody0());
    auto* obj1 = const_cast<btCollisionObject*>(m.getBody1());
    const btMultiBodyLinkCollider* link0 = btMultiBodyLinkCollider::upcast(obj0);
    const btMultiBodyLinkCollider* link1 = btMultiBodyLinkCollider::upcast(obj1);
    const int body_a = link0 ? -1 : getOrInitSolverBody(*obj0, info.m_timeStep);
    const int body_b = link1 ? -1 : getOrInitSolverBody(*obj1, info.m_timeStep);
    bool rolling = true;  // Bullet: rolling and spinning friction on one point per manifold
    for (int j = 0; j < m.getNumContacts(); ++j) {
      btManifoldPoint& cp = m.getContactPoint(j);
      if (!(cp.getDistance() <= m.getContactProcessingThreshold())) {
        cp.m_appliedImpulse = 0;
        cp.m_prevRHS = 0;
        continue;
      }
      btScalar relaxation = info.m_sor;
      const int normal_index = m_multiBodyNormalContactConstraints.size();
      btMultiBodySolverConstraint& normal = m_multiBodyNormalContactConstraints.expandNonInitializing();
      InitContactRow(normal, m, body_a, body_b, -1, cp);
      setupMultiBodyContactConstraint(normal, cp.m_normalWorldOnB, cp.m_appliedImpulse, cp, info, relaxation, false);
      normal.m_frictionIndex = m_multiBodyFrictionContactConstraints.size();

      const FrictionFrame frame = OrientFriction(m, cp);
      if (rolling) {
        if (cp.m_combinedSpinningFriction > 0)
          addMultiBodySpinningFrictionConstraint(cp.m_normalWorldOnB, &m, normal_index, cp,
                                                 cp.m_combinedSpinningFriction, obj0, obj1, relaxation, info);
        if (cp.m_combinedRollingFriction > 0) {
          addMultiBodyTorsionalFrictionConstraint(frame.t1, &m, normal_index, cp, cp.m_combinedRollingFriction, obj0,
                                                  obj1, relaxation, info);
          addMultiBodyTorsionalFrictionConstraint(frame.t2, &m, normal_index, cp, cp.m_combinedRollingFriction, obj0,
                                                  obj1, relaxation, info);
        }
        rolling = false;
      }
      addMultiBodyFrictionConstraint(frame.t1, cp.m_appliedImpulseLateral1, &m, normal_index, cp, obj0, obj1,
                                     relaxation, info)
          .m_friction = frame.mu1;
      addMultiBodyFrictionConstraint(frame.t2, cp.m_appliedImpulseLateral2, &m, normal_index, cp, obj0, obj1,
                                     relaxation, info)
          .m_friction = frame.mu2;
      if (info.m_solverMode & SOLVER_DISABLE_VELOCITY_DEPENDENT_FRICTION_DIRECTION)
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
  std::vector<FrictionPair> pairs_;  // per contact point of this setup, in friction-row order
  MassScratch scratch_;
};

}  // namespace

std::unique_ptr<btMultiBodyConstraintSolver> MakeContactSolver(bool shared_inverse_mass) {
  return std::make_unique<ContactSolver>(shared_inverse_mass);
}

}  // namespace formation::internal
