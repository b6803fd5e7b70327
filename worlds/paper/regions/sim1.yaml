# Region of attraction of simulation 1 (worlds/paper/sim1_first_order.yaml):
# the follower starts at l_d + dl, psi_d + dpsi (q_d = (200, 2 pi/3)), heading
# the leader's, at rest, under each law, at the world's step (1 ms) and a tenth
# of it. `formation reproduce` runs it and reports, per law, the largest
# initial error in l and in psi from which the formation still converges, and
# the map over both (REPRODUCTION.md, docs/reproduction/regions_sim1.png).
#   formation sweep worlds/paper/regions/sim1.yaml --out out/regions/sim1
# Converges: every error inside the band (l: 0.5 % of l_d, psi: 10 mrad) from
# 20 s to the end of the 30 s run. dl = 0 with dpsi = 0 starts in formation.
description: >-
  Region of attraction of simulation 1: initial error in l x initial error in psi x law x step.
base: ../sim1_first_order.yaml
axes:
  - name: law
    path: formation[*].controller
    values:
      - {type: first_order, variant: published, lambda: [10, 10], gamma_bar0: [0, 0]}
      - {type: first_order, variant: lyapunov, lambda: [10, 10], gamma_bar0: [0, 0]}
      - {type: desai, lambda: [10, 10]}
    labels: [published, lyapunov, desai]
  - name: dt
    path: time_step
    values: [0.001, 0.0001]
    labels: ['1e-3', '1e-4']
  - name: dl
    path: robots[name=follower].place.l
    values: [50, 100, 150, 200, 300, 400, 600]
    labels: ['-150', '-100', '-50', '0', '100', '200', '400']
  - name: dpsi
    path: robots[name=follower].place.psi
    values: [2*pi/3 - 2, 2*pi/3 - 1, 2*pi/3 - 0.5, 2*pi/3, 2*pi/3 + 0.5, 2*pi/3 + 1, 2*pi/3 + 2]
    labels: ['-2', '-1', '-0.5', '0', '0.5', '1', '2']
criteria:
  after: 20
  band: {l: 1, psi: 0.01}
  max_error: 1e5
