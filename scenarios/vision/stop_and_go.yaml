# Stop and go on the rendered camera: the car starts and brakes at 2 m/s^2 three times; braking, the quad pitches
# back and its camera swings forward, away from the car.
name: vision-stop-and-go
seed: 0
duration_s: 15.0
rates_hz: {physics: 500, control: 50, camera: 10}
car:
  start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, speed_mps: 0.0}
  program:
    - {until_s: 1.5, accel_mps2: 2.0}
    - {until_s: 4.0}
    - {until_s: 5.5, accel_mps2: -2.0}
    - {until_s: 6.5}
    - {until_s: 8.0, accel_mps2: 2.0}
    - {until_s: 10.0, yaw_rate_dps: 30.0}
    - {until_s: 11.5, accel_mps2: -2.0}
    - {until_s: 15.0}
  process_noise: 1.0e-6
camera:
  kind: rendered
quad:
  start: {x_m: 0.0, y_m: 0.0, z_m: 1.0}
  offset_m: [0.0, 0.0, 1.0]
