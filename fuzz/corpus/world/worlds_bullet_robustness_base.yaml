# Base world of the robustness campaign (worlds/sweeps/robustness_bullet*.yaml,
# scripts/robustness.sh, ROBUSTNESS.md): three TurtleBot3 burgers on Bullet.
# r1 leads on a circle of 3 m at 0.1 m/s; r2 and r3 keep l-psi links to r1,
# behind-left and behind-right, starting about 0.1 m / 0.2 rad off their
# places. A 30 Hz relative sensor with 2 cm-class noise, 20 ms latency and 2 %
# dropouts; its rate estimates low-passed with tau = 0.1 s (raw differences of
# noisy 30 Hz samples are too noisy for the second-order law). Physics at 1 kHz, control at 100 Hz, 22 s. The sweeps override
# the ground friction, the sensor, the payload and the law.
engine: bullet
time_step: 0.001
control_rate: 100
duration: 22
log_rate: 20
seed: 11

ground:
  friction: 1.0

robots:
  - name: r1
    urdf: turtlebot3_burger
    pose: [0, 0, 0]
    limits: {preset: turtlebot3_burger}
    trajectory: {type: circle, v: 0.1, radius: 3.0}
  - name: r2
    urdf: turtlebot3_burger
    pose: [-0.35, 0.35, 0.2]
    d: 0.05
    limits: {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}
    sensor: &lidar
      rate: 30
      latency: 0.02
      noise: {range: 0.005, bearing: 0.005, heading: 0.01}
      dropout: 0.02
      rate_filter_tau: 0.1   # low-passed rate estimates (the second-order law's e')
      range_max: 3.5
  - name: r3
    urdf: turtlebot3_burger
    pose: [-0.2, -0.45, -0.2]
    d: 0.05
    limits: {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}
    sensor: *lidar

formation:
  - follower: r2
    leader: r1
    desired: {l: 0.5, psi: 2*pi/3}
    controller: {type: first_order, variant: lyapunov, lambda: [1, 1]}
  - follower: r3
    leader: r1
    desired: {l: 0.5, psi: -2*pi/3}
    controller: {type: first_order, variant: lyapunov, lambda: [1, 1]}
