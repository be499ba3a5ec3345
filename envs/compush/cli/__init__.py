"""The ``compush`` command line: ``baseline``, ``eval``, ``compare``, ``sweep``, ``render``."""

from __future__ import annotations

from compush.cli.commands import main

__all__ = ["main"]
