# The MPC's two horizons, the paper's design choice: prediction horizon P (mpc.horizon) against control horizon
# M (mpc.control_horizon), both in steps of the 20 ms control period; the default is P = 30, M = 10. The paper
# keeps M < P/2 (inputs after M are held at hover, so a long M adds decision variables, not foresight); the grid
# also covers M >= P/2 to test that note. M > P is refused by the scenario schema: P = 10, M = 15 is recorded as
# skipped. Scenarios: the paper's three straight runs and the two curves, 3 trials each (seeds 0..2).
#   quadtrack sweep benchmarks/sweeps/horizons.yaml --out bench/horizons
name: horizons
scenarios: [scenarios/paper, scenarios/hard/circle_2.5.yaml, scenarios/hard/s_curve_2.5.yaml]
trials: 3
grid:
  mpc.horizon: [10, 20, 30, 45, 60]
  mpc.control_horizon: [2, 5, 10, 15]
