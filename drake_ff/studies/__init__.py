"""Studies of the closed loop: analysis, robustness, sweeps, benchmark, paper."""
