base: ../../fuzz/tiny_world.yaml
axes:
  - name: friction
    path: robots[*].disturbance.v
    range: {from: 0, to: 0.1, steps: 3}
    labels: [a, b, c]
criteria: {max_error: 3}
