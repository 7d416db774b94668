# A car accelerating at 2 m/s^2 to 14 m/s (50 km/h, the speed at which quadrotors have landed on cars),
# then cruising: 200 m of road.
name: hard-accel-14
seed: 0
duration_s: 20.0
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 0.0}
  program:
    - {until_s: 7.0, accel_mps2: 2.0}
camera: {noise: 1.0e-4}
quad:
  start: {x_m: -1.0, y_m: 0.5, z_m: 1.5}
  offset_m: [0.0, 0.0, 1.0]
limits: {max_distance_m: 100.0}
