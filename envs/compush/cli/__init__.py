"""The ``compush`` command line: ``baseline``, ``eval``, ``compare``, ``sweep``, ``render``.

- :mod:`compush.cli.parser`: the flags, their types and help (:func:`build_parser`);
- :mod:`compush.cli.commands`: one ``cmd_*`` per command, and :func:`main`;
- :mod:`compush.cli.inputs`: what ``--scenario``, ``--positions`` and ``--overrides`` name;
- :mod:`compush.cli.files`: output paths, formats and optional dependencies, checked before any
  work, and :class:`CliError`;
- :mod:`compush.cli.figures`: the matplotlib figures;
- :mod:`compush.cli.progress`: progress on stderr.
"""

from __future__ import annotations

from compush.cli.commands import main

__all__ = ["main"]
