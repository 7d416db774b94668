# yaml-language-server: $schema=../../docs/scenario.schema.json
# Landing on the car at 5 m/s (18 km/h): it accelerates from rest to 5 m/s in 2.5 s, the quad tracks, then
# lands from 8 s on and must stand on the pad to the end.
name: landing-straight-5
seed: 0
duration_s: 16.0
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 0.0}
  program:
    - {until_s: 2.5, accel_mps2: 2.0}
    - {until_s: 16.0}
quad:
  start: {x_m: -1.0, y_m: 0.5, z_m: 1.5}
  mission: {kind: land, start_s: 8.0}
limits: {max_distance_m: 100.0}
