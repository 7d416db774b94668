# Regression gate for `.ci/run`: `quadtrack bench scenarios/paper scenarios/hard scenarios/traffic scenarios/real
# scenarios/landing scenarios/grasp scenarios/vision --trials 5 --check benchmarks/baseline.yaml --require-all`. Every trial must
# end ok and meet every bound (the grasp scenarios' entries are written by hand from such a bench, in the same way;
# their grasp bounds are the grasp issue's targets). Made by `python benchmarks/make_baseline.py RESULTS.jsonl` from such a bench: the bounds sit about
# 30 % above the worst of five trials (the figure in each comment), so that a real regression fails and run-to-run
# noise does not; the issue targets (5 cm, 10 cm for the poor camera, 2 cm for the paper) are in the README.
scenarios:
  hard-accel-14:
    tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0229 m
    tracking.pos_err_max_steady_m: {max: 0.08}    # worst 0.057 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  hard-circle-2.5:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0131 m
    tracking.pos_err_max_steady_m: {max: 0.05}    # worst 0.038 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  hard-dropouts-30:
    tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0191 m
    tracking.pos_err_max_steady_m: {max: 0.12}    # worst 0.089 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  hard-heading-cross-180:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0121 m
    tracking.pos_err_max_steady_m: {max: 0.05}    # worst 0.032 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  hard-latency-fov:
    tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0181 m
    tracking.pos_err_max_steady_m: {max: 0.09}    # worst 0.068 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  hard-outliers:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0143 m
    tracking.pos_err_max_steady_m: {max: 0.06}    # worst 0.044 m
    camera.rejected: {max: 25}    # worst 19
    solver.not_solved: {max: 0}
  hard-poor-camera:
    tracking.pos_rmse_steady_m: {max: 0.135}    # worst 0.1029 m
    tracking.pos_err_max_steady_m: {max: 0.33}    # worst 0.249 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  hard-s-curve-2.5:
    tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0185 m
    tracking.pos_err_max_steady_m: {max: 0.10}    # worst 0.072 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  hard-stop-and-go:
    tracking.pos_rmse_steady_m: {max: 0.035}    # worst 0.0246 m
    tracking.pos_err_max_steady_m: {max: 0.13}    # worst 0.095 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  paper-straight-0.25:
    tracking.pos_rmse_steady_m: {max: 0.015}    # worst 0.0104 m
    tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.025 m
    tracking.settle_time_s: {max: 4.0}    # worst 0.96 s; the paper's target is 4 s
    estimation.pos_rmse_m: {max: 0.012}    # worst 0.0090 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  paper-straight-0.75:
    tracking.pos_rmse_steady_m: {max: 0.015}    # worst 0.0112 m
    tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.024 m
    tracking.settle_time_s: {max: 4.0}    # worst 1.04 s; the paper's target is 4 s
    estimation.pos_rmse_m: {max: 0.014}    # worst 0.0093 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  paper-straight-1.25:
    tracking.pos_rmse_steady_m: {max: 0.015}    # worst 0.0112 m
    tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.024 m
    tracking.settle_time_s: {max: 4.0}    # worst 1.14 s; the paper's target is 4 s
    estimation.pos_rmse_m: {max: 0.014}    # worst 0.0100 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  real-circle-2:
    tracking.pos_rmse_steady_m: {max: 0.035}    # worst 0.0241 m
    tracking.pos_err_max_steady_m: {max: 0.09}    # worst 0.066 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  real-stop-and-go:
    tracking.pos_rmse_steady_m: {max: 0.090}    # worst 0.0665 m
    tracking.pos_err_max_steady_m: {max: 0.39}    # worst 0.295 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  real-straight-0.25:
    tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0201 m
    tracking.pos_err_max_steady_m: {max: 0.07}    # worst 0.052 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  real-straight-0.75:
    tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0205 m
    tracking.pos_err_max_steady_m: {max: 0.09}    # worst 0.066 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  real-straight-1.25:
    tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0202 m
    tracking.pos_err_max_steady_m: {max: 0.09}    # worst 0.069 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  traffic-figure-eight-2:
    tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0203 m
    tracking.pos_err_max_steady_m: {max: 0.17}    # worst 0.127 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  traffic-highway-lane-change-14:
    tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0499 m
    tracking.pos_err_max_steady_m: {max: 0.25}    # worst 0.188 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  traffic-random-brisk:
    tracking.pos_rmse_steady_m: {max: 0.080}    # worst 0.0593 m
    tracking.pos_err_max_steady_m: {max: 0.25}    # worst 0.186 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  traffic-random-city:
    tracking.pos_rmse_steady_m: {max: 0.060}    # worst 0.0459 m
    tracking.pos_err_max_steady_m: {max: 0.19}    # worst 0.143 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  traffic-stop-and-go:
    tracking.pos_rmse_steady_m: {max: 0.035}    # worst 0.0268 m
    tracking.pos_err_max_steady_m: {max: 0.14}    # worst 0.102 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  traffic-urban-10:
    tracking.pos_rmse_steady_m: {max: 0.055}    # worst 0.0399 m
    tracking.pos_err_max_steady_m: {max: 0.30}    # worst 0.229 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  traffic-weaving-3:
    tracking.pos_rmse_steady_m: {max: 0.045}    # worst 0.0311 m
    tracking.pos_err_max_steady_m: {max: 0.14}    # worst 0.104 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
  landing-braking:
    tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0156 m
    tracking.pos_err_max_steady_m: {max: 0.06}    # worst 0.041 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    landing.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    landing.position_error_m: {max: 0.1}    # worst 0.043 m
    landing.vertical_speed_mps: {max: 0.5}    # worst 0.323 m/s
    landing.horizontal_speed_mps: {max: 0.3}    # worst 0.107 m/s
    landing.stayed_s: {min: 2}    # least 3.760 s
  landing-circle-2:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0127 m
    tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.030 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    landing.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    landing.position_error_m: {max: 0.1}    # worst 0.020 m
    landing.vertical_speed_mps: {max: 0.5}    # worst 0.309 m/s
    landing.horizontal_speed_mps: {max: 0.3}    # worst 0.132 m/s
    landing.stayed_s: {min: 2}    # least 6.020 s
  landing-real-straight-5:
    tracking.pos_rmse_steady_m: {max: 0.040}    # worst 0.0271 m
    tracking.pos_err_max_steady_m: {max: 0.06}    # worst 0.044 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    landing.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    landing.position_error_m: {max: 0.1}    # worst 0.031 m
    landing.vertical_speed_mps: {max: 0.5}    # worst 0.339 m/s
    landing.horizontal_speed_mps: {max: 0.3}    # worst 0.127 m/s
    landing.stayed_s: {min: 2}    # least 5.500 s
  landing-straight-1.25:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0127 m
    tracking.pos_err_max_steady_m: {max: 0.05}    # worst 0.035 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    landing.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    landing.position_error_m: {max: 0.1}    # worst 0.013 m
    landing.vertical_speed_mps: {max: 0.5}    # worst 0.312 m/s
    landing.horizontal_speed_mps: {max: 0.3}    # worst 0.073 m/s
    landing.stayed_s: {min: 2}    # least 6.000 s
  landing-straight-14:
    tracking.pos_rmse_steady_m: {max: 0.060}    # worst 0.0435 m
    tracking.pos_err_max_steady_m: {max: 0.17}    # worst 0.127 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    landing.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    landing.position_error_m: {max: 0.1}    # worst 0.035 m
    landing.vertical_speed_mps: {max: 0.5}    # worst 0.312 m/s
    landing.horizontal_speed_mps: {max: 0.3}    # worst 0.157 m/s
    landing.stayed_s: {min: 2}    # least 5.860 s
  landing-straight-5:
    tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0156 m
    tracking.pos_err_max_steady_m: {max: 0.05}    # worst 0.037 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    landing.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    landing.position_error_m: {max: 0.1}    # worst 0.018 m
    landing.vertical_speed_mps: {max: 0.5}    # worst 0.312 m/s
    landing.horizontal_speed_mps: {max: 0.3}    # worst 0.056 m/s
    landing.stayed_s: {min: 2}    # least 6.020 s
  grasp-circle-2:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0132 m
    tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.028 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    grasp.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    grasp.attempts: {max: 2}    # most 1
    grasp.lifted_m: {min: 0.5}    # least 0.598 m
    grasp.held_s: {min: 3}    # least 9.5 s
  grasp-real-straight-5:
    tracking.pos_rmse_steady_m: {max: 0.040}    # worst 0.0278 m
    tracking.pos_err_max_steady_m: {max: 0.06}    # worst 0.045 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    grasp.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    grasp.attempts: {max: 2}    # most 1
    grasp.lifted_m: {min: 0.5}    # least 0.60 m
    grasp.held_s: {min: 3}    # least 7.96 s
  grasp-straight-2:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0151 m
    tracking.pos_err_max_steady_m: {max: 0.05}    # worst 0.035 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    grasp.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    grasp.attempts: {max: 2}    # most 1
    grasp.lifted_m: {min: 0.5}    # least 0.60 m
    grasp.held_s: {min: 3}    # least 9.5 s
  grasp-straight-8:
    tracking.pos_rmse_steady_m: {max: 0.050}    # worst 0.0388 m
    tracking.pos_err_max_steady_m: {max: 0.18}    # worst 0.136 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    grasp.success: {min: 1}    # 5/5; the bounds below are the issue's targets
    grasp.attempts: {max: 2}    # most 1
    grasp.lifted_m: {min: 0.5}    # least 0.60 m
    grasp.held_s: {min: 3}    # least 9.5 s
  # scenarios/vision (camera.kind: rendered; from 5 trials; README: Keeping the car in view)
  vision-bridge:
    tracking.pos_rmse_steady_m: {max: 0.105}    # worst 0.0776 m
    tracking.pos_err_max_steady_m: {max: 0.40}    # worst 0.302 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    camera.in_view_fraction: {min: 0.99}    # issue 24's target; worst 1.000
    tracking.losses: {max: 1}    # the bridge: worst 1
    tracking.reacquire_s: {max: 2.2}    # worst 1.7 s (hidden for about 1.5 s)
  vision-circle-2:
    tracking.pos_rmse_steady_m: {max: 0.015}    # worst 0.0094 m
    tracking.pos_err_max_steady_m: {max: 0.03}    # worst 0.018 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    camera.in_view_fraction: {min: 0.99}    # issue 24's target; worst 0.995
    tracking.losses: {max: 0}    # worst 0
  vision-hidden-circle:    # written by hand from 5 trials; acquire_s and the RMSE: issue 33's targets
    tracking.acquire_s: {max: 5.0}    # worst 3.5 s (the search begins 1 s in)
    tracking.pos_rmse_steady_m: {max: 0.06}    # worst 0.0107 m
    tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.027 m
    camera.rejected: {max: 3}    # worst 2
    solver.not_solved: {max: 0}
    tracking.losses: {max: 0}    # worst 0
  vision-low-turn:
    tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0476 m
    tracking.pos_err_max_steady_m: {max: 0.22}    # worst 0.168 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    camera.in_view_fraction: {min: 0.99}    # issue 24's target; worst 0.993
    tracking.losses: {max: 0}    # worst 0
  vision-stop-and-go:
    tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0483 m
    tracking.pos_err_max_steady_m: {max: 0.21}    # worst 0.160 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    camera.in_view_fraction: {min: 0.99}    # issue 24's target; worst 1.000
    tracking.losses: {max: 0}    # worst 0
  vision-straight-0.25:
    tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0120 m
    tracking.pos_err_max_steady_m: {max: 0.03}    # worst 0.020 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    camera.in_view_fraction: {min: 0.99}    # issue 24's target; worst 1.000
    tracking.losses: {max: 0}    # worst 0
  vision-straight-0.75:
    tracking.pos_rmse_steady_m: {max: 0.015}    # worst 0.0106 m
    tracking.pos_err_max_steady_m: {max: 0.03}    # worst 0.021 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    camera.in_view_fraction: {min: 0.99}    # issue 24's target; worst 1.000
    tracking.losses: {max: 0}    # worst 0
  vision-straight-1.25:
    tracking.pos_rmse_steady_m: {max: 0.015}    # worst 0.0112 m
    tracking.pos_err_max_steady_m: {max: 0.03}    # worst 0.021 m
    camera.rejected: {max: 2}    # worst 0
    solver.not_solved: {max: 0}
    camera.in_view_fraction: {min: 0.99}    # issue 24's target; worst 1.000
    tracking.losses: {max: 0}    # worst 0

