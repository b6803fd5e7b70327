# The default formation's l-psi follower under the example's own law,
# formation_pi, loaded from the plugin built in build/ (a path relative to
# this file; FORMATION_PLUGIN_PATH, if set, is searched first). Native code:
# run it with --allow-plugins (or with the library on FORMATION_PLUGIN_PATH).
plugins: [build/libcustom_law.so]
engine: kinematic
time_step: 0.001
duration: 30
log_rate: 50
seed: 1

robots:
  - name: leader
    pose: [0, 0, 0]
    limits: {preset: turtlebot3_burger}
    trajectory: {type: circle, v: 0.1, radius: 3}
  - name: follower
    place: {relative_to: leader, l: 0.7, psi: 2*pi/3 + 0.3}
    d: 0.05
    limits: {preset: turtlebot3_burger}
    sensor: {rate: 30, latency: 0.02, noise: {range: 0.002, bearing: 0.002, heading: 0.005}}

formation:
  - follower: follower
    leader: leader
    desired: {l: 0.5, psi: 2*pi/3}
    controller: {type: formation_pi, k_p: [1, 1], k_i: [0.3, 0.3]}
