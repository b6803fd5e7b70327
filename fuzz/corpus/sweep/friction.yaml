# Part of the robustness campaign on TurtleBot3s on Bullet (ROBUSTNESS.md;
# run all of it with scripts/robustness.sh). Base: worlds/bullet/robustness_base.yaml
# (three burgers, two l-psi followers, a 30 Hz sensor). One axis: ground friction (Coulomb, lateral too), 1.0 down to 0.005.
# Every law runs with the same second-order gains in its published and mapped
# forms (scaled to metres: k 2, lambda_r 0.5, theta_hat0 ~ 1 cm, sigma 0.2).
#   formation sweep worlds/sweeps/robustness_bullet/friction.yaml --out out/robustness/friction
description: >-
  Ground friction x law: the lowest friction (largest slip) each law holds the formation on.
base: ../bullet/robustness_base.yaml
seed: 101
repetitions: 3
axes:
  - name: friction
    path: ground.friction
    values: [1.0, 0.5, 0.2, 0.1, 0.05, 0.02, 0.01, 0.005]
  - name: law
    path: formation[*].controller
    values:
      - {type: first_order, variant: published, lambda: [1, 1]}
      - {type: first_order, variant: lyapunov, lambda: [1, 1]}
      - {type: second_order, variant: published, k: [2, 2], lambda_r: [0.5, 0.5], gamma: 0.05, theta_hat0: [0.005, 0.01, 0.01], sigma: 0.2}
      - {type: second_order, variant: mapped, k: [2, 2], lambda_r: [0.5, 0.5], gamma: 0.05, theta_hat0: [0.005, 0.01, 0.01], sigma: 0.2}
      - {type: desai, lambda: [1, 1]}
    labels: [first_order/published, first_order/lyapunov, second_order/published, second_order/mapped, desai]
criteria:
  after: 15                        # s: the band is checked from then on (runs are 22 s)
  band: {l: 0.05, psi: 0.15}       # m, rad, on both links
  max_error: 3                     # diverged beyond 3 m
  min_separation: 0.18             # m between axle centres (a burger is 0.14 m wide)
