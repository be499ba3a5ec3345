"""Agents: the study's scripted searchers, and loading any agent (built-in, SB3, RLlib, factory) from its spec."""
