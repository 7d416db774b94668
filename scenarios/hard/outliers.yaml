# 5 % of the frames carry a 1 m gross error (a mis-detection), on a car at 2 m/s with a bend.
name: hard-outliers
seed: 0
duration_s: 25.0
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 2.0}
  program:
    - {until_s: 8.0}
    - {until_s: 14.0, yaw_rate_dps: 20.0}
camera: {noise: 1.0e-4, outlier_prob: 0.05, outlier_m: 1.0}
quad:
  start: {x_m: -1.0, y_m: 0.5, z_m: 1.5}
  offset_m: [0.0, 0.0, 1.0]
