# Sensor noise x latency x law on the kinematic twin of the default scenario
# (worlds/default_kinematic.yaml: three burgers, r2 on l-psi, r3 on l-l, a 30 Hz sensor with 2 % dropouts).
# 4 noise levels x 3 latencies x 3 laws = 36 points, 5 repetitions each
# (180 runs of 30 s; a few seconds on two cores). Run it with
#   formation sweep worlds/sweeps/noise_latency.yaml --out out/sweeps/noise_latency
description: >-
  Sensor noise x latency x law on the default scenario: how much noise and
  delay each law tolerates before the formation leaves a 3 cm / 0.1 rad band.
base: ../default_kinematic.yaml
seed: 2024
repetitions: 5
set:
  duration: 30
axes:
  - name: noise
    path: robots[sensor].sensor.noise    # the followers' sensors (the leader has none)
    values:
      - {range: 0, bearing: 0, heading: 0}
      - {range: 0.005, bearing: 0.005, heading: 0.01}
      - {range: 0.02, bearing: 0.02, heading: 0.04}
      - {range: 0.05, bearing: 0.05, heading: 0.1}
    labels: [none, low, medium, high]
  - name: latency
    path: robots[sensor].sensor.latency
    values: [0, 0.05, 0.15]
  - name: law
    path: formation[*].controller
    values:
      - {type: first_order, variant: published, lambda: [1, 1]}
      - {type: first_order, variant: lyapunov, lambda: [1, 1]}
      - {type: desai, lambda: [1, 1]}
    labels: [first_order/published, first_order/lyapunov, desai]
criteria:
  after: 20                                      # s: the band is checked from then on
  band: {l: 0.03, psi: 0.1, l13: 0.03, l23: 0.03}  # m, rad, m, m
  max_error: 5                                   # diverged beyond 5 m
  min_separation: 0.2                            # m between axle centres (a burger is 0.14 m wide)
