# A poor camera: 5 Hz frames with 10 cm noise (R = 0.01 I) on a car at 1.5 m/s that bends gently.
name: hard-poor-camera
seed: 0
duration_s: 25.0
rates_hz: {physics: 500, control: 50, camera: 5}
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 1.5}
  program:
    - {until_s: 8.0}
    - {until_s: 14.0, yaw_rate_dps: 15.0}
camera: {noise: 1.0e-2}
quad:
  start: {x_m: -1.0, y_m: 0.5, z_m: 1.5}
  offset_m: [0.0, 0.0, 1.0]
