# yaml-language-server: $schema=../../docs/scenario.schema.json
# Landing on the car's roof pad (quad.mission: land): the paper's straight drive at 1.25 m/s, tracking for 8 s,
# then the approach, the descent and touchdown; the quad must stay on the pad, rotors idle, to the end.
name: landing-straight-1.25
seed: 0
duration_s: 16.0
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 1.25}
  program:
    - {until_s: 16.0}
quad:
  start: {x_m: -1.0, y_m: 0.5, z_m: 1.5}
  mission: {kind: land, start_s: 8.0}
