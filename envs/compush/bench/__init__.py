"""The benchmark: the suite runner and its records, tables and leaderboard, and sweeps on a process pool or Ray."""
