# A square of four TurtleBot3 burgers held by distances alone: every robot
# keeps its distances to the three others (a complete graph, the square's
# sides of 1 m and its diagonals of 1.414 m, between the robots' reference
# points C) with gradient distance-based control (Oh, Park and Ahn 2015):
# u_i = k sum_j (|z_ij|^2 - d_ij^2) z_ij. No robot leads, none knows a common
# frame; they start 0.1-0.3 m off the square and settle into it, wherever and
# however rotated it ends. A 30 Hz sensor with millimetre noise and 2 % dropouts.
engine: kinematic
time_step: 0.001
duration: 30
log_rate: 50
seed: 5

robots:
  - {name: a, pose: [0, 0, 0.3], d: 0.05, limits: &burger {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}, sensor: &lidar {rate: 30, noise: {range: 0.005, bearing: 0.005, heading: 0.01}, dropout: 0.02}}
  - {name: b, pose: [1.25, 0.1, 1.6], d: 0.05, limits: *burger, sensor: *lidar}
  - {name: c, pose: [0.85, 1.2, -2.5], d: 0.05, limits: *burger, sensor: *lidar}
  - {name: d, pose: [-0.2, 0.8, -1.0], d: 0.05, limits: *burger, sensor: *lidar}

formation:
  - {follower: a, neighbours: [b, c, d], desired: {distances: [1, 1.414214, 1]}, controller: &law {type: distance_gradient, k: 0.3, max_speed: 0.12}}
  - {follower: b, neighbours: [a, c, d], desired: {distances: [1, 1, 1.414214]}, controller: *law}
  - {follower: c, neighbours: [a, b, d], desired: {distances: [1.414214, 1, 1]}, controller: *law}
  - {follower: d, neighbours: [a, b, c], desired: {distances: [1, 1.414214, 1]}, controller: *law}
