# Robust twin of the paper's simulation 2 (worlds/paper/sim2_second_order.yaml):
# the same law (22)-(28), gains, formation, sinusoidal leader, initial state,
# engine and units, with a realistic relative sensor in place of the ideal
# one and a constant disturbance on the follower's accelerations. It
# exercises the paper's claim that the law holds the formation "in the
# presence of disturbances, uncertainties, and unknown dynamics" (section 5).
#
# As in the paper world (the paper states q_d and the gains; the rest are
# that file's choices, for the reasons given there): q_d = (l12, psi12) =
# (400, 2 pi/3); K = diag(1, 2), Lambda_r = I, k_eps = 1, gamma = 4,
# theta_hat(0) = (1, 2, 3), eps(0) = 1; variant mapped, u = G^-1 (K r + V_R)
# (the printed form diverges at psi_d = 2 pi/3); d = 20; the leader on
# y = 100 sin(2 pi x / 2000) at 20 units/s along its axis; the follower at
# l = 390, psi = 2 pi/3 - 0.05, moving at the leader's speed; the kinematic
# engine, no limits; 60 s at 0.1 ms, logged at 100 Hz.
#
# Changed, and why (the paper gives neither its sensor nor its disturbance):
# - Sensor: as in sim1_first_order_robust.yaml (the TurtleBot3 sensor of
#   worlds/default.yaml at 400 units a metre, l12 = 400 units for 1 m:
#   noise 2 units / 0.005 rad / 0.01 rad, 2 % dropouts, 20 ms latency, range
#   limit 1400, sampled at 100 Hz), with its rate estimates low-passed,
#   rate_filter_tau 0.1 s as in worlds/bullet/robustness_base.yaml: the law
#   runs on e' = -q', and raw differences of these samples are noise of
#   about 280 units/s in l'. The law acts only on fresh samples (100 Hz),
#   where the paper world acts every 0.1 ms.
# - Disturbance: a = -3 units/s^2, alpha = 0.05 rad/s^2 added to the
#   follower's accelerations after its command (engine disturbance a, alpha;
#   its odometry does not see it). V_R, with rho = s^T theta_hat, is the term
#   meant to dominate a bounded uncertainty in q'' = G u + (leader terms),
#   and a constant acceleration offset enters exactly there (a speed offset
#   would not test it: the follower's commanded speed absorbs it through r).
#   At the desired formation G (a, alpha) = (2.4, 0.005) in (l'', psi''),
#   above rho = 1 at zero error with theta_hat(0), so theta_hat has to grow
#   to reject it. For a slowly varying one, add a_amplitude,
#   alpha_amplitude and frequency (Hz).
# - Settling bands: the default for a noisy sensor, 3 sigma of its noise (6
#   units in l, 0.034 rad in psi), where the paper world's are 0.4 units
#   and 1 mrad.
#
# Adaptation off (the gamma = 0 comparison): `gamma` does not accept 0 (it
# is validated in [1e-6, 1e6]); set `gamma: 1e-6`. theta_hat then stays
# within gamma times the integral of s^T |r| of theta_hat(0) = (1, 2, 3):
# V_R keeps its initial bound and stops adapting (rho still grows with |e|,
# through s). To remove the robust term too, also set
# `theta_hat0: [0, 0, 0]` (u = G^-1 K r).
engine: kinematic
time_step: 0.0001
duration: 60
log_rate: 100
seed: 1

robots:
  - name: leader
    # Heading atan(2 pi 100 / 2000) = 0.3044 rad: tangent to the path at x = 0.
    pose: [0, 0, 0.30443]
    velocity: [20.96, 0]
    trajectory: {type: sinusoid, speed: 20, amplitude: 100, wavelength: 2000}
  - name: follower
    place: {relative_to: leader, l: 390, psi: 2*pi/3 - 0.05}
    velocity: [20.96, 0]
    d: 20
    sensor:
      rate: 100
      latency: 0.02
      noise: {range: 2, bearing: 0.005, heading: 0.01}
      dropout: 0.02
      range_max: 1400
      rate_filter_tau: 0.1
    disturbance: {a: -3, alpha: 0.05}

formation:
  - follower: follower
    leader: leader
    desired: {l: 400, psi: 2*pi/3}
    controller:
      type: second_order
      variant: mapped
      k: [1, 2]
      lambda_r: [1, 1]
      k_eps: 1
      gamma: 4
      theta_hat0: [1, 2, 3]
      eps0: 1
