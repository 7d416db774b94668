"""The tools around runs: the CLI, the bench and its runner, the leaderboard, sweeps, reports and figures."""
