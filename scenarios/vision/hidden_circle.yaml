# The car starts out of the picture: it drives a circle of 5 m radius at 2 m/s (22.9 deg/s) from the start, while
# the quad starts 1.8 m behind it and 1 m up, its rendered camera's picture (0.7 m either way of its centre at
# that height) on the ground behind the car. Before the first frame the autopilot searches (quad.acquire_climb_m:
# it climbs for a wider view and flies an expanding square centred on its start); tracking.acquire_s is the time
# to the first frame.
name: vision-hidden-circle
seed: 0
duration_s: 30.0
rates_hz: {physics: 500, control: 50, camera: 10}
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 2.0}
  program:
    - {until_s: 30.0, yaw_rate_dps: 22.918}
  process_noise: 1.0e-6
camera:
  kind: rendered
quad:
  start: {x_m: -1.8, y_m: 0.0, z_m: 1.0}
  offset_m: [0.0, 0.0, 1.0]
