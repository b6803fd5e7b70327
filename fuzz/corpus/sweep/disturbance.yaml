# Part of the robustness campaign on TurtleBot3s on Bullet (ROBUSTNESS.md;
# run all of it with scripts/robustness.sh). Base: worlds/bullet/robustness_base.yaml
# (three burgers, two l-psi followers, a 30 Hz sensor). One axis: a constant
# force against each follower's heading (a headwind), at its base's centre
# of mass, force_x = -F (N), on 1.0 kg burgers on friction 1. The wheel
# motors hold it: a burger drives straight at 0.2 m/s against up to 5.5 N and
# standing slides from about 6 N (measured); a follower that must turn hard
# against it stalls sooner, one wheel spinning. Sideways, static friction
# alone holds a burger up to about mu m g = 9.8 N whatever the law does; from
# behind, 1.3 N already tips a burger forward onto its chassis (its centre of
# mass is 4 mm behind the axle). The steps near 4 N find where each law
# stops holding the formation.
# Every law runs with the same second-order gains in its published and mapped
# forms (scaled to metres: k 2, lambda_r 0.5, theta_hat0 ~ 1 cm, sigma 0.2).
#   formation sweep worlds/sweeps/robustness_bullet/disturbance.yaml --out out/robustness/disturbance
description: >-
  Disturbance (a headwind force on each follower) x law on Bullet.
base: ../bullet/robustness_base.yaml
seed: 107
repetitions: 3
axes:
  - name: disturbance
    path: robots[sensor].disturbance.force_x
    values: [0, -1, -2, -3, -4, -4.5, -5, -5.5, -6, -7]
    labels: ['0', '1', '2', '3', '4', '4.5', '5', '5.5', '6', '7']   # F, N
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
