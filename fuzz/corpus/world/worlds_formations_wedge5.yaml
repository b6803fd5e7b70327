# A wedge (V) of five TurtleBot3 burgers: r2 and r3 keep 0.6 m to the leader
# r1, behind-left and behind-right (psi = +-3 pi/4); r4 and r5 keep the same to
# r2 and r3, widening the V. The leader drives a wide circle. First-order law
# with the Lyapunov adaptive law; a 30 Hz sensor with centimetre noise.
engine: kinematic
time_step: 0.001
duration: 60
log_rate: 50
seed: 3

robots:
  - name: r1
    pose: [0, 0, 0]
    limits: {preset: turtlebot3_burger}
    trajectory: {type: circle, v: 0.1, radius: 4}
  - {name: r2, place: {relative_to: r1, l: 0.5, psi: 3*pi/4 - 0.2}, d: 0.05, limits: &burger {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}, sensor: &lidar {rate: 30, noise: {range: 0.005, bearing: 0.005, heading: 0.01}}}
  - {name: r3, place: {relative_to: r1, l: 0.7, psi: -3*pi/4 + 0.2}, d: 0.05, limits: *burger, sensor: *lidar}
  - {name: r4, place: {relative_to: r2, l: 0.5, psi: 3*pi/4}, d: 0.05, limits: *burger, sensor: *lidar}
  - {name: r5, place: {relative_to: r3, l: 0.7, psi: -3*pi/4}, d: 0.05, limits: *burger, sensor: *lidar}

formation:
  - {follower: r2, leader: r1, desired: {l: 0.6, psi: 3*pi/4}, controller: &law {type: first_order, variant: lyapunov, lambda: [0.5, 0.5], gamma_bar_max: 0.5}}
  - {follower: r3, leader: r1, desired: {l: 0.6, psi: -3*pi/4}, controller: *law}
  - {follower: r4, leader: r2, desired: {l: 0.6, psi: 3*pi/4}, controller: *law}
  - {follower: r5, leader: r3, desired: {l: 0.6, psi: -3*pi/4}, controller: *law}
