"""Adapters for RL libraries: SB3's VecEnv, RLlib's env runners and agents (each imports its library)."""
