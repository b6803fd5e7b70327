# The paper's simulation 1 at realistic scale: the same law (17)-(18) and
# formation shape (psi12 = 2 pi/3), in metres, with TurtleBot3 burger limits
# (0.22 m/s, 2.84 rad/s), on the ideal kinematic engine. Not in the paper:
# every number here that is not psi12 is a choice.
#
# Scaled from worlds/paper/sim1_first_order.yaml by 1/400 in length:
# - l12 = 0.5 m (200 / 400). d = 0.025 m would be the exact scale; d = 0.05 m
#   is used (the sensor 5 cm ahead of the axle, about where a TurtleBot3's
#   LDS sits), so the follower can turn on the spot without large commanded
#   rates. The leader's d is 0.
# - The leader starts at the origin heading along x and drives a straight
#   line at 0.1 m/s (about half the burger's top speed, so that the
#   follower can catch up).
# - The follower starts at l = 0.375 m, psi = pi/2 (150 / 400; the error of
#   simulation 1, scaled), heading along the leader, at rest;
#   gamma_bar(0) = (0, 0), adaptation rate 1, no bound on gamma_bar.
# - Lambda = diag(1, 1): with Lambda = diag(10, 10) the command saturates the
#   wheels almost all the time at this scale; 1/s is the fastest gain that
#   keeps the burger mostly inside its limits for this initial error.
# - variant published, as printed (eq. 18).
# - Both robots limited as a burger (turtlebot3_burger preset: 0.22 m/s,
#   2.84 rad/s) with acceleration limits 1 m/s^2 and 5 rad/s^2 (a burger's
#   motors reach full speed in a few tenths of a second); the commands are
#   clipped to them, on the kinematic engine (no wheels, no slip).
# - An ideal sensor (no noise, bias, latency or dropouts; a full field of
#   view, no range limit) sampling at every step; no disturbance.
# - 30 s at a 1 ms step, logged at 100 Hz, seed 1.
engine: kinematic
time_step: 0.001
duration: 30
log_rate: 100
seed: 1

robots:
  - name: leader
    pose: [0, 0, 0]
    limits: {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}
    trajectory: {type: constant, v: 0.1, w: 0}
  - name: follower
    # C = (0, 0.375); P = C - d (1, 0).
    pose: [-0.05, 0.375, 0]
    d: 0.05
    limits: {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}
    sensor: {}

formation:
  - follower: follower
    leader: leader
    desired: {l: 0.5, psi: 2*pi/3}
    controller:
      type: first_order
      variant: published
      lambda: [1, 1]
