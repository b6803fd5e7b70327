description: noise x latency x law on a small world
base: ../../fuzz/tiny_world.yaml
seed: 2024
repetitions: 2
set: {duration: 0.5}
axes:
  - name: noise
    path: robots[sensor].sensor.noise
    values: [{range: 0, bearing: 0}, {range: 0.02, bearing: 0.02, heading: 0.04}]
    labels: [none, high]
  - name: latency
    path: robots[sensor].sensor.latency
    values: [0, 0.05]
  - name: law
    path: formation[*].controller
    values: [{type: first_order, variant: published}, {type: desai, lambda: [1, 1]}]
criteria: {after: 0.2, band: {l: 0.03, psi: 0.1, l13: 0.03, l23: 0.03}, max_error: 5, min_separation: 0.2}
