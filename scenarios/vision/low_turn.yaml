# A low turn: the quad 0.8 m above the car (its camera 0.5 m above the fiducial, whose centre may stray 0.38 m
# along the picture's height before the fiducial leaves the picture; the view constraint holds it within 0.19 m
# along it and 0.26 m across); the car pulls away
# to 2 m/s and turns at 60 deg/s (2.1 m/s^2 sideways) one way and back. Without the view constraint
# (mpc.keep_in_view: false) the quad's roll into the turn and its lag swing the car out of the picture.
name: vision-low-turn
seed: 0
duration_s: 12.0
rates_hz: {physics: 500, control: 50, camera: 10}
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 0.0}
  program:
    - {until_s: 3.0, accel_mps2: 0.667}
    - {until_s: 5.0}
    - {until_s: 6.5, yaw_rate_dps: 60.0}
    - {until_s: 8.0, yaw_rate_dps: -60.0}
    - {until_s: 12.0}
  process_noise: 1.0e-6
camera:
  kind: rendered
quad:
  start: {x_m: 0.0, y_m: 0.0, z_m: 0.8}
  offset_m: [0.0, 0.0, 0.8]
