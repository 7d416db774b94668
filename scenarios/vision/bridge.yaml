# A scripted occlusion on the rendered camera: the car drives at 2 m/s under a bridge 3 m long (x 10 to 13 m), out
# of the camera's sight for about 1.5 s; the quad flies on along the prediction, climbs after a second without a
# frame (quad.lost_after_s, search_climb_m) and reacquires the car beyond it (tracking.reacquire_s). The deck is
# drawn only (world.occluders): the quad flies over it, through nothing it could hit.
name: vision-bridge
seed: 0
duration_s: 15.0
rates_hz: {physics: 500, control: 50, camera: 10}
world:
  occluders:
    - {centre_m: [11.5, 0.0, 0.75], size_m: [3.0, 4.0, 0.1]}
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 0.0}
  program:
    - {until_s: 2.0, accel_mps2: 1.0}
    - {until_s: 15.0}
  process_noise: 1.0e-6
camera:
  kind: rendered
quad:
  start: {x_m: 0.0, y_m: 0.0, z_m: 1.0}
  offset_m: [0.0, 0.0, 1.0]
