"""The names of the files a training run's directory holds, shared by the modules that write and read them."""

from __future__ import annotations

__all__ = ["CURVE", "MODELS"]

#: A run directory's learning curve (written by :mod:`compush.bench.checkpoints`, read by
#: :mod:`compush.bench.curves`).
CURVE = "curve.json"

#: A run directory's models and the observation statistics each acts behind: the run's model
#: (with --keep-best its curve's best checkpoint) and, with --keep-best, the model training ended
#: with (written by :mod:`compush.bench.training`, loaded as agents by
#: :mod:`compush.bench.agent_specs`).
MODELS = {"model.zip": "vecnormalize.pkl", "last-model.zip": "last-vecnormalize.pkl"}
