# Physics twin of the paper's simulation 2 (worlds/paper/sim2_second_order.yaml):
# the second-order law (22)-(28) with the sinusoidal leader, in metres, both
# robots TurtleBot3 burgers from their URDF on Bullet (btMultiBody bases,
# torque-limited velocity motors on the wheel joints, casters, real wheel
# contact and slip), with the burger's limits.
#
# Stated by the paper, kept: q_d = (l12, psi12) = (400, 2 pi/3) in its units,
# K = diag(1, 2), k_eps = 1, gamma = 4, theta_hat(0) = (1, 2, 3), eps(0) = 1,
# Lambda_r = I; the leader's path sinusoidal.
#
# Scale: lengths and speeds by 1/400, time unchanged, so the paper world's
# motion is the same in seconds and its times (settling, the leader's
# 100 s period) compare directly. l12 = 400 units -> 1.0 m; d = 20 -> 0.05 m
# (the sensor 5 cm ahead of the axle, as in sim1_first_order_turtlebot3.yaml);
# the leader's path y = 0.25 sin(2 pi x / 5) at 0.05 m/s along its axis
# (20 units/s; a quarter of the burger's top speed); the follower at
# l = 0.975 m, psi = 2 pi/3 - 0.05, moving at the leader's 0.0524 m/s. (The
# paper world's other choices, the mapped variant among them, as there.)
#
# Not scaled, and what that does: K, Lambda_r and k_eps are rates (1/s) and
# hold at any scale, but s = (1, |e|, |e|^2) mixes metres and radians, so
# gamma and theta_hat(0) mean something else here: errors are millimetres,
# rho = s^T theta_hat is about theta_hat_0 (1 m/s^2 at the start), and V_R,
# a relay of height rho once eps has decayed, asks for about the burger's
# acceleration limit. They are kept as the paper gives them (the twin tests
# the paper's law, not a retuned one); the follower's acceleration is then
# clipped most of the run (summary saturation_time).
#
# Chosen for Bullet:
# - The law commands accelerations (v', w'). The Bullet engine clips them to
#   a_max, alpha_max, integrates them at each physics step into the speeds
#   the wheels are driven to, clips those to v_max, w_max, and sets the
#   wheel motors' velocity targets (engine/src/bullet_engine.cc, Actuate):
#   the wheels, not the body, are servoed, and motor torque, contact and
#   slip lie between the command and the motion.
# - Burger limits (0.22 m/s, 2.84 rad/s), a_max 1 m/s^2, alpha_max 5 rad/s^2,
#   as in sim1_first_order_turtlebot3.yaml, on both robots.
# - Physics at 1 kHz (the engine's tested step; the paper world steps at
#   0.1 ms), the law at every physics step (control_rate 0). V_R chatters;
#   at 100 Hz control the chatter leaves a residual of a few millimetres and
#   milliradians, outside the bands below (measured on this world).
# - An ideal sensor sampling at every step; its rates are differences of
#   successive samples of the bodies' true poses. Sensor effects are
#   sim2_second_order_robust.yaml's.
# - Ground friction 1 (the engine's default), no patches, no disturbance.
# - The leader is a burger driven by its trajectory through its own wheels.
# - Settling bands: the default for an ideal sensor, 0.1 % of l12 (1 mm) and
#   1 mrad, as in the paper world (0.4 units and 1 mrad there).
# - 60 s, logged at 100 Hz.
engine: bullet
time_step: 0.001
control_rate: 0
duration: 60
log_rate: 100
seed: 1

ground:
  friction: 1.0

robots:
  - name: leader
    urdf: turtlebot3_burger
    # Heading atan(2 pi 0.25 / 5) = 0.3044 rad: tangent to the path at x = 0.
    pose: [0, 0, 0.30443]
    velocity: [0.0524, 0]
    limits: {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}
    trajectory: {type: sinusoid, speed: 0.05, amplitude: 0.25, wavelength: 5}
  - name: follower
    urdf: turtlebot3_burger
    place: {relative_to: leader, l: 0.975, psi: 2*pi/3 - 0.05}
    velocity: [0.0524, 0]
    d: 0.05
    limits: {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}
    sensor: {}

formation:
  - follower: follower
    leader: leader
    desired: {l: 1.0, psi: 2*pi/3}
    controller:
      type: second_order
      variant: mapped
      k: [1, 2]
      lambda_r: [1, 1]
      k_eps: 1
      gamma: 4
      theta_hat0: [1, 2, 3]
      eps0: 1
