# A column of five TurtleBot3 burgers: each keeps 0.5 m directly behind the
# one ahead (l-psi, psi = pi), the leader on a gentle sinusoid. First-order
# law with the Lyapunov adaptive law. Every follower starts 0.1 m and 0.2 rad
# off its slot, at rest; ideal sensors.
engine: kinematic
time_step: 0.001
duration: 90
log_rate: 50
seed: 1

robots:
  - name: r1
    pose: [0, 0, 0.15]
    limits: {preset: turtlebot3_burger}
    trajectory: {type: sinusoid, speed: 0.1, amplitude: 0.5, wavelength: 20}
  - {name: r2, place: {relative_to: r1, l: 0.4, psi: pi - 0.2}, d: 0.05, limits: &burger {preset: turtlebot3_burger, a_max: 1.0, alpha_max: 5.0}, sensor: {}}
  - {name: r3, place: {relative_to: r2, l: 0.4, psi: pi + 0.2}, d: 0.05, limits: *burger, sensor: {}}
  - {name: r4, place: {relative_to: r3, l: 0.4, psi: pi - 0.2}, d: 0.05, limits: *burger, sensor: {}}
  - {name: r5, place: {relative_to: r4, l: 0.4, psi: pi + 0.2}, d: 0.05, limits: *burger, sensor: {}}

formation:
  - {follower: r2, leader: r1, desired: {l: 0.5, psi: pi}, controller: &law {type: first_order, variant: lyapunov, lambda: [0.5, 0.5], gamma_bar_max: 0.5}}
  - {follower: r3, leader: r2, desired: {l: 0.5, psi: pi}, controller: *law}
  - {follower: r4, leader: r3, desired: {l: 0.5, psi: pi}, controller: *law}
  - {follower: r5, leader: r4, desired: {l: 0.5, psi: pi}, controller: *law}
