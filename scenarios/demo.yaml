# A demonstration for the viewer: the car drives straight, sweeps through a long left curve, an S-bend and a
# stop, while the quad follows one metre above it.
name: demo
seed: 0
duration_s: 30.0
rates_hz: {physics: 500, control: 50, camera: 10}
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 1.0}
  program:
    - {until_s: 3.0, yaw_rate_dps: 0.0, accel_mps2: 0.4}
    - {until_s: 9.0, yaw_rate_dps: 30.0, accel_mps2: 0.0}
    - {until_s: 13.0, yaw_rate_dps: -35.0, accel_mps2: 0.0}
    - {until_s: 17.0, yaw_rate_dps: 35.0, accel_mps2: 0.0}
    - {until_s: 21.0, yaw_rate_dps: 0.0, accel_mps2: -0.55}
    - {until_s: 24.0, yaw_rate_dps: 0.0, accel_mps2: 0.0}
    - {until_s: 27.0, yaw_rate_dps: -20.0, accel_mps2: 0.6}
  process_noise: 1.0e-6
camera:
  noise: 1.0e-4
quad:
  start: {x_m: -1.5, y_m: 1.0, z_m: 1.5}
  offset_m: [0.0, 0.0, 1.0]
