# Regression gate for `.ci/run`: `quadtrack bench scenarios/paper scenarios/hard scenarios/traffic scenarios/real
# scenarios/landing --trials 5
# --check benchmarks/baseline.yaml`. Every trial must end ok and meet every bound. The bounds sit about 30 % above
# the worst of five trials measured on main (the figure in each comment), so that a real regression fails and
# run-to-run noise does not; the issue targets (5 cm, 10 cm for the poor camera, 2 cm for the paper) are in the README.
scenarios:
  hard-accel-14:
    tracking.pos_rmse_steady_m: {max: 0.035}    # worst 0.0257 m
    tracking.pos_err_max_steady_m: {max: 0.09}    # worst 0.068 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  hard-circle-2.5:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0152 m
    tracking.pos_err_max_steady_m: {max: 0.06}    # worst 0.040 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  hard-dropouts-30:
    tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0226 m
    tracking.pos_err_max_steady_m: {max: 0.15}    # worst 0.110 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  hard-heading-cross-180:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0147 m
    tracking.pos_err_max_steady_m: {max: 0.05}    # worst 0.032 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  hard-latency-fov:
    tracking.pos_rmse_steady_m: {max: 0.045}    # worst 0.0316 m
    tracking.pos_err_max_steady_m: {max: 0.22}    # worst 0.164 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  hard-outliers:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0153 m
    tracking.pos_err_max_steady_m: {max: 0.07}    # worst 0.052 m
    camera.rejected: {max: 25}    # worst 19
    solver.not_solved: {max: 0}
  hard-poor-camera:
    tracking.pos_rmse_steady_m: {max: 0.145}    # worst 0.1078 m
    tracking.pos_err_max_steady_m: {max: 0.37}    # worst 0.278 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  hard-s-curve-2.5:
    tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0187 m
    tracking.pos_err_max_steady_m: {max: 0.08}    # worst 0.061 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  hard-stop-and-go:
    tracking.pos_rmse_steady_m: {max: 0.035}    # worst 0.0261 m
    tracking.pos_err_max_steady_m: {max: 0.15}    # worst 0.111 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  paper-straight-0.25:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0125 m
    tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.029 m
    tracking.settle_time_s: {max: 4.0}    # worst 1.04 s; the paper's target is 4 s
    estimation.pos_rmse_m: {max: 0.014}    # worst 0.0100 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  paper-straight-0.75:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0127 m
    tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.030 m
    tracking.settle_time_s: {max: 4.0}    # worst 1.10 s; the paper's target is 4 s
    estimation.pos_rmse_m: {max: 0.014}    # worst 0.0103 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  paper-straight-1.25:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0129 m
    tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.030 m
    tracking.settle_time_s: {max: 4.0}    # worst 1.14 s; the paper's target is 4 s
    estimation.pos_rmse_m: {max: 0.016}    # worst 0.0109 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  real-circle-2:
    tracking.pos_rmse_steady_m: {max: 0.050}    # worst 0.0378 m
    tracking.pos_err_max_steady_m: {max: 0.15}    # worst 0.112 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 3}    # 1-2 solves of a run reach OSQP's iteration limit (the plan is applied)
  real-stop-and-go:
    tracking.pos_rmse_steady_m: {max: 0.080}    # worst 0.0607 m
    tracking.pos_err_max_steady_m: {max: 0.25}    # worst 0.186 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 3}    # 1-2 solves of a run reach OSQP's iteration limit (the plan is applied)
  real-straight-0.25:
    tracking.pos_rmse_steady_m: {max: 0.040}    # worst 0.0287 m
    tracking.pos_err_max_steady_m: {max: 0.11}    # worst 0.078 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 3}    # 1-2 solves of a run reach OSQP's iteration limit (the plan is applied)
  real-straight-0.75:
    tracking.pos_rmse_steady_m: {max: 0.045}    # worst 0.0342 m
    tracking.pos_err_max_steady_m: {max: 0.20}    # worst 0.148 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 3}    # 1-2 solves of a run reach OSQP's iteration limit (the plan is applied)
  real-straight-1.25:
    tracking.pos_rmse_steady_m: {max: 0.060}    # worst 0.0432 m
    tracking.pos_err_max_steady_m: {max: 0.27}    # worst 0.207 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 3}    # 1-2 solves of a run reach OSQP's iteration limit (the plan is applied)
  traffic-figure-eight-2:
    tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0230 m
    tracking.pos_err_max_steady_m: {max: 0.18}    # worst 0.134 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  traffic-highway-lane-change-14:
    tracking.pos_rmse_steady_m: {max: 0.060}    # worst 0.0455 m
    tracking.pos_err_max_steady_m: {max: 0.19}    # worst 0.146 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 3}    # 1-2 solves of a run reach OSQP's iteration limit (the plan is applied)
  traffic-random-brisk:
    tracking.pos_rmse_steady_m: {max: 0.075}    # worst 0.0573 m
    tracking.pos_err_max_steady_m: {max: 0.20}    # worst 0.152 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  traffic-random-city:
    tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0464 m
    tracking.pos_err_max_steady_m: {max: 0.18}    # worst 0.138 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  traffic-stop-and-go:
    tracking.pos_rmse_steady_m: {max: 0.035}    # worst 0.0267 m
    tracking.pos_err_max_steady_m: {max: 0.15}    # worst 0.108 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  traffic-urban-10:
    tracking.pos_rmse_steady_m: {max: 0.055}    # worst 0.0385 m
    tracking.pos_err_max_steady_m: {max: 0.28}    # worst 0.215 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  traffic-weaving-3:
    tracking.pos_rmse_steady_m: {max: 0.045}    # worst 0.0327 m
    tracking.pos_err_max_steady_m: {max: 0.15}    # worst 0.109 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  landing-braking:
    tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0169 m (the tracking part)
    landing.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    landing.position_error_m: {max: 0.10}    # worst 0.030 m
    landing.vertical_speed_mps: {max: 0.5}    # worst 0.35 m/s
    landing.horizontal_speed_mps: {max: 0.3}    # worst 0.13 m/s
    landing.stayed_s: {min: 2.0}    # least 3.76 s
    solver.not_solved: {max: 0}
  landing-circle-2:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0147 m (the tracking part)
    landing.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    landing.position_error_m: {max: 0.10}    # worst 0.010 m
    landing.vertical_speed_mps: {max: 0.5}    # worst 0.32 m/s
    landing.horizontal_speed_mps: {max: 0.3}    # worst 0.12 m/s
    landing.stayed_s: {min: 2.0}    # least 5.90 s
    solver.not_solved: {max: 0}
  landing-real-straight-5:
    tracking.pos_rmse_steady_m: {max: 0.055}    # worst 0.0397 m (the tracking part)
    landing.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    landing.position_error_m: {max: 0.10}    # worst 0.032 m
    landing.vertical_speed_mps: {max: 0.5}    # worst 0.28 m/s
    landing.horizontal_speed_mps: {max: 0.3}    # worst 0.10 m/s
    landing.stayed_s: {min: 2.0}    # least 5.14 s
    solver.not_solved: {max: 1}    # worst 1
  landing-straight-1.25:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0139 m (the tracking part)
    landing.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    landing.position_error_m: {max: 0.10}    # worst 0.015 m
    landing.vertical_speed_mps: {max: 0.5}    # worst 0.33 m/s
    landing.horizontal_speed_mps: {max: 0.3}    # worst 0.06 m/s
    landing.stayed_s: {min: 2.0}    # least 5.90 s
    solver.not_solved: {max: 0}
  landing-straight-14:
    tracking.pos_rmse_steady_m: {max: 0.060}    # worst 0.0457 m (the tracking part)
    landing.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    landing.position_error_m: {max: 0.10}    # worst 0.032 m
    landing.vertical_speed_mps: {max: 0.5}    # worst 0.34 m/s
    landing.horizontal_speed_mps: {max: 0.3}    # worst 0.11 m/s
    landing.stayed_s: {min: 2.0}    # least 5.68 s
    solver.not_solved: {max: 0}
  landing-straight-5:
    tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0170 m (the tracking part)
    landing.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    landing.position_error_m: {max: 0.10}    # worst 0.012 m
    landing.vertical_speed_mps: {max: 0.5}    # worst 0.33 m/s
    landing.horizontal_speed_mps: {max: 0.3}    # worst 0.12 m/s
    landing.stayed_s: {min: 2.0}    # least 5.88 s
    solver.not_solved: {max: 0}
