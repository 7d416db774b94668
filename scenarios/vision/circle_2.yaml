# A circle on the rendered camera: the car pulls away to 2 m/s and drives a circle of 2.9 m radius (40 deg/s).
name: vision-circle-2
seed: 0
duration_s: 15.0
rates_hz: {physics: 500, control: 50, camera: 10}
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 0.0}
  program:
    - {until_s: 2.0, accel_mps2: 1.0}
    - {until_s: 15.0, yaw_rate_dps: 40.0}
  process_noise: 1.0e-6
camera:
  kind: rendered
quad:
  start: {x_m: 0.0, y_m: 0.0, z_m: 1.0}
  offset_m: [0.0, 0.0, 1.0]
