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

import gymnasium

from compush._core import ConfigError, SimulationError
from compush.env import ComPushEnv, ResetNeeded
from compush.limit_surface import LimitSurface, PointPusher
from compush.scenario import PRESETS, load_scenario
from compush.simulator import Simulator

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

#: Radius of the study's disk [m]; the registered ids draw the CoM within a third of it.
_DISK_RADIUS = 0.086
_COM_SAMPLING = {"com_sampling": {"radius": _DISK_RADIUS / 3}}

#: The registered ids and the scenario each runs (a mapping merged over its preset).
ENV_IDS: dict[str, dict[str, object]] = {
    "ComPush-v1": {"preset": "paper-sim", "task": _COM_SAMPLING},
    "ComPushLab-v1": {"preset": "paper-lab", "task": _COM_SAMPLING},
    "ComPush-v0": {"preset": "fast-push", "task": _COM_SAMPLING},
    "ComPushLab-v0": {"preset": "fast-push-lab", "task": _COM_SAMPLING},
}

for _id, _scenario in ENV_IDS.items():
    # Guarded: re-importing (importlib.reload, a second import path) must not re-register.
    if _id not in gymnasium.registry:
        gymnasium.register(
            id=_id,
            entry_point="compush.env:ComPushEnv",
            vector_entry_point="compush.vector:ComPushVectorEnv",
            kwargs={"scenario": _scenario},
        )
