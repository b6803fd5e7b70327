# A small base world for the sweep fuzzer's seeds (fuzz/corpus/sweep/): the
# default scenario's shape (a leader, an l-psi and an l-l follower) in 1 s.
engine: kinematic
time_step: 0.01
duration: 1
log_rate: 10
robots:
  - name: r1
    pose: [0, 0, 0]
    trajectory: {type: circle, v: 0.1, radius: 2}
  - name: r2
    place: {relative_to: r1, l: 0.5, psi: 2*pi/3}
    d: 0.05
    sensor: {rate: 30, latency: 0.02, noise: {range: 0.01}, dropout: 0.02}
  - name: r3
    place: {relative_to: r1, l: 0.5, psi: -2*pi/3}
    d: 0.05
    sensor: {rate: 30}
formation:
  - follower: r2
    leader: r1
    desired: {l: 0.5, psi: 2*pi/3}
    controller: {type: first_order, variant: lyapunov, lambda: [1, 1]}
  - follower: r3
    leaders: [r1, r2]
    desired: {l13: 0.5, l23: 0.8}
    controller: {type: first_order, lambda: [1, 1]}
