# A chain mixing both models: r2 keeps l-psi to the leader r1, r3 keeps l-psi
# to r2, and r4 closes the chain keeping distances to r2 and r3 (l-l). The
# leader drives through waypoints. First-order law, Lyapunov adaptive law,
# ideal sensors.
engine: kinematic
time_step: 0.001
duration: 120
log_rate: 50
seed: 1

robots:
  - name: r1
    pose: [0, 0, 0]
    limits: {preset: turtlebot3_burger}
    trajectory:
      type: waypoints
      speed: 0.1
      heading_gain: 0.5
      tolerance: 0.2
      points: [{x: 3, y: 0}, {x: 5, y: 2}, {x: 5, y: 5}]
  - {name: r2, place: {relative_to: r1, l: 0.5, psi: 2*pi/3}, d: 0.05, limits: &burger {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}, sensor: {}}
  - {name: r3, place: {relative_to: r2, l: 0.5, psi: -2*pi/3}, d: 0.05, limits: *burger, sensor: {}}
  - {name: r4, place: {relative_to: r3, l: 0.5, psi: 2*pi/3}, d: 0.05, limits: *burger, sensor: {}}

formation:
  - {follower: r2, leader: r1, desired: {l: 0.6, psi: 2*pi/3}, controller: &law {type: first_order, variant: lyapunov, lambda: [0.5, 0.5], gamma_bar_max: 0.5}}
  - {follower: r3, leader: r2, desired: {l: 0.6, psi: -2*pi/3}, controller: *law}
  - {follower: r4, leaders: [r2, r3], desired: {l13: 1.0, l23: 0.6}, controller: *law}
