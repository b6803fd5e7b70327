// Internal to formation_engine_bullet: the joint-space mass matrix of a
// btMultiBody and its inverse, for building constraint rows.
#pragma once

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <Eigen/Core>
#include <vector>

namespace formation::internal {

// True when MassMatrix handles `mb`: a moving (not fixed, not kinematic)
// base and revolute, prismatic or fixed joints, none of them kinematic.
bool HasInverseMass(const btMultiBody& mb);

// Scratch of FactorMass, reused from call to call (no allocation once the
// largest multibody has been seen).
struct MassScratch {
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  // A body's velocity (angular, then linear, body axes) is from_base times
  // the base's coordinates plus, per joint between it and the base, that
  // joint's column times its speed.
  std::vector<Mat6> from_base;    // per body
  std::vector<Eigen::Matrix3d> to_body;  // per body: world to body axes
  std::vector<int> first, count;  // per body: its joint columns in column/coordinate
  std::vector<Vec6> column;
  std::vector<int> coordinate;    // of each column: 6 + the joint's dof offset
};

// The joint-space mass matrix M of `mb` in the generalized coordinates of
// Bullet's constraint rows: the base's angular velocity and its centre of
// mass's velocity (world axes), then the joint speeds; n = 6 +
// mb.getNumDofs(), column-major into `mass` (n x n). Built as the sum over
// bodies of J^T diag(I, m) J, each body's velocity Jacobian J propagated
// from its parent's the way Bullet propagates velocities, at the
// configuration of the last articulated-body pass (the step's start).
// If `jacobians` is not null it receives, per body b (0 the base, 1 + i
// link i), J_b: 6 x n column-major at jacobians + 6 n b; `to_body` (if not
// null) each body's world-to-body rotation, 3 x 3 column-major at
// to_body + 9 b. A point p of body b then moves at n . v(p) = (J_b^T w) . u
// along a world direction n, with w = (r x R n, R n), R the rotation and r
// = R (p - the body's centre of mass): a constraint row's Jacobian, as
// btMultiBody::fillContactJacobianMultiDof gives it. Requires
// HasInverseMass(mb).
void MassMatrix(const btMultiBody& mb, MassScratch& scratch, double* mass, double* jacobians = nullptr,
                double* to_body = nullptr);

// The Jacobian of a row along world direction `dir` at world point `at` of
// body `body`, its centre of mass at `com`, from MassMatrix's `jacobians`
// and `to_body`: out = J_b^T w (n entries).
void PointJacobian(const double* jacobians, const double* to_body, int n, int body, const btVector3& com,
                   const btVector3& at, const btVector3& dir, double* out);

// inverse = a^-1 for a symmetric positive definite n x n matrix `a`
// (column-major; its lower triangle is overwritten by its Cholesky factor
// L, a = L L^T, and inverse = L^-T L^-1). False if `a` is not positive
// definite. With M, column k of M^-1 is the velocity change of a unit
// impulse along coordinate k: what btMultiBody::calcAccelerationDeltasMultiDof
// computes by an articulated-body pass. (Written out rather than Eigen's
// LLT: at a robot's sizes this is 20 % faster alone and makes the whole
// step 6 % faster; BENCHMARKS.md, "Row setup".)
bool InvertSpd(double* a, int n, double* inverse);

}  // namespace formation::internal
