"""The public name of the scripted agents (``compush.baselines``); they live in :mod:`compush.agents`."""

from __future__ import annotations

from compush.agents import AGENTS, Agent, BinarySearchAgent, RandomAgent, RestingBinarySearchAgent, make_agent

__all__ = ["AGENTS", "Agent", "BinarySearchAgent", "RandomAgent", "RestingBinarySearchAgent", "make_agent"]
