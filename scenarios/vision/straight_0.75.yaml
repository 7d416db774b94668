# The paper's speeds on the rendered camera (camera.kind: rendered, the [vision] extra): the car pulls away from
# under the hovering quad at 0.5 m/s^2 to 0.75 m/s and drives straight on; the MPC keeps it in the picture.
name: vision-straight-0.75
seed: 0
duration_s: 15.0
rates_hz: {physics: 500, control: 50, camera: 10}
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 0.0}
  program:
    - {until_s: 1.5, accel_mps2: 0.5}
    - {until_s: 15.0}
  process_noise: 1.0e-6
camera:
  kind: rendered
quad:
  start: {x_m: 0.0, y_m: 0.0, z_m: 1.0}
  offset_m: [0.0, 0.0, 1.0]
