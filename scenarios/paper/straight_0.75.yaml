# The paper's experiment (section V): a car at constant velocity and heading, 0.75 m/s, with the paper's
# process and sensor noise (Q = 1e-6 I, R = 1e-4 I) and a 10 Hz camera; five trials are seeds 0..4.
name: paper-straight-0.75
seed: 0
duration_s: 20.0
rates_hz: {physics: 500, control: 50, camera: 10}
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 0.75}
  program:
    - {until_s: 20.0, yaw_rate_dps: 0.0, accel_mps2: 0.0}
  process_noise: 1.0e-6
camera:
  noise: 1.0e-4
quad:
  start: {x_m: -1.0, y_m: 0.5, z_m: 1.5}
  offset_m: [0.0, 0.0, 1.0]
