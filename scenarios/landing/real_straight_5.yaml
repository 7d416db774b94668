# yaml-language-server: $schema=../../docs/scenario.schema.json
# Landing at 5 m/s in the realistic world (preset: realistic: rotor lag, drag, wind and gusts, the quad's own
# noisy and late state estimate, model error, the camera in the body frame).
name: landing-real-straight-5
preset: realistic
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
