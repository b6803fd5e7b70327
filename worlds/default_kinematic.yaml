# The kinematic twin of the default scenario (worlds/default.yaml): the same
# three TurtleBot3 burgers, formation, law and sensor, as ideal unicycles
# (exact integration, no contact). The leader r1 drives a wide circle; r2
# keeps distance and bearing to r1 (l-psi), left and behind; r3 keeps
# distances to both r1 and r2 (l-l), right and behind. First-order robust
# adaptive law (paper eq. 17) with the Lyapunov adaptive law; a realistic
# sensor (30 Hz, 20 ms latency, centimetre noise, 2 % dropouts).
engine: kinematic
time_step: 0.001
duration: 40
log_rate: 50
seed: 7

robots:
  - name: r1
    pose: [0, 0, 0]
    limits: {preset: turtlebot3_burger}
    trajectory: {type: circle, v: 0.1, radius: 3.0}
  - name: r2
    pose: [-0.6, 0.3, 0]
    d: 0.05
    limits: {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}
    sensor: &lidar
      rate: 30
      latency: 0.02
      noise: {range: 0.005, bearing: 0.005, heading: 0.01}
      dropout: 0.02
      range_max: 3.5
  - name: r3
    pose: [-0.5, -0.6, 0]
    d: 0.05
    limits: {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}
    sensor: *lidar

formation:
  - follower: r2
    leader: r1
    desired: {l: 0.5, psi: 2*pi/3}
    controller: {type: first_order, variant: lyapunov, lambda: [1, 1]}
  - follower: r3
    leaders: [r1, r2]
    desired: {l13: 0.5, l23: 0.866}
    controller: {type: first_order, variant: lyapunov, lambda: [1, 1]}
