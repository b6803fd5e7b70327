# Physics twin of the paper's simulation 3 (worlds/paper/sim3_leader_obstacle.yaml):
# leader-obstacle switching with the second-order law (22)-(28), in metres,
# the leader, the follower and the moving obstacle TurtleBot3 burgers from
# their URDF on Bullet (btMultiBody bases, torque-limited velocity motors on
# the wheel joints, casters, real wheel contact and slip), with the
# burger's limits.
#
# Stated by the paper, kept: (l13, l23) = (400, 400) in its units while
# avoiding, the gains of simulation 2 (K = diag(1, 2), Lambda_r = I,
# k_eps = 1, gamma = 4, theta_hat(0) = (1, 2, 3), eps(0) = 1) in both modes;
# an accelerating obstacle.
#
# Scale: lengths and speeds by 1/400, time unchanged, as in
# sim2_second_order_bullet.yaml (which says what that does to gamma and
# theta_hat, kept as the paper gives them), so the paper world's switch
# times and its "< 4 s" compare directly. l-psi (1.0 m, 2 pi/3) to the
# leader and (l13, l23) = (1.0, 1.0) m; d = 0.05 m; the leader straight at
# 0.05 m/s, the follower starting in formation at its speed; the obstacle
# from (-0.125, 1.875), heading -0.25 rad at 0.0515 m/s, accelerating at
# 0.00025 m/s^2 for 10 s, then at -0.005 m/s^2 for 10 s, then at a constant
# 0.004 m/s (the paper world's 20.6 units/s, 0.1 and -2 units/s^2);
# switching in at a sensed range of 1.025 m (410 units), out beyond 1.5 m
# (600) or out of view, at least 1 s in a mode; field of view 4 pi/3; each
# mode keeps its own theta_hat and eps; variant mapped. (The paper world's
# reasons for these choices are in its header.)
#
# The obstacle: the Bullet engine's own obstacles (`obstacles:` with a
# shape) move only straight at constant speed, and the paper's accelerates.
# The closest equivalent that keeps the acceleration is a third burger,
# listed under robots with the paper world's piecewise trajectory (scaled),
# which `avoid.obstacles` may name like any body that is neither the
# follower nor its leader. What differs from the paper world's obstacle: it
# is a wheeled robot whose motion its own wheel motors realise (close to the
# trajectory at these accelerations, not exactly); its footprint is the
# burger's (about 0.14 m x 0.18 m) where the paper world's radius 30 would
# be 0.075 m; it is drawn and logged as a robot (obstacle.x, ...), and it
# collides as one. A solid cylinder at the obstacle's initial speed (the
# engine's obstacle) never falls behind: the follower would stay in
# leader-obstacle mode to the end, with no switch back.
#
# Chosen for Bullet, as in sim2_second_order_bullet.yaml: the engine clips
# the law's accelerations and integrates them into wheel speed targets;
# burger limits (0.22 m/s, 2.84 rad/s), a_max 1 m/s^2, alpha_max 5 rad/s^2
# on all three; physics at 1 kHz and the law at every physics step
# (control_rate 0); an ideal sensor (with the paper world's field of view)
# sampling every step; ground friction 1, no patches, no disturbance;
# settling bands 0.1 % of the distances (1 mm) and 1 mrad; 50 s, logged at
# 100 Hz.
engine: bullet
time_step: 0.001
control_rate: 0
duration: 50
log_rate: 100
seed: 1

ground:
  friction: 1.0

robots:
  - name: leader
    urdf: turtlebot3_burger
    pose: [0, 0, 0]
    velocity: [0.05, 0]
    limits: {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}
    trajectory: {type: constant, v: 0.05}
  - name: follower
    urdf: turtlebot3_burger
    place: {relative_to: leader, l: 1.0, psi: 2*pi/3}
    velocity: [0.05, 0]
    d: 0.05
    limits: {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}
    sensor: {fov: 4*pi/3}
  - name: obstacle
    # Above and to the right of the follower's point C = (-0.5, 0.866).
    urdf: turtlebot3_burger
    pose: [-0.125, 1.875, -0.25]
    velocity: [0.0515, 0]
    limits: {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}
    trajectory:
      type: piecewise
      v0: 0.0515
      segments: [{duration: 10, a: 0.00025}, {duration: 10, a: -0.005}]

formation:
  - follower: follower
    leader: leader
    desired: {l: 1.0, psi: 2*pi/3}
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
      trigger_range: 1.025
      release_range: 1.5
      min_dwell: 1
      desired: {l13: 1.0, l23: 1.0}
      controller: *law
