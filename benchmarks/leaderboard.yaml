# The leaderboard's algorithm combinations (`quadtrack bench SUITES --compare benchmarks/leaderboard.yaml`): each
# label names a combination by the dotted overrides (as --set) applied to every scenario; its runs go to OUT/LABEL/
# and carry the label in their metrics (algorithm.label). The example plugins need installing first:
# pip install -e examples/se3 -e examples/pid -e examples/ukf -e examples/ppo.
combinations:
  paper: [estimator.kind=paper, predictor.kind=polynomial]  # the paper's 5-state EKF, eq. 12's polynomial, the LMPC
  default: []                                               # quadtrack's IMM, model predictor and LMPC
  se3: [controller.kind=se3]                                # Lee et al.'s geometric SE(3) controller for the LMPC
  pid: [controller.kind=pid]                                # PX4's cascaded PID for the LMPC
  ukf: [estimator.kind=ukf]                                 # filterpy's UKF for the IMM
  nmpc: [controller.kind=nmpc]                              # the nonlinear MPC (real-time iteration) for the LMPC
  ppo: [controller.kind=ppo]                                # the policy learned with PPO (examples/ppo) for the LMPC
