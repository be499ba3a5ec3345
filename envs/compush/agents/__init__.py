"""Agents: the policy protocol, the study's scripted searchers and their variants, and the built-in agents by name.

- :mod:`compush.agents.base`: :class:`Agent` (SB3's ``predict``) and :class:`RowStateAgent`;
- :mod:`compush.agents.binary_search`: the study's binary search, and its resting variant;
- :mod:`compush.agents.secant`: secant steps on the measured turning rate;
- :mod:`compush.agents.random_heading`: a random heading every step (the floor);
- :mod:`compush.agents.registry`: :data:`AGENTS` by command-line name, and :func:`make_agent`.

Loading any agent from its spec (a built-in name, an SB3 ``.zip``, an RLlib checkpoint, a
factory) is the benchmark's: :mod:`compush.bench.agent_specs`.
"""

from __future__ import annotations

from compush.agents.base import Agent, RowStateAgent
from compush.agents.binary_search import BinarySearchAgent, RestingBinarySearchAgent
from compush.agents.random_heading import RandomAgent
from compush.agents.registry import AGENTS, AgentEntry, AgentFactory, AgentSettings, make_agent
from compush.agents.secant import SecantSearchAgent

__all__ = [
    "AGENTS",
    "Agent",
    "AgentEntry",
    "AgentFactory",
    "AgentSettings",
    "BinarySearchAgent",
    "RandomAgent",
    "RestingBinarySearchAgent",
    "RowStateAgent",
    "SecantSearchAgent",
    "make_agent",
]
