# The CI gate's algorithm combinations besides quadtrack's default (`.ci/run`: `quadtrack bench scenarios/paper
# scenarios/hard scenarios/traffic scenarios/real --compare benchmarks/gate.yaml --trials 2 --check
# benchmarks/baseline.yaml --require-all`): the leaderboard's rows (benchmarks/leaderboard.yaml) but the default,
# which the gate's first bench holds on every suite with five trials. Each is judged by its section of the
# baseline's `combinations`.
combinations:
  paper: [estimator.kind=paper, predictor.kind=polynomial]  # the paper's 5-state EKF, eq. 12's polynomial, the LMPC
  se3: [controller.kind=se3]                                # Lee et al.'s geometric SE(3) controller for the LMPC
  pid: [controller.kind=pid]                                # PX4's cascaded PID for the LMPC
  ukf: [estimator.kind=ukf]                                 # filterpy's UKF for the IMM
  nmpc: [controller.kind=nmpc]                              # the nonlinear MPC (real-time iteration) for the LMPC
  ppo: [controller.kind=ppo]                                # the policy learned with PPO (examples/ppo) for the LMPC
