# A low, aggressive turn in a narrow view: the quad 0.8 m above the car with a 60 degree camera; the car runs at
# 3 m/s and turns at 90 deg/s (4.7 m/s^2 sideways) and back. Without the view constraint (mpc.keep_in_view: false)
# the quad's roll and its lag swing the car out of the picture.
name: vision-low-turn
seed: 0
duration_s: 12.0
rates_hz: {physics: 500, control: 50, camera: 10}
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 0.0}
  program:
    - {until_s: 3.0, accel_mps2: 1.0}
    - {until_s: 5.0}
    - {until_s: 6.5, yaw_rate_dps: 90.0}
    - {until_s: 8.0, yaw_rate_dps: -90.0}
    - {until_s: 12.0}
  process_noise: 1.0e-6
camera:
  kind: rendered
  fov_deg: 60.0
quad:
  start: {x_m: 0.0, y_m: 0.0, z_m: 0.8}
  offset_m: [0.0, 0.0, 0.8]
