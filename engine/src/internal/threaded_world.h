// Internal to formation_engine_bullet: the engine's btMultiBodyDynamicsWorld
// and collision dispatcher, which step one world on several threads with
// the same result, bit for bit, as on one.
//
// What runs in parallel, and why the result cannot depend on it:
// - Per multibody (each touches only its own state, with scratch memory of
//   its thread's own): predicting positions, forward kinematics, the
//   articulated-body pass, applying the solved velocity change and
//   integrating positions. Bullet runs the same calls on each body in the
//   same order; only the interleaving of bodies changes.
// - Per pair of overlapping objects, the narrowphase (contact points): each
//   pair writes only its own algorithm and manifolds. What the pairs share,
//   the dispatcher's pools and its list of manifolds, is taken under a lock;
//   a manifold made or released in the parallel pass is noted with the pair
//   that made it, and the list is then put back in the order a serial pass
//   would have left it (which decides the order of contacts in the solver).
// - Per solver batch: the islands (groups of bodies that touch) are cut
//   into batches as Bullet cuts them, of about m_minimumSolverBatchSize
//   rows on one thread and finer on several (so that the threads share
//   them evenly; islands share no row, so the cut changes no result);
//   each batch is solved whole by one thread's solver, and a solver keeps
//   nothing from one batch to the next. A batch that touches a
//   moving (kinematic) obstacle, which several islands may share, is solved
//   on the calling thread after the others.
//   (Bullet's polyhedral clipping bumps write-only statistics counters,
//   gExpectedNbTests and its kin, without a lock; nothing reads them.)
// What stays serial: the broadphase, building the islands, the constraint
// sort, rigid bodies (the engine has only static and kinematic ones).
// With SOLVER_RANDMIZE_ORDER every batch is solved in order on the world's
// own solver, whose random sequence runs through them all, as in Bullet.
// The engine's multibodies use Bullet's Euler integration (not RK4).
#pragma once

#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>

#include <functional>
#include <memory>

#include "formation/engine/bullet_engine.h"
#include "internal/workers.h"

namespace formation::internal {

// Bullet's dispatcher, its narrowphase run on `workers` (which must outlive it).
std::unique_ptr<btCollisionDispatcher> MakeDispatcher(btCollisionConfiguration* config, Workers& workers);

// A multibody world whose per-body work and batches run on `workers`.
// `make_solver` makes a solver like `solver` for each thread beyond the
// first (the world owns those; `solver` stays the caller's).
std::unique_ptr<btMultiBodyDynamicsWorld> MakeMultiBodyWorld(
    btCollisionDispatcher* dispatcher, btBroadphaseInterface* broadphase, btMultiBodyConstraintSolver* solver,
    btCollisionConfiguration* config, Workers& workers,
    const std::function<std::unique_ptr<btMultiBodyConstraintSolver>()>& make_solver);

// What the parallel parts of a world's steps have done so far (for tests).
struct ThreadingCounts {
  long long parallel_pair_passes = 0;  // narrowphases run on several threads
  long long manifolds_made = 0;        // in those passes
  long long manifolds_released = 0;    // in those passes
  long long reorders = 0;              // passes after which the manifold list was put back in serial order
  long long parallel_batches = 0;      // solver batches solved on the workers
  long long shared_batches = 0;        // solver batches solved after them, on the calling thread
  long long fine_cuts = 0;             // steps whose batches were cut finer than Bullet's
};
// Zero for a world or dispatcher not made here.
ThreadingCounts Counts(const btMultiBodyDynamicsWorld& world);

// An engine's Bullet world (BulletEngine names this its friend).
struct EngineAccess {
  static const btMultiBodyDynamicsWorld& World(const BulletEngine& engine);
};

}  // namespace formation::internal
