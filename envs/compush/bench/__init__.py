"""The benchmark: the suite runner and its records, tables, the statistics and boards, and sweeps (local or Ray)."""
