# yaml-language-server: $schema=../../docs/scenario.schema.json
# Landing on a car that brakes during the descent: 5 m/s, then 1.5 m/s^2 of braking from 8.6 s (while the quad is
# coming down) to a stop at 11.9 s; the quad stays on the pad through the stop.
name: landing-braking
seed: 0
duration_s: 18.0
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 5.0}
  program:
    - {until_s: 8.6}
    - {until_s: 11.93, accel_mps2: -1.5}
    - {until_s: 18.0}
quad:
  start: {x_m: -1.0, y_m: 0.5, z_m: 1.5}
  mission: {kind: land, start_s: 8.0}
limits: {max_distance_m: 100.0}
