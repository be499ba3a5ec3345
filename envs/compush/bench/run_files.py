"""The names of the files a training run's directory holds, shared by the modules that write and read them."""

from __future__ import annotations

__all__ = ["CURVE"]

#: A run directory's learning curve (written by :mod:`compush.bench.checkpoints`, read by
#: :mod:`compush.bench.curves`).
CURVE = "curve.json"
