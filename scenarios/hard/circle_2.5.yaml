# A circle of radius 5 m at 2.5 m/s (28.6 deg/s): a sustained turn the paper's constant-heading model lacks;
# the heading crosses +-180 deg once a lap.
name: hard-circle-2.5
seed: 0
duration_s: 25.0
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 2.5}
  program:
    - {until_s: 25.0, yaw_rate_dps: 28.6479, accel_mps2: 0.0}
camera: {noise: 1.0e-4}
quad:
  start: {x_m: -1.0, y_m: 0.5, z_m: 1.5}
  offset_m: [0.0, 0.0, 1.0]
