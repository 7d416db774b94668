# Heading across +-180 deg: the car drives west and turns slowly through 180 deg and back.
name: hard-heading-cross-180
seed: 0
duration_s: 20.0
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 160.0, speed_mps: 2.0}
  program:
    - {until_s: 8.0, yaw_rate_dps: 8.0}
    - {until_s: 16.0, yaw_rate_dps: -8.0}
camera: {noise: 1.0e-4}
quad:
  start: {x_m: 1.0, y_m: 0.5, z_m: 1.5, yaw_deg: 180.0}
  offset_m: [0.0, 0.0, 1.0]
