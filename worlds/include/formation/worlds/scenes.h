// Worlds built in code, shared by tests and benchmarks (no file to find).
#pragma once

#include "formation/worlds/world_spec.h"

namespace formation {

// A chain of num_robots TurtleBot3 Burgers (v_max 0.22 m/s, w_max 2.84 rad/s)
// named r0 .. r{N-1}: r0 drives straight at 0.1 m/s; each r_i (i >= 1)
// follows r_{i-1} with l-psi, q_d = (0.5 m, +-2 pi/3, the sign alternating so
// the chain zig-zags behind r0), the first-order lyapunov law with
// Lambda = diag(0.1, 0.1), an ideal sensor and d = 0.05 m. The chain starts
// in formation at cruise: every follower at q = q_d from where r_{i-1} starts,
// heading along +x at 0.1 m/s, gamma_bar(0) = (-0.1, 0). Slow gains because
// an l-psi chain is string-unstable: errors grow down the chain (see
// scenes.cc). Perturb a pose to study convergence. 1 ms step, 100 Hz log.
// Throws std::invalid_argument when num_robots < 1 or duration <= 0.
WorldSpec ChainScene(int num_robots, double duration);

// The paper's simulation 1 as worlds/paper/sim1_first_order.yaml states it
// (see that file for what the paper leaves open): d = 10, the leader straight
// at 10 units/s, the follower at (-10, 150, 0), q_d = (200, 2 pi/3), the
// published first-order law with Lambda = diag(10, 10), 30 s at 1 ms, log at 100 Hz.
WorldSpec PaperSim1Scene();

}  // namespace formation
