// Internal to formation_engine_bullet: the constraint solver of the engine's
// worlds: Bullet's multibody solver with each contact's friction in its
// wheel's (or part's) frame, solved as one block inside the Coulomb disc or
// ellipse, warm-started, and, optionally, its rows built from one inverse
// mass matrix per robot. Needs two friction directions
// (SOLVER_USE_2_FRICTION_DIRECTIONS, which MakeWorld sets); with one it is
// Bullet's solver.
#pragma once

#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>

#include <memory>

namespace formation::internal {

// Bullet's one-dof joint velocity motor, with the row target it aims for
// readable, so that the engine's solver can build the motor's row itself.
class JointMotor final : public btMultiBodyJointMotor {
 public:
  using btMultiBodyJointMotor::btMultiBodyJointMotor;
  // The joint speed the row drives to, as btMultiBodyJointMotor computes it:
  // kp erp (q* - q) / dt + qdot + kd (qdot* - qdot), within +-rhs clamp.
  double RowTarget(double time_step) const;
  // Allocates the motor's Jacobian and impulse storage once the multibody
  // is final, as createConstraintRows does; false: it cannot (no row).
  bool Finalized();
};

// shared_inverse_mass: build contact and JointMotor rows of robots from one
// inverse mass matrix per robot and step (internal/mass_matrix.h) instead of Bullet's
// articulated-body pass per row; the same rows to rounding. Rows this
// cannot build (rolling or spinning friction, a moving rigid body on the
// other side, other constraints) are left to Bullet.
std::unique_ptr<btMultiBodyConstraintSolver> MakeContactSolver(bool shared_inverse_mass);

}  // namespace formation::internal
