# Regression gate for `quadtrack bench scenarios/paper --trials 5 --check benchmarks/baseline.yaml` (run by
# .ci/run). Every trial must end ok and meet every bound; the bounds sit a margin above what main measures
# (worst trial of five, figures in the comments) so that a real regression fails and noise does not.
scenarios:
  paper-straight-0.25:
    tracking.pos_rmse_steady_m: {max: 0.030}      # worst 0.022 m; the paper's target is 0.02 m on average
    tracking.pos_err_max_steady_m: {max: 0.070}   # worst 0.051 m
    tracking.settle_time_s: {max: 4.0}            # worst 1.6 s (1.25 m/s); target 4 s
    estimation.pos_rmse_m: {max: 0.016}           # worst 0.012 m
    solver.not_solved: {max: 0}
  paper-straight-0.75:
    tracking.pos_rmse_steady_m: {max: 0.030}
    tracking.pos_err_max_steady_m: {max: 0.070}
    tracking.settle_time_s: {max: 4.0}
    estimation.pos_rmse_m: {max: 0.016}
    solver.not_solved: {max: 0}
  paper-straight-1.25:
    tracking.pos_rmse_steady_m: {max: 0.030}
    tracking.pos_err_max_steady_m: {max: 0.070}
    tracking.settle_time_s: {max: 4.0}
    estimation.pos_rmse_m: {max: 0.016}
    solver.not_solved: {max: 0}
