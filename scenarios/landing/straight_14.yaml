# yaml-language-server: $schema=../../docs/scenario.schema.json
# Landing on the car at 14 m/s (50 km/h, the speed Borowczyk et al. 2017 landed at): it accelerates at 2 m/s^2
# for 7 s, the quad tracks, then lands from 10 s on and must stand on the pad to the end.
name: landing-straight-14
seed: 0
duration_s: 18.0
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 0.0}
  program:
    - {until_s: 7.0, accel_mps2: 2.0}
    - {until_s: 18.0}
quad:
  start: {x_m: -1.0, y_m: 0.5, z_m: 1.5}
  mission: {kind: land, start_s: 10.0}
limits: {max_distance_m: 100.0}
