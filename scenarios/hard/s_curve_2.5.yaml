# An S-curve at 2.5 m/s: left and right bends of 90 deg at 30 deg/s, with straights between.
name: hard-s-curve-2.5
seed: 0
duration_s: 25.0
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 2.5}
  program:
    - {until_s: 3.0}
    - {until_s: 6.0, yaw_rate_dps: 30.0}
    - {until_s: 8.0}
    - {until_s: 14.0, yaw_rate_dps: -30.0}
    - {until_s: 16.0}
    - {until_s: 22.0, yaw_rate_dps: 30.0}
camera: {noise: 1.0e-4}
quad:
  start: {x_m: -1.0, y_m: 0.5, z_m: 1.5}
  offset_m: [0.0, 0.0, 1.0]
