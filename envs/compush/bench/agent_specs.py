"""Agents from their specs: a built-in name, an SB3 ``.zip``, ``rllib:CHECKPOINT_DIR`` or ``module:factory``.

One spec names an agent everywhere: ``compush eval --agent``, ``compush sweep --agents`` and the
benchmark tools take the same strings. :func:`agent_payload` checks a spec before any work and
returns what must travel with it to another process (an SB3 model's bytes, the only agent that
is a file there); :func:`load_agent` makes the agent where it runs.
"""

from __future__ import annotations

import importlib
import importlib.util
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from compush.agents import AGENTS, Agent, make_agent
from compush.bench.run_files import MODELS
from compush.integrations.rllib import RLlibAgent
from compush.sim.args import UsageError

__all__ = ["RLLIB_PREFIX", "agent_payload", "is_factory", "load_agent"]

#: Prefix of an RLlib checkpoint directory spec.
RLLIB_PREFIX = "rllib:"

#: What each spec form is, for error messages.
_FORMS = f"a built-in agent ({', '.join(AGENTS)}), an SB3 .zip, {RLLIB_PREFIX}CHECKPOINT_DIR or module:factory"


def is_factory(spec: str) -> bool:
    """Whether ``spec`` reads as ``module.path:callable`` (called as ``factory(scenario=, seed=)``)."""
    module, sep, attr = spec.partition(":")
    return bool(sep) and all(part.isidentifier() for part in module.split(".")) and attr.isidentifier()


def agent_payload(spec: str) -> bytes | None:
    """Checks ``spec`` and returns the bytes of the SB3 ``.zip`` it names (``None`` for the other
    forms, which every process can resolve on its own); a :class:`UsageError` when it names
    nothing loadable."""
    if spec.startswith(RLLIB_PREFIX):
        _require_ray(spec)
        return None
    if spec in AGENTS:
        return None
    path = Path(spec)
    if path.is_file():
        try:
            return path.read_bytes()
        except OSError as e:
            raise UsageError(f"agent {spec!r} cannot be read: {e.strerror or e}") from e
    if is_factory(spec):
        return None
    raise UsageError(f"agent {spec!r} is neither {_FORMS}")


def load_agent(spec: str, scenario: Mapping[str, Any], seed: int = 0, *, payload: bytes | None = None) -> Agent:
    """The agent ``spec`` names, made for ``scenario`` (the built-in agents read its public
    values: ``attachments_deg`` (``multipoint`` needs three or more), ``timing.dt_control`` and
    the stop rule's ``task.theta_max_deg``,
    ``task.heading_tol_deg``, ``task.theta_min_deg`` and ``task.t_check``) with ``seed``. ``payload``: the SB3 model's
    bytes from :func:`agent_payload`, when the spec's path may not exist here."""
    if spec == "multipoint" and len(scenario["attachments_deg"]) < 3:
        # Without a third point it is the binary search under another name.
        raise UsageError(
            f"agent 'multipoint' intersects three or more lines; this scenario has {len(scenario['attachments_deg'])} "
            "attachment points (`attachments_deg`): use a three-point scenario such as paper-sim-3pt, or binary-search"
        )
    if spec in AGENTS:
        return make_agent(
            spec,
            theta_max_deg=float(scenario["task"]["theta_max_deg"]),
            dt_control=float(scenario["timing"]["dt_control"]),
            heading_tol_deg=float(scenario["task"]["heading_tol_deg"]),
            theta_min_deg=float(scenario["task"]["theta_min_deg"]),
            t_check=float(scenario["task"]["t_check"]),
            seed=seed,
        )
    if spec.startswith(RLLIB_PREFIX):
        _require_ray(spec)
        return RLlibAgent(spec.removeprefix(RLLIB_PREFIX))
    if payload is not None:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "agent.zip"
            path.write_bytes(payload)
            return _load_sb3(path)
    path = Path(spec)
    if path.exists():
        model = _load_sb3(path)
        if path.name in MODELS and (path.parent / "args.json").is_file():
            # A run directory's model: it acts through the wrappers it trained behind.
            from compush.bench.training import run_agent

            return run_agent(model, path.parent, MODELS[path.name])  # type: ignore[no-any-return]
        return model
    if is_factory(spec):
        module, _, attr = spec.partition(":")
        factory = getattr(importlib.import_module(module), attr)
        try:
            agent = factory(scenario=dict(scenario), seed=seed)
        except TypeError as e:
            raise UsageError(
                f"agent {spec!r}: {spec} is not an agent factory (it must take scenario= and seed= and return an "
                f"agent): {e}"
            ) from e
        if not callable(getattr(agent, "predict", None)):
            raise UsageError(f"agent {spec!r}: the factory returned {type(agent).__name__}, which has no predict()")
        return agent  # type: ignore[no-any-return]
    raise UsageError(f"agent {spec!r} is neither {_FORMS} (no such file)")


def _require_ray(spec: str) -> None:
    """A UsageError naming the extra when an RLlib checkpoint is asked for without Ray."""
    if importlib.util.find_spec("ray") is None:
        raise UsageError(f"agent {spec!r} needs Ray (RLlib): pip install 'compush[ray]'")


def _load_sb3(path: Path) -> Agent:
    """An SB3 model from ``path``, by whichever algorithm class loads it."""
    try:
        import stable_baselines3 as sb3
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise UsageError("loading a trained agent needs stable-baselines3: pip install 'compush[sb3]'") from e
    classes: list[Any] = [sb3.PPO, sb3.SAC, sb3.TD3, sb3.A2C, sb3.DDPG]
    try:
        import sb3_contrib

        classes.insert(1, sb3_contrib.RecurrentPPO)
    except ImportError:
        pass
    errors = []
    for cls in classes:
        try:
            return cls.load(str(path), device="cpu")  # type: ignore[no-any-return]
        except Exception as e:
            errors.append(f"{cls.__name__}: {e}")
    raise UsageError(f"{path} is not a model any SB3 algorithm can load:\n  " + "\n  ".join(errors))
