# Robust twin of the paper's simulation 3 (worlds/paper/sim3_leader_obstacle.yaml):
# the same leader-obstacle switching, law (22)-(28), gains, formations,
# leader, obstacle, engine and units, with a realistic relative sensor in
# place of the ideal one and a constant disturbance on the follower's
# accelerations. It exercises the paper's claim that the follower avoids
# the accelerating obstacle and keeps both distances "in the presence of
# uncertainties" (section 4.3: "the system is subject to additive
# uncertainties").
#
# As in the paper world (the paper states (l13, l23) and the gains; the
# rest are that file's choices, for the reasons given there): l-psi
# (400, 2 pi/3) to the leader, and (l13, l23) = (400, 400) to the leader and
# the obstacle while avoiding; the gains of simulation 2 in both modes,
# variant mapped, each mode keeping its own theta_hat and eps; d = 20; the
# leader straight along x at 20 units/s, the follower starting in formation
# at its speed; the obstacle (radius 30) from (-50, 750), heading -0.25 rad
# at 20.6 units/s, accelerating at 0.1 units/s^2 for 10 s, then at -2
# units/s^2 for 10 s, then at a constant 1.6 units/s; switching in at a
# sensed range of 410, out beyond 600 or out of view, at least 1 s in a
# mode; the sensor's field of view 4 pi/3; the kinematic engine, no limits;
# 50 s at 0.1 ms, logged at 100 Hz.
#
# Changed, and why (the paper gives neither its sensor nor its disturbance):
# - Sensor: as in sim2_second_order_robust.yaml (noise 2 units / 0.005 rad /
#   0.01 rad, 2 % dropouts, 20 ms latency, 100 Hz, range limit 1400, rate
#   estimates low-passed with tau 0.1 s). The switch now decides on noisy
#   ranges: the gap between trigger and release (190 units) is far above
#   the 2-unit noise, and a dropout never releases (no evidence the obstacle
#   left). The l-l target's feasibility margin is 9 units (the paper world's
#   0.8 is below the sensed distance's noise, 3 sqrt(2) x 2 = 8.5 units).
# - Disturbance: a = -3 units/s^2, alpha = 0.05 rad/s^2 on the follower's
#   accelerations, as in sim2_second_order_robust.yaml and for the same
#   reason: the uncertainty V_R is meant to dominate, in both modes.
# - Settling bands: the default for a noisy sensor, 3 sigma of its noise (6
#   units for l, l13 and l23, 0.034 rad for psi), where the paper world's
#   are 0.4 units and 1 mrad.
#
# Adaptation off (the gamma = 0 comparison): `gamma` does not accept 0 (it
# is validated in [1e-6, 1e6]); set `gamma: 1e-6` in the anchored law
# (&law), which both modes use. theta_hat then stays near theta_hat(0) =
# (1, 2, 3) while the errors are moderate; `theta_hat0: [0, 0, 0]` as well
# removes the robust term (u = G^-1 K r).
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
    sensor:
      fov: 4*pi/3
      rate: 100
      latency: 0.02
      noise: {range: 2, bearing: 0.005, heading: 0.01}
      dropout: 0.02
      range_max: 1400
      rate_filter_tau: 0.1
    disturbance: {a: -3, alpha: 0.05}

obstacles:
  - name: obstacle
    # Above and to the right of the follower's point C = (-200, 346.4).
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
      feasibility_margin: 9
      desired: {l13: 400, l23: 400}
      controller: *law
