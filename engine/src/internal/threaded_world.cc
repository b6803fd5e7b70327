#include "internal/threaded_world.h"

#include <BulletCollision/BroadphaseCollision/btOverlappingPairCache.h>
#include <BulletCollision/CollisionDispatch/btSimulationIslandManager.h>
#include <BulletCollision/CollisionShapes/btCollisionShape.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyInplaceSolverIslandCallback.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <algorithm>
#include <mutex>
#include <numeric>
#include <unordered_map>
#include <vector>

namespace formation::internal {
namespace {

// Items per range of the parallel loops: about 20-50 us of work a range (a
// body's dynamics costs a few us, a pair's contact points and an object's
// bounds a fraction of one), well above the 2-7 us a hand-off to a second
// thread costs, so that a world of ten robots stays on one thread, where
// the hand-offs would cost more than they save (BENCHMARKS.md, "One world
// on several threads").
constexpr int kBodyGrain = 16;
constexpr int kPairGrain = 64;
constexpr int kObjectGrain = 128;

// On several threads, where Bullet's cut (m_minimumSolverBatchSize, 128
// rows) gives more than one batch, the batches are cut finer, so that the
// threads share them evenly: about kBatchesPerThread batches a thread, of
// kMinBatchRows rows or more (some 700 rows at 100 robots: 5 batches of
// Bullet's, 16 of these on two threads). A smaller world keeps Bullet's
// single batch (70 rows at ten robots), solved on one thread: a hand-off
// would cost more than it saves. Islands share no row, so where the cut
// falls changes no result (ThreadedStep compares one thread, cut as Bullet
// cuts, with two and four, cut finer, bit for bit).
constexpr int kBatchesPerThread = 8;
constexpr int kMinBatchRows = 16;

// The rows (manifolds and constraints) after which a batch is closed, for
// a step of `rows` on `threads` threads.
int BatchRows(const btContactSolverInfo& info, int rows, int threads) {
  const int bullet = info.m_minimumSolverBatchSize;
  if (threads == 1 || (info.m_solverMode & SOLVER_RANDMIZE_ORDER) || rows <= bullet) return bullet;
  return std::min(std::max(rows / (kBatchesPerThread * threads), kMinBatchRows), bullet);
}

// ---- the narrowphase ------------------------------------------------------

// The pair being processed on this thread, while the narrowphase runs in
// parallel (-1 otherwise).
thread_local int t_pair = -1;

class ThreadedDispatcher final : public btCollisionDispatcher {
 public:
  ThreadedDispatcher(btCollisionConfiguration* config, Workers& workers)
      : btCollisionDispatcher(config), workers_(workers) {}

  btPersistentManifold* getNewManifold(const btCollisionObject* b0, const btCollisionObject* b1) override {
    if (!parallel_) return btCollisionDispatcher::getNewManifold(b0, b1);
    std::lock_guard<std::mutex> lock(mutex_);
    btPersistentManifold* m = btCollisionDispatcher::getNewManifold(b0, b1);
    const int id = static_cast<int>(before_.size() + ops_.size());
    made_[m] = id;
    ops_.push_back({t_pair, id, m, true});
    ++counts.manifolds_made;
    return m;
  }