# Each combination of a leaderboard by its own thresholds (`.ci/run`: `quadtrack bench scenarios/paper scenarios/hard
# scenarios/traffic scenarios/real --compare benchmarks/gate.yaml --trials 2 --check benchmarks/baseline.yaml
# --require-all`), made as above from the leaderboard's five trials (`python benchmarks/make_baseline.py
# bench/leaderboard --combinations-only`, its aggressive runs left out). pid (PX4's default gains) lists no
# hard-latency-fov and no real-circle-2: it does not track them on every seed (hard-latency-fov seed 1: 28 m
# steady RMSE; real-circle-2 seeds 1 and 4: never within 10 cm), so they are not held, nor is its settle time
# held to the paper's 4 s; the leaderboard reports them.
combinations:
  paper:
    hard-accel-14:
      tracking.pos_rmse_steady_m: {max: 0.055}    # worst 0.0409 m
      tracking.pos_err_max_steady_m: {max: 0.13}    # worst 0.094 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-circle-2.5:
      tracking.pos_rmse_steady_m: {max: 0.090}    # worst 0.0688 m
      tracking.pos_err_max_steady_m: {max: 0.15}    # worst 0.113 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-dropouts-30:
      tracking.pos_rmse_steady_m: {max: 0.070}    # worst 0.0501 m
      tracking.pos_err_max_steady_m: {max: 0.21}    # worst 0.156 m
      camera.rejected: {max: 2}    # worst 1
      solver.not_solved: {max: 0}
    hard-heading-cross-180:
      tracking.pos_rmse_steady_m: {max: 0.035}    # worst 0.0256 m
      tracking.pos_err_max_steady_m: {max: 0.08}    # worst 0.060 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-latency-fov:
      tracking.pos_rmse_steady_m: {max: 0.050}    # worst 0.0356 m
      tracking.pos_err_max_steady_m: {max: 0.12}    # worst 0.087 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-outliers:
      tracking.pos_rmse_steady_m: {max: 0.040}    # worst 0.0291 m
      tracking.pos_err_max_steady_m: {max: 0.10}    # worst 0.076 m
      camera.rejected: {max: 25}    # worst 19
      solver.not_solved: {max: 0}
    hard-poor-camera:
      tracking.pos_rmse_steady_m: {max: 0.310}    # worst 0.2374 m
      tracking.pos_err_max_steady_m: {max: 0.88}    # worst 0.672 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 3}    # worst 2
    hard-s-curve-2.5:
      tracking.pos_rmse_steady_m: {max: 0.105}    # worst 0.0792 m
      tracking.pos_err_max_steady_m: {max: 0.24}    # worst 0.180 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.075}    # worst 0.0555 m
      tracking.pos_err_max_steady_m: {max: 0.24}    # worst 0.181 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-0.25:
      tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0224 m
      tracking.pos_err_max_steady_m: {max: 0.08}    # worst 0.055 m
      tracking.settle_time_s: {max: 4.0}    # worst 1.06 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.020}    # worst 0.0140 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-0.75:
      tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0229 m
      tracking.pos_err_max_steady_m: {max: 0.08}    # worst 0.054 m
      tracking.settle_time_s: {max: 4.0}    # worst 1.22 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.020}    # worst 0.0142 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-1.25:
      tracking.pos_rmse_steady_m: {max: 0.035}    # worst 0.0232 m
      tracking.pos_err_max_steady_m: {max: 0.07}    # worst 0.053 m
      tracking.settle_time_s: {max: 4.0}    # worst 1.32 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.020}    # worst 0.0147 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-circle-2:
      tracking.pos_rmse_steady_m: {max: 0.090}    # worst 0.0684 m
      tracking.pos_err_max_steady_m: {max: 0.23}    # worst 0.177 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.315}    # worst 0.2408 m
      tracking.pos_err_max_steady_m: {max: 0.60}    # worst 0.456 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 2}    # worst 1
    real-straight-0.25:
      tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0498 m
      tracking.pos_err_max_steady_m: {max: 0.20}    # worst 0.150 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-0.75:
      tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0487 m
      tracking.pos_err_max_steady_m: {max: 0.19}    # worst 0.144 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-1.25:
      tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0486 m
      tracking.pos_err_max_steady_m: {max: 0.19}    # worst 0.142 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-figure-eight-2:
      tracking.pos_rmse_steady_m: {max: 0.140}    # worst 0.1059 m
      tracking.pos_err_max_steady_m: {max: 0.42}    # worst 0.317 m
      camera.rejected: {max: 3}    # worst 2
      solver.not_solved: {max: 0}
    traffic-highway-lane-change-14:
      tracking.pos_rmse_steady_m: {max: 0.100}    # worst 0.0753 m
      tracking.pos_err_max_steady_m: {max: 0.38}    # worst 0.289 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-random-brisk:
      tracking.pos_rmse_steady_m: {max: 0.230}    # worst 0.1731 m
      tracking.pos_err_max_steady_m: {max: 0.67}    # worst 0.508 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-random-city:
      tracking.pos_rmse_steady_m: {max: 0.200}    # worst 0.1538 m
      tracking.pos_err_max_steady_m: {max: 0.55}    # worst 0.417 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.070}    # worst 0.0534 m
      tracking.pos_err_max_steady_m: {max: 0.21}    # worst 0.157 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-urban-10:
      tracking.pos_rmse_steady_m: {max: 0.135}    # worst 0.1034 m
      tracking.pos_err_max_steady_m: {max: 0.48}    # worst 0.362 m
      camera.rejected: {max: 2}    # worst 1
      solver.not_solved: {max: 0}
    traffic-weaving-3:
      tracking.pos_rmse_steady_m: {max: 0.230}    # worst 0.1749 m
      tracking.pos_err_max_steady_m: {max: 0.47}    # worst 0.358 m
      camera.rejected: {max: 2}    # worst 1
      solver.not_solved: {max: 0}
  se3:
    hard-accel-14:
      tracking.pos_rmse_steady_m: {max: 0.055}    # worst 0.0389 m
      tracking.pos_err_max_steady_m: {max: 0.14}    # worst 0.101 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-circle-2.5:
      tracking.pos_rmse_steady_m: {max: 0.035}    # worst 0.0258 m
      tracking.pos_err_max_steady_m: {max: 0.07}    # worst 0.047 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-dropouts-30:
      tracking.pos_rmse_steady_m: {max: 0.040}    # worst 0.0302 m
      tracking.pos_err_max_steady_m: {max: 0.16}    # worst 0.116 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-heading-cross-180:
      tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0173 m
      tracking.pos_err_max_steady_m: {max: 0.06}    # worst 0.040 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-latency-fov:
      tracking.pos_rmse_steady_m: {max: 0.035}    # worst 0.0261 m
      tracking.pos_err_max_steady_m: {max: 0.13}    # worst 0.093 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-outliers:
      tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0207 m
      tracking.pos_err_max_steady_m: {max: 0.09}    # worst 0.065 m
      camera.rejected: {max: 25}    # worst 19
      solver.not_solved: {max: 0}
    hard-poor-camera:
      tracking.pos_rmse_steady_m: {max: 0.140}    # worst 0.1073 m
      tracking.pos_err_max_steady_m: {max: 0.35}    # worst 0.263 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-s-curve-2.5:
      tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0478 m
      tracking.pos_err_max_steady_m: {max: 0.20}    # worst 0.149 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.070}    # worst 0.0527 m
      tracking.pos_err_max_steady_m: {max: 0.23}    # worst 0.177 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-0.25:
      tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0138 m
      tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.029 m
      tracking.settle_time_s: {max: 4.0}    # worst 1.12 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.012}    # worst 0.0090 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-0.75:
      tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0145 m
      tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.029 m
      tracking.settle_time_s: {max: 4.0}    # worst 1.22 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.014}    # worst 0.0093 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-1.25:
      tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0152 m
      tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.030 m
      tracking.settle_time_s: {max: 4.0}    # worst 1.42 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.014}    # worst 0.0100 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-circle-2:
      tracking.pos_rmse_steady_m: {max: 0.085}    # worst 0.0628 m
      tracking.pos_err_max_steady_m: {max: 0.14}    # worst 0.102 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.105}    # worst 0.0777 m
      tracking.pos_err_max_steady_m: {max: 0.29}    # worst 0.223 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-0.25:
      tracking.pos_rmse_steady_m: {max: 0.045}    # worst 0.0313 m
      tracking.pos_err_max_steady_m: {max: 0.08}    # worst 0.056 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-0.75:
      tracking.pos_rmse_steady_m: {max: 0.040}    # worst 0.0291 m
      tracking.pos_err_max_steady_m: {max: 0.07}    # worst 0.053 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-1.25:
      tracking.pos_rmse_steady_m: {max: 0.040}    # worst 0.0269 m
      tracking.pos_err_max_steady_m: {max: 0.07}    # worst 0.050 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-figure-eight-2:
      tracking.pos_rmse_steady_m: {max: 0.075}    # worst 0.0559 m
      tracking.pos_err_max_steady_m: {max: 0.34}    # worst 0.258 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-highway-lane-change-14:
      tracking.pos_rmse_steady_m: {max: 0.140}    # worst 0.1065 m
      tracking.pos_err_max_steady_m: {max: 0.37}    # worst 0.284 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-random-brisk:
      tracking.pos_rmse_steady_m: {max: 0.240}    # worst 0.1841 m
      tracking.pos_err_max_steady_m: {max: 0.68}    # worst 0.522 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-random-city:
      tracking.pos_rmse_steady_m: {max: 0.185}    # worst 0.1408 m
      tracking.pos_err_max_steady_m: {max: 0.50}    # worst 0.379 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0499 m
      tracking.pos_err_max_steady_m: {max: 0.24}    # worst 0.182 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-urban-10:
      tracking.pos_rmse_steady_m: {max: 0.135}    # worst 0.1024 m
      tracking.pos_err_max_steady_m: {max: 0.60}    # worst 0.461 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-weaving-3:
      tracking.pos_rmse_steady_m: {max: 0.160}    # worst 0.1202 m
      tracking.pos_err_max_steady_m: {max: 0.35}    # worst 0.265 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
  pid:
    hard-accel-14:
      tracking.pos_rmse_steady_m: {max: 0.115}    # worst 0.0863 m
      tracking.pos_err_max_steady_m: {max: 0.24}    # worst 0.178 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-circle-2.5:
      tracking.pos_rmse_steady_m: {max: 0.195}    # worst 0.1496 m
      tracking.pos_err_max_steady_m: {max: 0.25}    # worst 0.192 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-dropouts-30:
      tracking.pos_rmse_steady_m: {max: 0.085}    # worst 0.0627 m
      tracking.pos_err_max_steady_m: {max: 0.22}    # worst 0.162 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-heading-cross-180:
      tracking.pos_rmse_steady_m: {max: 0.055}    # worst 0.0399 m
      tracking.pos_err_max_steady_m: {max: 0.10}    # worst 0.076 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-outliers:
      tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0472 m
      tracking.pos_err_max_steady_m: {max: 0.15}    # worst 0.108 m
      camera.rejected: {max: 25}    # worst 19
      solver.not_solved: {max: 0}
    hard-poor-camera:
      tracking.pos_rmse_steady_m: {max: 0.145}    # worst 0.1102 m
      tracking.pos_err_max_steady_m: {max: 0.26}    # worst 0.195 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-s-curve-2.5:
      tracking.pos_rmse_steady_m: {max: 0.195}    # worst 0.1491 m
      tracking.pos_err_max_steady_m: {max: 0.32}    # worst 0.243 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.215}    # worst 0.1650 m
      tracking.pos_err_max_steady_m: {max: 0.45}    # worst 0.343 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-0.25:
      tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0172 m
      tracking.pos_err_max_steady_m: {max: 0.05}    # worst 0.036 m
      tracking.settle_time_s: {max: 5.3}    # worst 4.08 s: PX4's default gains miss the paper's 4 s target
      estimation.pos_rmse_m: {max: 0.012}    # worst 0.0090 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-0.75:
      tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0188 m
      tracking.pos_err_max_steady_m: {max: 0.05}    # worst 0.037 m
      tracking.settle_time_s: {max: 5.9}    # worst 4.50 s: PX4's default gains miss the paper's 4 s target
      estimation.pos_rmse_m: {max: 0.014}    # worst 0.0093 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-1.25:
      tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0215 m
      tracking.pos_err_max_steady_m: {max: 0.05}    # worst 0.038 m
      tracking.settle_time_s: {max: 6.3}    # worst 4.84 s: PX4's default gains miss the paper's 4 s target
      estimation.pos_rmse_m: {max: 0.014}    # worst 0.0100 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.245}    # worst 0.1878 m
      tracking.pos_err_max_steady_m: {max: 0.53}    # worst 0.402 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-0.25:
      tracking.pos_rmse_steady_m: {max: 0.110}    # worst 0.0846 m
      tracking.pos_err_max_steady_m: {max: 0.18}    # worst 0.137 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-0.75:
      tracking.pos_rmse_steady_m: {max: 0.110}    # worst 0.0810 m
      tracking.pos_err_max_steady_m: {max: 0.17}    # worst 0.131 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-1.25:
      tracking.pos_rmse_steady_m: {max: 0.110}    # worst 0.0830 m
      tracking.pos_err_max_steady_m: {max: 0.17}    # worst 0.123 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-figure-eight-2:
      tracking.pos_rmse_steady_m: {max: 0.240}    # worst 0.1841 m
      tracking.pos_err_max_steady_m: {max: 0.46}    # worst 0.353 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-highway-lane-change-14:
      tracking.pos_rmse_steady_m: {max: 0.320}    # worst 0.2450 m
      tracking.pos_err_max_steady_m: {max: 0.79}    # worst 0.600 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-random-brisk:
      tracking.pos_rmse_steady_m: {max: 0.455}    # worst 0.3470 m
      tracking.pos_err_max_steady_m: {max: 0.91}    # worst 0.698 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-random-city:
      tracking.pos_rmse_steady_m: {max: 0.420}    # worst 0.3193 m
      tracking.pos_err_max_steady_m: {max: 0.91}    # worst 0.697 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.220}    # worst 0.1676 m
      tracking.pos_err_max_steady_m: {max: 0.45}    # worst 0.342 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-urban-10:
      tracking.pos_rmse_steady_m: {max: 0.350}    # worst 0.2666 m
      tracking.pos_err_max_steady_m: {max: 0.96}    # worst 0.732 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-weaving-3:
      tracking.pos_rmse_steady_m: {max: 0.335}    # worst 0.2563 m
      tracking.pos_err_max_steady_m: {max: 0.53}    # worst 0.404 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
  ukf:
    hard-accel-14:
      tracking.pos_rmse_steady_m: {max: 0.075}    # worst 0.0546 m
      tracking.pos_err_max_steady_m: {max: 0.25}    # worst 0.185 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-circle-2.5:
      tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0224 m
      tracking.pos_err_max_steady_m: {max: 0.09}    # worst 0.065 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-dropouts-30:
      tracking.pos_rmse_steady_m: {max: 0.055}    # worst 0.0389 m
      tracking.pos_err_max_steady_m: {max: 0.22}    # worst 0.166 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-heading-cross-180:
      tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0227 m
      tracking.pos_err_max_steady_m: {max: 0.07}    # worst 0.053 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-latency-fov:
      tracking.pos_rmse_steady_m: {max: 0.055}    # worst 0.0394 m
      tracking.pos_err_max_steady_m: {max: 0.21}    # worst 0.158 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-outliers:
      tracking.pos_rmse_steady_m: {max: 0.095}    # worst 0.0707 m
      tracking.pos_err_max_steady_m: {max: 0.51}    # worst 0.390 m
      camera.rejected: {max: 25}    # worst 19
      solver.not_solved: {max: 0}
    hard-poor-camera:
      tracking.pos_rmse_steady_m: {max: 0.210}    # worst 0.1587 m
      tracking.pos_err_max_steady_m: {max: 0.54}    # worst 0.413 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-s-curve-2.5:
      tracking.pos_rmse_steady_m: {max: 0.035}    # worst 0.0255 m
      tracking.pos_err_max_steady_m: {max: 0.09}    # worst 0.067 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.040}    # worst 0.0294 m
      tracking.pos_err_max_steady_m: {max: 0.13}    # worst 0.100 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-0.25:
      tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0214 m
      tracking.pos_err_max_steady_m: {max: 0.08}    # worst 0.058 m
      tracking.settle_time_s: {max: 4.0}    # worst 1.04 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.018}    # worst 0.0131 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-0.75:
      tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0214 m
      tracking.pos_err_max_steady_m: {max: 0.08}    # worst 0.057 m
      tracking.settle_time_s: {max: 4.0}    # worst 1.06 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.018}    # worst 0.0134 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-1.25:
      tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0214 m
      tracking.pos_err_max_steady_m: {max: 0.08}    # worst 0.057 m
      tracking.settle_time_s: {max: 4.0}    # worst 1.16 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.020}    # worst 0.0139 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-circle-2:
      tracking.pos_rmse_steady_m: {max: 0.055}    # worst 0.0416 m
      tracking.pos_err_max_steady_m: {max: 0.16}    # worst 0.116 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0493 m
      tracking.pos_err_max_steady_m: {max: 0.22}    # worst 0.165 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-0.25:
      tracking.pos_rmse_steady_m: {max: 0.050}    # worst 0.0383 m
      tracking.pos_err_max_steady_m: {max: 0.16}    # worst 0.117 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-0.75:
      tracking.pos_rmse_steady_m: {max: 0.055}    # worst 0.0385 m
      tracking.pos_err_max_steady_m: {max: 0.17}    # worst 0.131 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-1.25:
      tracking.pos_rmse_steady_m: {max: 0.055}    # worst 0.0393 m
      tracking.pos_err_max_steady_m: {max: 0.17}    # worst 0.128 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-figure-eight-2:
      tracking.pos_rmse_steady_m: {max: 0.055}    # worst 0.0407 m
      tracking.pos_err_max_steady_m: {max: 0.30}    # worst 0.226 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-highway-lane-change-14:
      tracking.pos_rmse_steady_m: {max: 0.080}    # worst 0.0591 m
      tracking.pos_err_max_steady_m: {max: 0.25}    # worst 0.187 m
      camera.rejected: {max: 5}    # worst 0; 3 with the shim's calibrated range noise (camera.range_noise): this example keeps a fixed R
      solver.not_solved: {max: 0}
    traffic-random-brisk:
      tracking.pos_rmse_steady_m: {max: 0.080}    # worst 0.0595 m
      tracking.pos_err_max_steady_m: {max: 0.22}    # worst 0.167 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-random-city:
      tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0486 m
      tracking.pos_err_max_steady_m: {max: 0.21}    # worst 0.158 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.040}    # worst 0.0276 m
      tracking.pos_err_max_steady_m: {max: 0.14}    # worst 0.101 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-urban-10:
      tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0468 m
      tracking.pos_err_max_steady_m: {max: 0.31}    # worst 0.233 m
      camera.rejected: {max: 2}    # worst 1
      solver.not_solved: {max: 0}
    traffic-weaving-3:
      tracking.pos_rmse_steady_m: {max: 0.095}    # worst 0.0699 m
      tracking.pos_err_max_steady_m: {max: 0.35}    # worst 0.264 m
      camera.rejected: {max: 2}    # worst 1
      solver.not_solved: {max: 0}
  nmpc:
    hard-accel-14:
      tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0225 m
      tracking.pos_err_max_steady_m: {max: 0.08}    # worst 0.055 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-circle-2.5:
      tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0132 m
      tracking.pos_err_max_steady_m: {max: 0.06}    # worst 0.039 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-dropouts-30:
      tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0191 m
      tracking.pos_err_max_steady_m: {max: 0.12}    # worst 0.089 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-heading-cross-180:
      tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0126 m
      tracking.pos_err_max_steady_m: {max: 0.05}    # worst 0.031 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-latency-fov:
      tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0187 m
      tracking.pos_err_max_steady_m: {max: 0.10}    # worst 0.070 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-outliers:
      tracking.pos_rmse_steady_m: {max: 0.020}    # worst 0.0146 m
      tracking.pos_err_max_steady_m: {max: 0.07}    # worst 0.047 m
      camera.rejected: {max: 25}    # worst 19
      solver.not_solved: {max: 0}
    hard-poor-camera:
      tracking.pos_rmse_steady_m: {max: 0.140}    # worst 0.1064 m
      tracking.pos_err_max_steady_m: {max: 0.34}    # worst 0.260 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-s-curve-2.5:
      tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0187 m
      tracking.pos_err_max_steady_m: {max: 0.10}    # worst 0.073 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.035}    # worst 0.0244 m
      tracking.pos_err_max_steady_m: {max: 0.13}    # worst 0.093 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-0.25:
      tracking.pos_rmse_steady_m: {max: 0.015}    # worst 0.0104 m
      tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.024 m
      tracking.settle_time_s: {max: 4.0}    # worst 0.80 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.012}    # worst 0.0090 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-0.75:
      tracking.pos_rmse_steady_m: {max: 0.015}    # worst 0.0108 m
      tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.024 m
      tracking.settle_time_s: {max: 4.0}    # worst 0.86 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.014}    # worst 0.0093 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-1.25:
      tracking.pos_rmse_steady_m: {max: 0.015}    # worst 0.0111 m
      tracking.pos_err_max_steady_m: {max: 0.04}    # worst 0.024 m
      tracking.settle_time_s: {max: 4.0}    # worst 0.96 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.014}    # worst 0.0100 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-circle-2:
      tracking.pos_rmse_steady_m: {max: 0.035}    # worst 0.0232 m
      tracking.pos_err_max_steady_m: {max: 0.09}    # worst 0.064 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.060}    # worst 0.0451 m
      tracking.pos_err_max_steady_m: {max: 0.24}    # worst 0.179 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-0.25:
      tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0197 m
      tracking.pos_err_max_steady_m: {max: 0.07}    # worst 0.050 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-0.75:
      tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0194 m
      tracking.pos_err_max_steady_m: {max: 0.07}    # worst 0.048 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-1.25:
      tracking.pos_rmse_steady_m: {max: 0.025}    # worst 0.0191 m
      tracking.pos_err_max_steady_m: {max: 0.07}    # worst 0.048 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-figure-eight-2:
      tracking.pos_rmse_steady_m: {max: 0.030}    # worst 0.0200 m
      tracking.pos_err_max_steady_m: {max: 0.17}    # worst 0.123 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-highway-lane-change-14:
      tracking.pos_rmse_steady_m: {max: 0.060}    # worst 0.0435 m
      tracking.pos_err_max_steady_m: {max: 0.17}    # worst 0.131 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-random-brisk:
      tracking.pos_rmse_steady_m: {max: 0.075}    # worst 0.0574 m
      tracking.pos_err_max_steady_m: {max: 0.22}    # worst 0.169 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-random-city:
      tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0468 m
      tracking.pos_err_max_steady_m: {max: 0.19}    # worst 0.139 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.035}    # worst 0.0249 m
      tracking.pos_err_max_steady_m: {max: 0.13}    # worst 0.100 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-urban-10:
      tracking.pos_rmse_steady_m: {max: 0.050}    # worst 0.0365 m
      tracking.pos_err_max_steady_m: {max: 0.28}    # worst 0.210 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-weaving-3:
      tracking.pos_rmse_steady_m: {max: 0.045}    # worst 0.0313 m
      tracking.pos_err_max_steady_m: {max: 0.14}    # worst 0.102 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
