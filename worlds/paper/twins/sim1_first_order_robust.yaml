# Robust twin of the paper's simulation 1 (worlds/paper/sim1_first_order.yaml):
# the same law (17)-(18), gains, formation, leader, initial pose, engine and
# units, with a realistic relative sensor in place of the ideal one and a
# constant disturbance on the follower's speeds. It exercises the paper's
# claim that the law keeps the formation "despite being in the presence of
# disturbance and uncertainty" (section 4.2, on figures 6-7).
#
# As in the paper world (the paper states the first two; the rest are that
# file's choices, for the reasons given there): q_d = (l12, psi12) =
# (200, 2 pi/3); Lambda = diag(10, 10); the printed adaptive law (variant
# published), gamma_bar(0) = (0, 0); d = 10; the leader straight at 10
# units/s; the follower at l = 150, psi = pi/2, heading along the leader, at
# rest; the kinematic engine, no limits; 30 s at 1 ms, logged at 100 Hz.
#
# Changed, and why (the paper gives neither its sensor nor its disturbance):
# - Sensor: Gaussian noise of 2 units in range, 0.005 rad in bearing and
#   0.01 rad in relative heading, 2 % dropouts, 20 ms latency, range limit
#   1400: the TurtleBot3 sensor of worlds/default.yaml (5 mm, 3.5 m) in the
#   paper's units at the scale of sim1_first_order_turtlebot3.yaml (200 units
#   for 0.5 m: 400 units a metre); angles, latency and dropouts as there.
# - Sampling at 100 Hz, not default.yaml's 30 Hz: time is not scaled in the
#   paper's units (the law settles in 0.6 s and turns the follower at up to
#   90 rad/s from this initial error), and at 30 Hz with 20 ms latency the
#   loop loses the formation on some seeds with or without adaptation (at
#   30 Hz it holds with up to 10 ms). The law runs on each fresh sample and
#   holds its command in between (status hold).
# - Disturbance: the follower moves with v - 5 units/s and w + 0.1 rad/s of
#   what it commands (engine disturbance v, w; its odometry does not see it).
#   gamma_bar in eq. (17) estimates a constant additive uncertainty on
#   u = (v2, w2); this is one of that kind. -5 is half the leader's speed,
#   so the uncertainty is the leader's motion (which the law already treats
#   as one) and as much again; 0.1 rad/s moves the sensor point sideways at
#   d w = 1 unit/s. For a slowly varying one, add v_amplitude, w_amplitude
#   and frequency (Hz).
# - Settling bands (summary.json): the default for a noisy sensor, 3 sigma of
#   its noise (6 units in l, 0.034 rad in psi); the paper world's are 2 % of
#   the initial error (1 unit, 0.0105 rad). Without adaptation the error
#   keeps a bias (about 0.8 units in l, 0.006 rad in psi for this
#   disturbance and leader), inside these bands: compare the mean error.
#
# Adaptation off (the gamma = 0 comparison): the law's adaptation keys do
# not accept 0 (adaptation_rate and gamma_bar_max are validated in
# [1e-6, 1e6]), so add `gamma_bar_max: 1e-6` to the controller: gamma_bar,
# starting at 0, is projected onto |gamma_bar_i| <= 1e-6 at every update,
# which leaves u = G^-1 (-Lambda q~), eq. (17) without its adaptive term.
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
    # C = P_1 + 150 (cos pi/2, sin pi/2) = (0, 150); P = C - d (1, 0).
    pose: [-10, 150, 0]
    d: 10
    sensor:
      rate: 100
      latency: 0.02
      noise: {range: 2, bearing: 0.005, heading: 0.01}
      dropout: 0.02
      range_max: 1400
    disturbance: {v: -5, w: 0.1}

formation:
  - follower: follower
    leader: leader
    desired: {l: 200, psi: 2*pi/3}
    controller:
      type: first_order
      variant: published
      lambda: [10, 10]
      gamma_bar0: [0, 0]
