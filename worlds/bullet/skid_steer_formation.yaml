# A leader-follower formation of 10 kg four-wheel skid steers
# (robots/skid_steer/urdf/skid_steer_4wd.urdf) on the Bullet engine, the
# default scenario's shape at twice its size: the leader on a circle of
# radius 4 m at 0.3 m/s, r2 keeping (l, psi) = (1 m, 2 pi / 3) to it, r3
# keeping (l13, l23) = (1 m, 1.732 m) to r1 and r2. The wheels' speeds come
# from the skid-steer ICR model (chi = 1.64 estimated from the layout) and
# the encoders read through it. Sensors as in the default world: 30 Hz,
# 20 ms latency, noise, 2 % dropouts. A grass patch (mu = 0.6, rolling
# resistance) lies across the path at x in [2, 3]. Physics at 1 kHz,
# control at 100 Hz.
engine: bullet
time_step: 0.001
control_rate: 100
duration: 40
log_rate: 50
seed: 7

ground:
  friction: 1.0
  patches:
    - {name: grass, x_min: 2, y_min: -1, x_max: 3, y_max: 4, friction: 0.6, rolling_friction: 0.002}

robots:
  - name: r1
    urdf: ../../robots/skid_steer/urdf/skid_steer_4wd.urdf
    pose: [0, 0, 0]
    limits: {v_max: 1.0, w_max: 2.0}
    trajectory: {type: circle, v: 0.3, radius: 4.0}
  - name: r2
    urdf: ../../robots/skid_steer/urdf/skid_steer_4wd.urdf
    pose: [-1.0, 0.5, 0.3]
    d: 0.2
    limits: {v_max: 1.0, w_max: 2.0, a_max: 1.0, alpha_max: 3.0}
    sensor: &lidar
      rate: 30
      latency: 0.02
      noise: {range: 0.005, bearing: 0.005, heading: 0.01}
      dropout: 0.02
      range_max: 5.0
  - name: r3
    urdf: ../../robots/skid_steer/urdf/skid_steer_4wd.urdf
    pose: [-1.0, -1.2, 0]
    d: 0.2
    limits: {v_max: 1.0, w_max: 2.0, a_max: 1.0, alpha_max: 3.0}
    sensor: *lidar

formation:
  - follower: r2
    leader: r1
    desired: {l: 1.0, psi: 2*pi/3}
    controller: {type: first_order, variant: lyapunov, lambda: [1, 1]}
  - follower: r3
    leaders: [r1, r2]
    desired: {l13: 1.0, l23: 1.732}
    controller: {type: first_order, variant: lyapunov, lambda: [1, 1]}
