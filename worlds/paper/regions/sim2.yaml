# Region of attraction of simulation 2 (worlds/paper/sim2_second_order.yaml):
# the follower starts at l_d + dl, psi_d + dpsi (q_d = (400, 2 pi/3)), heading
# and speed the leader's, under each law, at the world's step (0.1 ms) and a
# tenth of it. `formation reproduce` runs it and reports, per law, the largest
# initial error in l and in psi from which the formation still converges, and
# the map over both (REPRODUCTION.md, docs/reproduction/regions_sim2.png).
#   formation sweep worlds/paper/regions/sim2.yaml --out out/regions/sim2
# Converges: every error inside the band (l: 0.5 % of l_d, psi: 10 mrad) from
# 45 s to the end of the 60 s run; diverged: an error past 1e5 (the run stops).
# The grid is finer near the formation (the paper world starts at (-10, -0.05)
# and `formation reproduce`'s far start at (-40, -0.2)); a run at 10 us is 6
# million steps.
description: >-
  Region of attraction of simulation 2: initial error in l x initial error in psi x law x step.
base: ../sim2_second_order.yaml
axes:
  - name: law
    path: formation[*].controller
    values:
      - {type: second_order, variant: published, k: [1, 2], lambda_r: [1, 1], k_eps: 1, gamma: 4, theta_hat0: [1, 2, 3], eps0: 1}
      - {type: second_order, variant: mapped, k: [1, 2], lambda_r: [1, 1], k_eps: 1, gamma: 4, theta_hat0: [1, 2, 3], eps0: 1}
      - {type: desai, lambda: [1, 1]}
    labels: [published, mapped, desai]
  - name: dt
    path: time_step
    values: [0.0001, 0.00001]
    labels: ['1e-4', '1e-5']
  - name: dl
    path: robots[name=follower].place.l
    values: [100, 300, 360, 400, 440, 500, 700]
    labels: ['-300', '-100', '-40', '0', '40', '100', '300']
  - name: dpsi
    path: robots[name=follower].place.psi
    values: [2*pi/3 - 1.5, 2*pi/3 - 0.5, 2*pi/3 - 0.2, 2*pi/3, 2*pi/3 + 0.2, 2*pi/3 + 0.5, 2*pi/3 + 1.5]
    labels: ['-1.5', '-0.5', '-0.2', '0', '0.2', '0.5', '1.5']
criteria:
  after: 45
  band: {l: 2, psi: 0.01}
  max_error: 1e5