# ppo (the learned policy, examples/ppo) lists neither hard-circle-2.5 nor traffic-figure-eight-2, which it follows
# 17 and 24 cm off but never within 10 cm, nor the traffic suite's fast drives (highway-lane-change-14,
# random-brisk, random-city, weaving-3), where it flips: it was trained on cars of at most 1.6 m/s. The leaderboard
# reports them. Its paper scenarios are held to issue 31's target of 5 cm.
  ppo:
    hard-accel-14:
      tracking.pos_rmse_steady_m: {max: 0.090}    # worst 0.0688 m
      tracking.pos_err_max_steady_m: {max: 0.17}    # worst 0.128 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-dropouts-30:
      tracking.pos_rmse_steady_m: {max: 0.075}    # worst 0.0551 m
      tracking.pos_err_max_steady_m: {max: 0.17}    # worst 0.130 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-heading-cross-180:
      tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0499 m
      tracking.pos_err_max_steady_m: {max: 0.11}    # worst 0.084 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-latency-fov:
      tracking.pos_rmse_steady_m: {max: 0.070}    # worst 0.0513 m
      tracking.pos_err_max_steady_m: {max: 0.16}    # worst 0.122 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-outliers:
      tracking.pos_rmse_steady_m: {max: 0.065}    # worst 0.0490 m
      tracking.pos_err_max_steady_m: {max: 0.15}    # worst 0.108 m
      camera.rejected: {max: 25}    # worst 19
      solver.not_solved: {max: 0}
    hard-poor-camera:
      tracking.pos_rmse_steady_m: {max: 0.135}    # worst 0.1004 m
      tracking.pos_err_max_steady_m: {max: 0.34}    # worst 0.257 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-s-curve-2.5:
      tracking.pos_rmse_steady_m: {max: 0.235}    # worst 0.1784 m
      tracking.pos_err_max_steady_m: {max: 0.37}    # worst 0.282 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    hard-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.260}    # worst 0.1999 m
      tracking.pos_err_max_steady_m: {max: 0.57}    # worst 0.436 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-0.25:
      tracking.pos_rmse_steady_m: {max: 0.050}    # worst 0.0400 m; issue 31's target is 5 cm
      tracking.pos_err_max_steady_m: {max: 0.08}    # worst 0.061 m
      tracking.settle_time_s: {max: 4.0}    # worst 2.34 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.012}    # worst 0.0091 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-0.75:
      tracking.pos_rmse_steady_m: {max: 0.050}    # worst 0.0414 m; issue 31's target is 5 cm
      tracking.pos_err_max_steady_m: {max: 0.09}    # worst 0.062 m
      tracking.settle_time_s: {max: 4.0}    # worst 2.38 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.014}    # worst 0.0094 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    paper-straight-1.25:
      tracking.pos_rmse_steady_m: {max: 0.050}    # worst 0.0426 m; issue 31's target is 5 cm
      tracking.pos_err_max_steady_m: {max: 0.09}    # worst 0.063 m
      tracking.settle_time_s: {max: 4.0}    # worst 2.78 s; the paper's target is 4 s
      estimation.pos_rmse_m: {max: 0.014}    # worst 0.0101 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-circle-2:
      tracking.pos_rmse_steady_m: {max: 0.230}    # worst 0.1762 m
      tracking.pos_err_max_steady_m: {max: 0.35}    # worst 0.268 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.265}    # worst 0.2036 m
      tracking.pos_err_max_steady_m: {max: 0.56}    # worst 0.428 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-0.25:
      tracking.pos_rmse_steady_m: {max: 0.205}    # worst 0.1551 m
      tracking.pos_err_max_steady_m: {max: 0.25}    # worst 0.187 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-0.75:
      tracking.pos_rmse_steady_m: {max: 0.175}    # worst 0.1319 m
      tracking.pos_err_max_steady_m: {max: 0.21}    # worst 0.160 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    real-straight-1.25:
      tracking.pos_rmse_steady_m: {max: 0.145}    # worst 0.1088 m
      tracking.pos_err_max_steady_m: {max: 0.18}    # worst 0.134 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-stop-and-go:
      tracking.pos_rmse_steady_m: {max: 0.330}    # worst 0.2501 m
      tracking.pos_err_max_steady_m: {max: 0.60}    # worst 0.458 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
    traffic-urban-10:
      tracking.pos_rmse_steady_m: {max: 0.485}    # worst 0.3727 m
      tracking.pos_err_max_steady_m: {max: 1.38}    # worst 1.058 m
      camera.rejected: {max: 2}    # worst 0
      solver.not_solved: {max: 0}
