"""The built-in agents by name: what each may know of its scenario, how to make it, and the preset it runs on."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from compush.agents.base import Agent
from compush.agents.binary_search import BinarySearchAgent, RestingBinarySearchAgent
from compush.agents.random_heading import RandomAgent
from compush.agents.rate_feedback import RateFeedbackAgent
from compush.agents.secant import SecantSearchAgent

__all__ = ["AGENTS", "AgentEntry", "AgentFactory", "AgentSettings", "make_agent"]


@dataclass(frozen=True)
class AgentSettings:
    """What a built-in agent may know of its scenario: the public parameters of the study's
    search and of the environment's stop rule (never the CoM, μ, the noise levels or the
    robot's gains), and its seed."""

    #: Rotation that triggers the binary search's bound update [deg] (``task.theta_max_deg``).
    theta_max_deg: float = 10.0
    #: The control period [s] (``timing.dt_control``).
    dt_control: float = 0.02
    #: The stop rule's heading tolerance [deg] (``task.heading_tol_deg``).
    heading_tol_deg: float = 0.5
    #: Seed of the agent's own randomness.
    seed: int = 0
    #: The stop rule's rotation threshold [deg] (``task.theta_min_deg``): with ``t_check`` it
    #: gives the largest mean rate the rule accepts, θ_min / t_check.
    theta_min_deg: float = 3.0
    #: The stop rule's window [s] (``task.t_check``).
    t_check: float = 3.0


#: A built-in agent's factory.
AgentFactory = Callable[[AgentSettings], Agent]


@dataclass(frozen=True)
class AgentEntry:
    """A built-in agent: what it is, how to make it, and the scenario it runs on unless told
    otherwise; ``str()`` is its description."""

    #: One line for help texts and the docs.
    description: str
    #: Makes the agent.
    factory: AgentFactory
    #: The preset it runs on when a command is given no scenario.
    preset: str = "paper-sim"

    def __str__(self) -> str:
        return self.description


def _secant(settings: AgentSettings) -> Agent:
    return SecantSearchAgent(
        dt_control=settings.dt_control,
        heading_tol_deg=settings.heading_tol_deg,
        theta_min_deg=settings.theta_min_deg,
        t_check=settings.t_check,
    )


#: The built-in agents by CLI name (:func:`make_agent` calls their factories).
AGENTS: dict[str, AgentEntry] = {
    "binary-search": AgentEntry(
        "the study's binary search (Algorithms 1 and 2)",
        lambda s: BinarySearchAgent(s.theta_max_deg),
    ),
    "rest": AgentEntry(
        "binary search that holds each new heading 1 s before measuring",
        lambda s: RestingBinarySearchAgent(s.theta_max_deg, dt_control=s.dt_control),
    ),
    "multipoint": AgentEntry(
        "binary search over three attachment points (paper-sim-3pt), least squares",
        lambda s: BinarySearchAgent(s.theta_max_deg),
        preset="paper-sim-3pt",
    ),
    "secant": AgentEntry("secant steps on the measured turning rate, held within the heading tolerance", _secant),
    "rate-feedback": AgentEntry(
        "integral feedback of the heading on the measured turning rate, no memory",
        lambda s: RateFeedbackAgent(gain=1.5, dt_control=s.dt_control),
    ),
    "random": AgentEntry("a random heading every step (the floor)", lambda s: RandomAgent(s.seed)),
}


def make_agent(
    name: str,
    *,
    theta_max_deg: float = 10.0,
    dt_control: float = 0.02,
    heading_tol_deg: float = 0.5,
    seed: int = 0,
    theta_min_deg: float = 3.0,
    t_check: float = 3.0,
) -> Agent:
    """A built-in agent by name (see :data:`AGENTS`)."""
    entry = AGENTS.get(name)
    if entry is None:
        raise ValueError(f"unknown agent {name!r}; built-in agents: {', '.join(AGENTS)}")
    return entry.factory(AgentSettings(theta_max_deg, dt_control, heading_tol_deg, seed, theta_min_deg, t_check))
