# Physics twin of the paper's simulation 1: the world of
# sim1_first_order_turtlebot3.yaml (the paper's sim 1 in metres with
# TurtleBot3 burger limits, on the ideal kinematic engine) with both robots
# TurtleBot3 burgers built from their URDF on Bullet: btMultiBody bases, wheel joints driven by torque-limited velocity
# motors (the Dynamixel XL430's 1.4 N m), casters, real wheel contact and
# slip. Everything else is that world's, so a difference between the two
# runs is the wheels' and the contact's doing.
#
# The paper states q_d = (l12, psi12) = (200, 2 pi/3) and Lambda =
# diag(10, 10); the scale and the rest are sim1_first_order_turtlebot3.yaml's
# choices, repeated here:
# - Lengths scaled by 1/400 (l12 = 200 units -> 0.5 m; the initial l = 150
#   -> 0.375 m); angles unchanged; psi12 = 2 pi/3.
# - d = 0.05 m (the exact scale would be 0.025 m): the sensor 5 cm ahead of
#   the axle, about where a burger's LDS sits.
# - The leader straight at 0.1 m/s (half the burger's top speed), the
#   follower at l = 0.375 m, psi = pi/2, heading along the leader, at rest.
# - Lambda = diag(1, 1), not the paper's 10: at this scale 10 keeps the
#   wheels at their limits for the whole run (measured here: saturated all
#   30 s, not settled). Time scales with 1 / Lambda: the paper's "< 1 s"
#   at Lambda = 10 corresponds to "< 10 s" here.
# - Burger limits (0.22 m/s, 2.84 rad/s), a_max 1 m/s^2, alpha_max 5 rad/s^2.
# - Variant published, gamma_bar(0) = (0, 0); an ideal sensor; 30 s.
#
# Chosen for Bullet (not in the kinematic twin):
# - Physics at 1 kHz (the engine's tested step), the law at every physics
#   step (control_rate 0) as in the kinematic twin, whose law runs every
#   1 ms step too; the ideal sensor samples every step.
# - Ground friction 1 (the engine's default; rubber on a hard floor),
#   no patches, no disturbance: the paper's claims against wheel dynamics
#   and ordinary slip only. Low friction, noise and pushes are
#   ROBUSTNESS.md's campaign.
# - The leader is a burger too, driven by its trajectory through its own
#   wheel motors (so its path is a physical one, not exact).
engine: bullet
time_step: 0.001
control_rate: 0
duration: 30
log_rate: 100
seed: 1

ground:
  friction: 1.0

robots:
  - name: leader
    urdf: turtlebot3_burger
    pose: [0, 0, 0]
    limits: {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}
    trajectory: {type: constant, v: 0.1, w: 0}
  - name: follower
    urdf: turtlebot3_burger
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
