# yaml-language-server: $schema=../../docs/scenario.schema.json
# Landing on a car driving a circle at 2 m/s and 28.6 deg/s (radius 4 m): the landing begins at 8 s and the quad
# must stand on the pad, turning with the car, to the end.
name: landing-circle-2
seed: 0
duration_s: 16.0
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 2.0}
  program:
    - {until_s: 16.0, yaw_rate_dps: 28.6479}
quad:
  start: {x_m: -1.0, y_m: 0.5, z_m: 1.5}
  mission: {kind: land, start_s: 8.0}