  void releaseManifold(btPersistentManifold* m) override {
    if (!parallel_) {
      btCollisionDispatcher::releaseManifold(m);
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    int id;
    if (auto it = made_.find(m); it != made_.end()) {
      id = it->second;  // made in this pass
      made_.erase(it);
    } else {
      if (before_index_.empty())
        for (std::size_t i = 0; i < before_.size(); ++i) before_index_[before_[i]] = static_cast<int>(i);
      id = before_index_.at(m);
    }
    ops_.push_back({t_pair, id, nullptr, false});
    ++counts.manifolds_released;
    btCollisionDispatcher::releaseManifold(m);
  }

  void* allocateCollisionAlgorithm(int size) override {
    if (!parallel_) return btCollisionDispatcher::allocateCollisionAlgorithm(size);
    std::lock_guard<std::mutex> lock(mutex_);
    return btCollisionDispatcher::allocateCollisionAlgorithm(size);
  }

  void freeCollisionAlgorithm(void* p) override {
    if (!parallel_) {
      btCollisionDispatcher::freeCollisionAlgorithm(p);
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    btCollisionDispatcher::freeCollisionAlgorithm(p);
  }

  // Bullet's pass (btCollisionPairCallback over the pair array, in order)
  // with the pairs shared out among the threads.
  void dispatchAllCollisionPairs(btOverlappingPairCache* cache, const btDispatcherInfo& info,
                                 btDispatcher* dispatcher) override {
    btBroadphasePairArray& pairs = cache->getOverlappingPairArray();
    const int n = pairs.size();
    if (workers_.size() == 1 || n <= kPairGrain || info.m_deterministicOverlappingPairs) {
      btCollisionDispatcher::dispatchAllCollisionPairs(cache, info, dispatcher);
      return;
    }
    before_.assign(m_manifoldsPtr.size() ? &m_manifoldsPtr[0] : nullptr,
                   m_manifoldsPtr.size() ? &m_manifoldsPtr[0] + m_manifoldsPtr.size() : nullptr);
    ops_.clear();
    made_.clear();
    before_index_.clear();
    btNearCallback callback = getNearCallback();
    parallel_ = true;
    workers_.For(n, kPairGrain, [&](int begin, int end, int) {
      for (int i = begin; i < end; ++i) {
        t_pair = i;
        callback(pairs[i], *this, info);
      }
      t_pair = -1;
    });
    parallel_ = false;
    ++counts.parallel_pair_passes;
    if (!ops_.empty()) {
      RestoreSerialOrder();
      ++counts.reorders;
    }
  }

  ThreadingCounts counts;

 private:
  struct Op {
    int pair;                   // the pair whose processing made the change
    int id;                     // the manifold: its index in before_, or before_.size() + its op's index
    btPersistentManifold* made; // a manifold made (nullptr: one released)
    bool make;
  };

  // Replays the pass's changes to the manifold list pair by pair, in pair
  // order, as btCollisionDispatcher makes them (a new manifold at the end;
  // a released one's place taken by the last), and lays the list out so.
  void RestoreSerialOrder() {
    std::stable_sort(ops_.begin(), ops_.end(), [](const Op& a, const Op& b) { return a.pair < b.pair; });
    const std::size_t ids = before_.size() + ops_.size();
    std::vector<btPersistentManifold*> of(ids, nullptr);
    std::copy(before_.begin(), before_.end(), of.begin());
    std::vector<int> order(before_.size());
    std::iota(order.begin(), order.end(), 0);
    std::vector<int> at(ids, -1);
    std::iota(at.begin(), at.begin() + static_cast<std::ptrdiff_t>(before_.size()), 0);
    for (const Op& op : ops_) {
      if (op.make) {
        of[op.id] = op.made;
        at[op.id] = static_cast<int>(order.size());
        order.push_back(op.id);
      } else {
        const int p = at[op.id];
        order[p] = order.back();
        at[order[p]] = p;
        order.pop_back();
        at[op.id] = -1;
      }
    }
    btAssert(static_cast<int>(order.size()) == m_manifoldsPtr.size());
    for (int i = 0; i < m_manifoldsPtr.size(); ++i) {
      m_manifoldsPtr[i] = of[order[i]];
      m_manifoldsPtr[i]->m_index1a = i;
    }
  }

  Workers& workers_;
  bool parallel_ = false;
  std::mutex mutex_;
  std::vector<btPersistentManifold*> before_;  // the manifold list before the pass
  std::vector<Op> ops_;
  std::unordered_map<btPersistentManifold*, int> made_;          // made in the pass and still there
  std::unordered_map<btPersistentManifold*, int> before_index_;  // before_, inverted (on the first release)
};

// ---- islands and batches --------------------------------------------------

// What one call of solveMultiBodyGroup is given.
struct Batch {
  btAlignedObjectArray<btCollisionObject*> bodies;
  btAlignedObjectArray<btPersistentManifold*> manifolds;
  btAlignedObjectArray<btTypedConstraint*> constraints;
  btAlignedObjectArray<btMultiBodyConstraint*> mb_constraints;
  bool shared = false;  // touches an object other batches may touch (a kinematic body)
};

bool Kinematic(const btCollisionObject* o) { return o && o->isKinematicObject(); }

// Cuts the islands into solver batches as Bullet 3.24's
// MultiBodyInplaceSolverIslandCallback does, and keeps them for the world
// to solve, instead of solving each as it fills. It also fixes two faults
// of Bullet's:
// - unsplit (setSplitIslands(false), islandId = -1) Bullet passes the count
//   of typed constraints as the count of multibody constraints, so every
//   btMultiBodyJointMotor and joint limit is silently skipped;
// - split, it finds each island's constraints by scanning all of them from
//   the start, O(islands x constraints) per step: at 1000 robots that scan
//   costs as much as the physics. Here islands, which Bullet hands over in
//   increasing id with the constraints sorted by island, are matched with a
//   cursor (a rescan only if an id ever comes out of order).
struct IslandCallback final : public MultiBodyInplaceSolverIslandCallback {
  using MultiBodyInplaceSolverIslandCallback::MultiBodyInplaceSolverIslandCallback;

  void setup(btContactSolverInfo* info, btTypedConstraint** constraints, int num_constraints,
             btMultiBodyConstraint** mb_constraints, int num_mb_constraints, btIDebugDraw* debug) override {
    MultiBodyInplaceSolverIslandCallback::setup(info, constraints, num_constraints, mb_constraints, num_mb_constraints,
                                                debug);
    typed_cursor_ = mb_cursor_ = 0;
    last_island_ = -1;
    count = 0;
  }

  void processIsland(btCollisionObject** bodies, int num_bodies, btPersistentManifold** manifolds, int num_manifolds,
                     int island_id) override {
    if (island_id < 0) {
      for (int i = 0; i < num_bodies; ++i) m_bodies.push_back(bodies[i]);
      for (int i = 0; i < num_manifolds; ++i) m_manifolds.push_back(manifolds[i]);
      for (int i = 0; i < m_numConstraints; ++i) m_constraints.push_back(m_sortedConstraints[i]);
      for (int i = 0; i < m_numMultiBodyConstraints; ++i) m_multiBodyConstraints.push_back(m_multiBodySortedConstraints[i]);
      Flush();
      return;
    }
    if (island_id < last_island_) typed_cursor_ = mb_cursor_ = 0;  // out of order: rescan
    last_island_ = island_id;
    for (int i = 0; i < num_bodies; ++i)
      if (!(bodies[i]->getInternalType() & btCollisionObject::CO_SOFT_BODY)) m_bodies.push_back(bodies[i]);
    for (int i = 0; i < num_manifolds; ++i) m_manifolds.push_back(manifolds[i]);
    while (typed_cursor_ < m_numConstraints && btGetConstraintIslandId2(m_sortedConstraints[typed_cursor_]) < island_id)
      ++typed_cursor_;
    while (typed_cursor_ < m_numConstraints &&
           btGetConstraintIslandId2(m_sortedConstraints[typed_cursor_]) == island_id)
      m_constraints.push_back(m_sortedConstraints[typed_cursor_++]);
    while (mb_cursor_ < m_numMultiBodyConstraints && mb_islands[mb_cursor_] < island_id) ++mb_cursor_;
    while (mb_cursor_ < m_numMultiBodyConstraints && mb_islands[mb_cursor_] == island_id)
      m_multiBodyConstraints.push_back(m_multiBodySortedConstraints[mb_cursor_++]);
    if (m_multiBodyConstraints.size() + m_constraints.size() + m_manifolds.size() > batch_rows) Flush();
  }

  // Closes the batch being filled (Bullet's processConstraints, which
  // solves it there).
  void Flush() {
    if (count == static_cast<int>(batches.size())) batches.emplace_back();
    Batch& b = batches[count++];
    b.bodies.copyFromArray(m_bodies);
    b.manifolds.copyFromArray(m_manifolds);
    b.constraints.copyFromArray(m_constraints);
    b.mb_constraints.copyFromArray(m_multiBodyConstraints);
    m_bodies.resize(0);
    m_manifolds.resize(0);
    m_constraints.resize(0);
    m_multiBodyConstraints.resize(0);
    b.shared = false;
    for (int i = 0; i < b.manifolds.size() && !b.shared; ++i)
      b.shared = Kinematic(b.manifolds[i]->getBody0()) || Kinematic(b.manifolds[i]->getBody1());
    for (int i = 0; i < b.constraints.size() && !b.shared; ++i)
      b.shared = Kinematic(&b.constraints[i]->getRigidBodyA()) || Kinematic(&b.constraints[i]->getRigidBodyB());
  }

  void Solve(const Batch& b, btMultiBodyConstraintSolver& solver, btDispatcher* dispatcher) const {
    auto* bodies = const_cast<btCollisionObject**>(b.bodies.size() ? &b.bodies[0] : nullptr);
    auto* manifolds = const_cast<btPersistentManifold**>(b.manifolds.size() ? &b.manifolds[0] : nullptr);
    auto* constraints = const_cast<btTypedConstraint**>(b.constraints.size() ? &b.constraints[0] : nullptr);
    auto* mb = const_cast<btMultiBodyConstraint**>(b.mb_constraints.size() ? &b.mb_constraints[0] : nullptr);
    solver.solveMultiBodyGroup(bodies, b.bodies.size(), manifolds, b.manifolds.size(), constraints,
                               b.constraints.size(), mb, b.mb_constraints.size(), *m_solverInfo, m_debugDrawer,
                               dispatcher);
  }

  std::vector<Batch> batches;  // the first `count` are this step's
  int count = 0;
  int batch_rows = 128;  // a batch is closed once it holds more (BatchRows, set each step)
  const int* mb_islands = nullptr;  // the island of each sorted multibody constraint

 private:
  int typed_cursor_ = 0, mb_cursor_ = 0, last_island_ = -1;
};

// ---- the world ------------------------------------------------------------

struct Scratch {
  btAlignedObjectArray<btScalar> r;
  btAlignedObjectArray<btVector3> v;
  btAlignedObjectArray<btMatrix3x3> m;
  btAlignedObjectArray<btQuaternion> world_to_local;
  btAlignedObjectArray<btVector3> local_origin;
  // The frames for b's collider transforms, sized as Bullet sizes its own.
  void Frames(const btMultiBody& b) {
    world_to_local.resize(b.getNumLinks() + 1);
    local_origin.resize(b.getNumLinks() + 1);
  }
};

bool Sleeping(const btMultiBody& b) {
  if (b.getBaseCollider() && b.getBaseCollider()->getActivationState() == ISLAND_SLEEPING) return true;
  for (int l = 0; l < b.getNumLinks(); ++l)
    if (b.getLink(l).m_collider && b.getLink(l).m_collider->getActivationState() == ISLAND_SLEEPING) return true;
  return false;
}

// btMultiBodyDynamicsWorld (Bullet 3.24, BT_USE_VIRTUAL_CLEARFORCES_AND_GRAVITY)
// with its per-body loops and its batches on the workers. Each per-body
// loop below makes, for each body, the calls Bullet's loops of that phase
// make, in the same order; where Bullet runs two loops over all bodies in
// a row with nothing between them that reads another body, they are one.
class MultiBodyWorld final : public btMultiBodyDynamicsWorld {
 public:
  MultiBodyWorld(btCollisionDispatcher* dispatcher, btBroadphaseInterface* broadphase,
                 btMultiBodyConstraintSolver* solver, btCollisionConfiguration* config, Workers& workers,
                 const std::function<std::unique_ptr<btMultiBodyConstraintSolver>()>& make_solver)
      : btMultiBodyDynamicsWorld(dispatcher, broadphase, solver, config), workers_(workers) {
    delete m_solverMultiBodyIslandCallback;
    callback_ = new IslandCallback(solver, dispatcher);
    m_solverMultiBodyIslandCallback = callback_;
    scratch_.resize(static_cast<std::size_t>(workers.size()));
    solvers_.push_back(solver);
    for (int i = 1; i < workers.size(); ++i) {
      own_.push_back(make_solver());
      solvers_.push_back(own_.back().get());
    }
  }

 protected:
  void applyGravity() override {
    btDiscreteDynamicsWorld::applyGravity();
    ForEachBody([this](btMultiBody& b, Scratch&) {
      if (Sleeping(b)) return;
      b.addBaseForce(m_gravity * b.getBaseMass());
      for (int l = 0; l < b.getNumLinks(); ++l) b.addLinkForce(l, m_gravity * b.getLinkMass(l));
    });
  }

  void clearForces() override {
    btDiscreteDynamicsWorld::clearForces();
    ForEachBody([](btMultiBody& b, Scratch&) {
      if (!Sleeping(b)) b.clearForcesAndTorques();
    });
  }

  void predictUnconstraintMotion(btScalar dt) override {
    btDiscreteDynamicsWorld::predictUnconstraintMotion(dt);
    ForEachMovingBody([dt](btMultiBody& b, Scratch& s) {
      b.predictPositionsMultiDof(dt);
      s.Frames(b);
      b.updateCollisionObjectInterpolationWorldTransforms(s.world_to_local, s.local_origin);
    });
  }

  void solveConstraints(btContactSolverInfo& info) override {
    // solveExternalForces: constraints sorted by island, then per body
    // forward kinematics, constraint forces cleared, the articulated-body
    // pass (no body reads another's state in between).
    m_sortedConstraints.resize(m_constraints.size());
    for (int i = 0; i < m_constraints.size(); ++i) m_sortedConstraints[i] = m_constraints[i];
    m_sortedConstraints.quickSort(Typed());
    // Bullet's quickSort on the island ids, each id read once instead of at
    // every comparison: the same comparisons, so the same order.
    const int num_mb = m_multiBodyConstraints.size();
    keyed_.resize(num_mb);
    for (int i = 0; i < num_mb; ++i)
      keyed_[i] = {btGetMultiBodyConstraintIslandId(m_multiBodyConstraints[i]), m_multiBodyConstraints[i]};
    keyed_.quickSort(ByIsland());
    m_sortedMultiBodyConstraints.resize(num_mb);
    islands_.resize(num_mb);
    for (int i = 0; i < num_mb; ++i) {
      m_sortedMultiBodyConstraints[i] = keyed_[i].constraint;
      islands_[i] = keyed_[i].island;
    }
    callback_->mb_islands = num_mb ? &islands_[0] : nullptr;
    callback_->batch_rows =
        BatchRows(info, getDispatcher()->getNumManifolds() + m_sortedConstraints.size() + num_mb, workers_.size());
    counts.fine_cuts += callback_->batch_rows < info.m_minimumSolverBatchSize;
    ForEachBody([this, &info](btMultiBody& b, Scratch& s) {
      b.forwardKinematics(s.world_to_local, s.local_origin);
      b.clearConstraintForces();
      if (Sleeping(b)) return;
      b.computeAccelerationsArticulatedBodyAlgorithmMultiDof(info.m_timeStep, s.r, s.v, s.m, false,
                                                             getSolverInfo().m_jointFeedbackInWorldSpace,
                                                             getSolverInfo().m_jointFeedbackInJointFrame);
    });
    callback_->setup(&info, m_sortedConstraints.size() ? &m_sortedConstraints[0] : nullptr, m_sortedConstraints.size(),
                     m_sortedMultiBodyConstraints.size() ? &m_sortedMultiBodyConstraints[0] : nullptr,
                     m_sortedMultiBodyConstraints.size(), getDebugDrawer());
    m_constraintSolver->prepareSolve(getNumCollisionObjects(), getDispatcher()->getNumManifolds());

    // The islands, cut into batches (the last, partial one as Bullet's
    // solveInternalConstraints closes it), then solved.
    m_islandManager->buildAndProcessIslands(getDispatcher(), getCollisionWorld(), callback_);
    callback_->Flush();
    SolveBatches(info);
    m_constraintSolver->allSolved(info, m_debugDrawer);

    // solveInternalConstraints' per-body part.
    ForEachBody([this, &info](btMultiBody& b, Scratch& s) {
      if (!Sleeping(b) && b.internalNeedsJointFeedback() && !b.isUsingRK4Integration())
        b.computeAccelerationsArticulatedBodyAlgorithmMultiDof(info.m_timeStep, s.r, s.v, s.m, true,
                                                               getSolverInfo().m_jointFeedbackInWorldSpace,
                                                               getSolverInfo().m_jointFeedbackInJointFrame);
      b.processDeltaVeeMultiDof2();
    });
  }

  // btCollisionWorld::updateAabbs: the objects' bounds computed in
  // parallel, then handed to the broadphase in order.
  void updateAabbs() override {
    const int n = m_collisionObjects.size();
    bounds_.resize(2 * n);
    const btVector3 margin(gContactBreakingThreshold, gContactBreakingThreshold, gContactBreakingThreshold);
    const bool continuous = getDispatchInfo().m_useContinuous;
    workers_.For(n, kObjectGrain, [&](int begin, int end, int) {
      for (int i = begin; i < end; ++i) {
        const btCollisionObject* o = m_collisionObjects[i];
        if (!(m_forceUpdateAllAabbs || o->isActive())) continue;
        btVector3& lo = bounds_[2 * i];
        btVector3& hi = bounds_[2 * i + 1];
        o->getCollisionShape()->getAabb(o->getWorldTransform(), lo, hi);
        lo -= margin;
        hi += margin;
        if (continuous && o->getInternalType() == btCollisionObject::CO_RIGID_BODY && !o->isStaticOrKinematicObject()) {
          btVector3 lo2, hi2;
          o->getCollisionShape()->getAabb(o->getInterpolationWorldTransform(), lo2, hi2);
          lo.setMin(lo2 - margin);
          hi.setMax(hi2 + margin);
        }
      }
    });
    for (int i = 0; i < n; ++i) {
      btCollisionObject* o = m_collisionObjects[i];
      if (!(m_forceUpdateAllAabbs || o->isActive())) continue;
      const btVector3& lo = bounds_[2 * i];
      const btVector3& hi = bounds_[2 * i + 1];
      if (o->isStaticObject() || (hi - lo).length2() < btScalar(1e12))
        m_broadphasePairCache->setAabb(o->getBroadphaseHandle(), lo, hi, m_dispatcher1);
      else
        o->setActivationState(DISABLE_SIMULATION);  // Bullet's answer to an overflowing AABB
    }
  }

  void integrateTransforms(btScalar dt) override {
    btDiscreteDynamicsWorld::integrateTransforms(dt);
    ForEachMovingBody([dt](btMultiBody& b, Scratch& s) {
      b.addSplitV();
      if (!b.isPosUpdated()) {
        b.stepPositionsMultiDof(dt);
      } else {
        btScalar* buffer = const_cast<btScalar*>(b.getVelocityVector());
        buffer += 6 + b.getNumDofs() + b.getNumDofs() * b.getNumDofs();
        b.stepPositionsMultiDof(1, nullptr, buffer);
        b.setPosUpdated(false);
      }
      s.Frames(b);
      b.updateCollisionObjectWorldTransforms(s.world_to_local, s.local_origin);
      b.substractSplitV();
    });
  }

 private:
  struct Typed {
    bool operator()(const btTypedConstraint* a, const btTypedConstraint* b) const {
      return btGetConstraintIslandId2(a) < btGetConstraintIslandId2(b);
    }
  };
  struct Keyed {
    int island;
    btMultiBodyConstraint* constraint;
  };
  struct ByIsland {
    bool operator()(const Keyed& a, const Keyed& b) const { return a.island < b.island; }
  };

  template <class F>
  void ForEachBody(const F& f) {
    workers_.For(m_multiBodies.size(), kBodyGrain, [&](int begin, int end, int slot) {
      Scratch& s = scratch_[static_cast<std::size_t>(slot)];
      for (int i = begin; i < end; ++i) f(*m_multiBodies[i], s);
    });
  }

  // For the position loops: f on each awake body; a sleeping one is
  // stopped instead, as Bullet's loops stop it.
  template <class F>
  void ForEachMovingBody(const F& f) {
    ForEachBody([&f](btMultiBody& b, Scratch& s) {
      if (Sleeping(b))
        b.clearVelocities();
      else
        f(b, s);
    });
  }

  void SolveBatches(const btContactSolverInfo& info) {
    IslandCallback& cb = *callback_;
    if (workers_.size() == 1 || (info.m_solverMode & SOLVER_RANDMIZE_ORDER)) {
      for (int i = 0; i < cb.count; ++i) cb.Solve(cb.batches[i], *m_multiBodyConstraintSolver, getDispatcher());
      return;
    }
    free_.clear();
    for (int i = 0; i < cb.count; ++i)
      if (!cb.batches[i].shared) free_.push_back(i);
    workers_.For(static_cast<int>(free_.size()), 1, [&](int begin, int end, int slot) {
      for (int i = begin; i < end; ++i)
        cb.Solve(cb.batches[free_[i]], *solvers_[static_cast<std::size_t>(slot)], getDispatcher());
    });
    for (int i = 0; i < cb.count; ++i)
      if (cb.batches[i].shared) cb.Solve(cb.batches[i], *m_multiBodyConstraintSolver, getDispatcher());
    counts.parallel_batches += static_cast<long long>(free_.size());
    counts.shared_batches += cb.count - static_cast<long long>(free_.size());
  }

 public:
  ThreadingCounts counts;  // the batch fields

 private:

  Workers& workers_;
  IslandCallback* callback_;  // owned by the base (m_solverMultiBodyIslandCallback)
  std::vector<Scratch> scratch_;  // per thread
  std::vector<btMultiBodyConstraintSolver*> solvers_;  // per thread: the world's, then own_
  std::vector<std::unique_ptr<btMultiBodyConstraintSolver>> own_;
  std::vector<int> free_;  // this step's batches that touch no shared object
  btAlignedObjectArray<Keyed> keyed_;  // this step's multibody constraints with their islands, sorted
  btAlignedObjectArray<int> islands_;  // the islands of m_sortedMultiBodyConstraints
  btAlignedObjectArray<btVector3> bounds_;  // per collision object: AABB min, max
};

}  // namespace

std::unique_ptr<btCollisionDispatcher> MakeDispatcher(btCollisionConfiguration* config, Workers& workers) {
  return std::make_unique<ThreadedDispatcher>(config, workers);
}

ThreadingCounts Counts(const btMultiBodyDynamicsWorld& world) {
  ThreadingCounts c;
  if (const auto* w = dynamic_cast<const MultiBodyWorld*>(&world)) c = w->counts;
  if (const auto* d = dynamic_cast<const ThreadedDispatcher*>(world.getDispatcher())) {
    c.parallel_pair_passes = d->counts.parallel_pair_passes;
    c.manifolds_made = d->counts.manifolds_made;
    c.manifolds_released = d->counts.manifolds_released;
    c.reorders = d->counts.reorders;
  }
  return c;
}

std::unique_ptr<btMultiBodyDynamicsWorld> MakeMultiBodyWorld(
    btCollisionDispatcher* dispatcher, btBroadphaseInterface* broadphase, btMultiBodyConstraintSolver* solver,
    btCollisionConfiguration* config, Workers& workers,
    const std::function<std::unique_ptr<btMultiBodyConstraintSolver>()>& make_solver) {
  return std::make_unique<MultiBodyWorld>(dispatcher, broadphase, solver, config, workers, make_solver);
}

}  // namespace formation::internal
