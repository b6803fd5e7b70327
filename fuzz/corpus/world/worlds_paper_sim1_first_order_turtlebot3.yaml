# The paper's simulation 1 at realistic scale: the same law (17)-(18) and
# formation shape (psi12 = 2 pi/3), in metres, with TurtleBot3 burger limits
# (0.22 m/s, 2.84 rad/s), on the ideal kinematic engine.
#
# Scaled from worlds/paper/sim1_first_order.yaml by 1/400 in length:
# l12 = 0.5 m, d = 0.025 m would be the exact scale; d = 0.05 m is used (the
# sensor 5 cm ahead of the axle, about where a TurtleBot3's LDS sits), so the
# follower can turn on the spot without large commanded rates.
# - The leader drives a straight line at 0.1 m/s (about half the burger's
#   top speed, so that the follower can catch up).
# - The follower starts at l = 0.375 m, psi = pi/2, heading along the leader.
# - Lambda = diag(1, 1): with Lambda = diag(10, 10) the command saturates the
#   wheels almost all the time at this scale; 1/s is the fastest gain that
#   keeps the burger mostly inside its limits for this initial error.
# - Acceleration limits 1 m/s^2 and 5 rad/s^2 (a burger's motors reach full
#   speed in a few tenths of a second).
# - 30 s at a 1 ms step, ideal sensor, logged at 100 Hz.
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
