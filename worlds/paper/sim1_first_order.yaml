# The paper's simulation 1 (section 4.1, figures 6-7): first-order robust
# adaptive law (17)-(18), leader-follower (l-psi), in the paper's own units
# (distances "m", angles rad), on the ideal kinematic engine.
#
# Stated by the paper: q_d = (l12, psi12) = (200, 2 pi/3), Lambda = diag(10, 10).
# Claimed: errors -> 0 in < 1 s without overshoot; gamma_bar converges in ~20 s.
#
# Not stated by the paper, chosen here:
# - d = 10: the sensor point sits 10 units ahead of the follower's axle
#   (5 % of l12, the ratio of a TurtleBot3 with d = 0.05 m at l = 1 m). The
#   leader's d is 0 (l is ranged to its axle centre; its own C plays no part).
# - The leader starts at the origin heading along x and drives a straight
#   line at 10 units/s from the first step (a constant leader motion, the
#   case the adaptive law's Lyapunov argument covers).
# - The follower starts at l = 150, psi = pi/2 (an error of (-50, -pi/6)),
#   heading along the leader, at rest; gamma_bar(0) = (0, 0), adaptation
#   rate 1, no bound on gamma_bar (gamma_bar_max).
# - variant published: gamma_bar' = G^T q~ - q~ as printed (eq. 18);
#   `formation reproduce` also runs the corrected lyapunov variant.
# - No speed or acceleration limits (the paper's units need non-physical
#   speeds for sub-second settling at these distances).
# - An ideal sensor (no noise, bias, latency or dropouts; a full field of
#   view, no range limit) sampling at every step, 1 kHz; the law runs at
#   every step.
# - No disturbance added: the paper speaks of "disturbance and uncertainty"
#   but gives no signal; the only unknown to the follower is the leader's
#   velocity.
# - 30 s at a 1 ms step, logged at 100 Hz, seed 1 (nothing here is random).
engine: kinematic
time_step: 0.001
duration: 30
log_rate: 100
seed: 1

robots:
  - name: leader
    pose: [0, 0, 0]
    trajectory: {type: constant, v: 10, w: 0}
  - name: follower
    # C = P_1 + 150 (cos pi/2, sin pi/2) = (0, 150); P = C - d (1, 0), heading
    # the leader's (worlds/paper/regions/sim1.yaml moves this start).
    place: {relative_to: leader, l: 150, psi: pi/2}
    d: 10
    sensor: {}

formation:
  - follower: follower
    leader: leader
    desired: {l: 200, psi: 2*pi/3}
    controller:
      type: first_order
      variant: published
      lambda: [10, 10]
      gamma_bar0: [0, 0]
