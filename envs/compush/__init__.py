"""ComPush: find a payload's centre of mass by pushing it, as Gymnasium environments.

``import compush`` registers the environments (Gymnasium 1.x loads no plugins, so import the
package first, or name the module in the id: ``gymnasium.make("compush:ComPush-v1")``, the
form to use wherever a fresh process makes the environment):

- ``ComPush-v1``: the benchmark. The study's simulation (``paper-sim``: the regime identified
  from the study's reported averages, docs/fidelity.md) with the CoM drawn per episode
  uniformly from the disk of radius R/3 around the centroid, ideal sensing.
- ``ComPushLab-v1``: the study's experiment (``paper-lab``: motion-capture noise, latency and
  occlusion, wheel slip, attitude correction, a 100 g weight on the disk); the disk's own CoM
  is drawn from the same R/3 disk and the true CoM is the composite's.
- ``ComPushUnseen-v1``, ``ComPushUnseenTest-v1``: the unseen-payloads track, the study's
  simulation on a payload and floor drawn per episode from the ``unseen-v1`` family (disks,
  rectangles, polygons; mass, μ, μ field, support, CoM): the train split's 256 scenarios, and
  the 64 held-out test scenarios an agent is scored on (:mod:`compush.sim.family`).
- ``ComPush-v0``, ``ComPushLab-v0``: the v0 environments as published (presets
  ``fast-push`` and ``fast-push-lab``: guessed push speed, the ellipsoid friction tier, a
  proportional regulator, the rotation observation clipped at ±2π), kept so that published v0
  numbers stay reproducible. They are far easier than the study.

Each has a native vector env (``gymnasium.make_vec(id, num_envs=N)``). The low-level physics
is :class:`Simulator`; the payload's limit surface (friction wrench for a twist, twist for a
wrench) is :class:`LimitSurface`, and a pin that may slide along the edge is
:class:`PointPusher`; scenarios are loaded by :func:`load_scenario`.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from compush._core import ConfigError, SimulationError
from compush.env.registry import register_envs
from compush.env.single import ComPushEnv, ResetNeeded
from compush.sim.limit_surface import LimitSurface, PointPusher
from compush.sim.scenario import ENV_IDS, PRESETS, load_scenario
from compush.sim.simulator import Simulator

try:
    __version__ = version("compush")
except PackageNotFoundError:  # pragma: no cover - running from an unpacked source tree
    __version__ = "0+unknown"

__all__ = [
    "ENV_IDS",
    "PRESETS",
    "ComPushEnv",
    "ConfigError",
    "LimitSurface",
    "PointPusher",
    "ResetNeeded",
    "SimulationError",
    "Simulator",
    "__version__",
    "load_scenario",
]

register_envs()
