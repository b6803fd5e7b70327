# The paper's simulation 3 (section 4.3, figures 10-12): the second-order law
# (22)-(28) in the leader-obstacle formation. The follower keeps l-psi to its
# leader; when its sensor sees the moving, accelerating obstacle within the
# trigger range it switches to l-l with (leader, obstacle as a virtual
# leader), desired (l13, l23) = (400, 400), and back to l-psi when that
# target stops being feasible (below) or the obstacle leaves the view or
# the release range. Paper's units, ideal kinematic engine.
#
# Stated by the paper: q_d = (l13, l23) = (400, 400), gains as in simulation
# 2 (K = diag(1, 2), k_eps = 1, gamma = 4, theta_hat(0) = (1, 2, 3),
# eps(0) = 1, r = e' + e); the switch to leader-obstacle when the follower
# detects the obstacle and back when it leaves the follower's view (section
# 3.3); the two leaders of an l-l formation never farther apart than
# l13 + l23 (section 2.1.2). Claimed: both errors -> 0 in < 4 s, settling
# about 3.5 s, no overshoot; theta_hat bounded and converging.
#
# Not stated by the paper, chosen here:
# - d = 20 (5 % of 400) for the follower, a 0.1 ms step, 50 s, logged at
#   100 Hz, seed 1 (nothing here is random).
# - The leader (d = 0, its axle centre is what the sensor ranges) starts at
#   the origin heading along x and drives straight at 20 units/s from the
#   start. The follower starts in formation with it: point C at l = 400,
#   psi = 2 pi/3 (behind and to the left, C = (-200, 346.4)), heading along
#   x, moving at 20 units/s.
# - The obstacle (radius 30, only drawn: no contact on this engine) starts at
#   (-50, 750), 150 ahead of and 404 above C, 431 from it, heading -0.25 rad
#   (14 degrees below the x axis) in a straight line: 20.6 units/s, speeding
#   up at 0.1 units/s^2 for 10 s (to 21.6), then braking at 2 units/s^2 for
#   10 s (to 1.6 units/s at 20 s), then holding 1.6 units/s (the paper's
#   "accelerated moving obstacle"). It closes on C at about 5 units/s and
#   comes within the trigger range at 4.33 s; after 20 s the formation
#   leaves it behind.
# - The follower's sensor: ideal (no noise, bias, latency or dropouts),
#   sampling at every step, no range limit, a 240-degree field of view
#   centred on its heading (fov 4 pi/3: the paper's "visual scope" is not
#   given); rates are differences of successive samples.
# - Switching: trigger at 410 (so the leader-obstacle formation starts 10
#   units from its desired l23 and 0 from l13, the error scale simulation 2
#   converges from), release when the obstacle is seen beyond 600 or leaves
#   the view, at least 1 s in a mode before the next switch.
# - Feasibility: the triangle leader-obstacle-follower with sides (400, 400)
#   exists only while the sensor's leader-obstacle distance is at most
#   l13 + l23 = 800. Past 800 by more than feasibility_margin = 0.8 (0.1 %
#   of 800) the link releases leader-obstacle mode with reason
#   infeasible_target, and does not enter it again with that obstacle until
#   the distance is back below 799.2. The paper states the condition but
#   no rule for when it fails. Here the distance passes 800 at 37.10 s and
#   grows at about 10 units/s; the follower is released at 37.18 s. A larger
#   margin holds the infeasible target longer, and the l-l law, chasing it,
#   drives the follower into the singularity of G (with 8: released at
#   37.89 s, after 0.67 s near-singular).
# - The avoidance formation uses the same law and gains as the l-psi one;
#   each mode starts from theta_hat(0) = (1, 2, 3), eps(0) = 1 and keeps its
#   own theta_hat and eps across switches (eps decays only while its mode
#   runs). Before and after avoiding: l-psi with (400, 2 pi/3).
# - variant mapped: u = G^-1 (K r + V_R), as in simulation 2 (the printed
#   form diverges at psi_d = 2 pi/3); no leakage (sigma = 0); the laws'
#   singular_sine 0.05 and min_range 0.001 at their defaults.
# - No disturbance and no model uncertainty are added: the paper says the
#   system is "subject to additive uncertainties" but gives none; the only
#   unknowns to the follower are the leader's and the obstacle's motions.
# - No speed or acceleration limits (the paper's units need non-physical
#   speeds for sub-second settling at these distances).
engine: kinematic
time_step: 0.0001
duration: 50
log_rate: 100
seed: 1

robots:
  - name: leader
    pose: [0, 0, 0]
    velocity: [20, 0]
    trajectory: {type: constant, v: 20}
  - name: follower
    place: {relative_to: leader, l: 400, psi: 2*pi/3}
    velocity: [20, 0]
    d: 20
    sensor: {fov: 4*pi/3}

obstacles:
  - name: obstacle
    # 150 ahead of and 404 above the follower's point C = (-200, 346.4).
    pose: [-50, 750, -0.25]
    radius: 30
    trajectory:
      type: piecewise
      v0: 20.6
      segments: [{duration: 10, a: 0.1}, {duration: 10, a: -2.0}]

formation:
  - follower: follower
    leader: leader
    desired: {l: 400, psi: 2*pi/3}
    controller: &law
      type: second_order
      variant: mapped
      k: [1, 2]
      lambda_r: [1, 1]
      k_eps: 1
      gamma: 4
      theta_hat0: [1, 2, 3]
      eps0: 1
    avoid:
      obstacles: [obstacle]
      trigger_range: 410
      release_range: 600
      min_dwell: 1
      feasibility_margin: 0.8
      desired: {l13: 400, l23: 400}
      controller: *law
