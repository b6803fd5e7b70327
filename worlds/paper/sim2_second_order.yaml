# The paper's simulation 2 (section 4.2, figures 8-9): second-order robust
# adaptive law (22)-(28), leader-follower (l-psi), with the leader on a
# sinusoidal path, in the paper's own units on the ideal kinematic engine.
#
# Stated by the paper: q_d = (l12, psi12) = (400, 2 pi/3), K = diag(1, 2),
# k_eps = 1, gamma = 4, theta_hat(0) = (1, 2, 3), eps(0) = 1, Lambda_r = I
# (r = e' + e), a sinusoidal leader path (figure 9). Claimed: errors -> 0;
# the sinusoidal path is tracked.
#
# Not stated by the paper, chosen here:
# - d = 20 (5 % of l12, as in simulation 1); the leader's d is 0.
# - The leader's path: y = 100 sin(2 pi x / 2000) from the origin, travelled
#   at 20 units/s along its axis (x; one period in 100 s; the shape of
#   figure 9), so 20.96 units/s along the path at the start, where its
#   heading is atan(2 pi 100 / 2000) = 0.3044 rad.
# - The follower starts 10 units short of the desired distance and 0.05 rad
#   off the desired bearing (l = 390, psi = 2 pi/3 - 0.05), heading along the
#   leader's initial heading and moving at the leader's speed. The paper's
#   regressor s = (1, |e|, |e|^2) makes rho grow with the square of the error
#   in its own units: from a 4x initial error, at this step, theta_hat runs
#   away (at a tenth of it the same start converges; `formation reproduce`
#   judges every claim at dt, dt/10 and, where a verdict changed, dt/100).
# - A 0.1 ms step: V_R acts like a relay of height rho, and at 1 ms its
#   discrete-time chatter already feeds theta_hat's growth from a 10-unit
#   error until the run diverges (`formation reproduce` also starts at 1 ms).
# - variant mapped: u = G^-1 (K r + V_R). The printed form (u fed straight to
#   the accelerations) diverges at psi_d = 2 pi/3 at this step and does not
#   converge at smaller ones; `formation reproduce` runs both. No leakage
#   (sigma = 0); min_range 0.001 at its default.
# - An ideal sensor (no noise, bias, latency or dropouts; a full field of
#   view, no range limit) sampling at every step; its rate estimates are
#   differences of its successive samples, unfiltered. The law runs at
#   every step.
# - No disturbance added (the paper's "disturbance and uncertainty" gives no
#   signal; the unknowns to the follower are the leader's velocity and
#   acceleration). No speed or acceleration limits.
# - 60 s, logged at 100 Hz, seed 1 (nothing here is random).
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
    sensor: {}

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
