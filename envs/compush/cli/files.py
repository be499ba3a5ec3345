"""What the commands write, checked before any work: output paths, their formats, and the
optional dependencies that write them; and :class:`CliError`, the user error the command line
prints as one line.

Each check names the flag, the path and what is wrong (or which extra to install), so a job
never simulates for minutes and then fails to write its result.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Collection, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from compush.bench.leaderboard import pyplot
from compush.sim.args import UsageError

__all__ = [
    "IMAGE_SUFFIXES",
    "RENDER_SUFFIXES",
    "VIDEO_SUFFIXES",
    "CliError",
    "check_output_dir",
    "check_output_file",
    "check_plot_file",
    "image_sequence_clip",
    "pyplot",
    "writing",
]


class CliError(UsageError):
    """A user error of the command line: printed without a traceback, exit status 2."""


#: What `compush render --out` writes, by suffix: a still (PNG) or a video.
IMAGE_SUFFIXES = (".png",)
VIDEO_SUFFIXES = (".gif", ".mp4")
RENDER_SUFFIXES = IMAGE_SUFFIXES + VIDEO_SUFFIXES


def check_output_file(flag: str, path: str | None, *, suffixes: Collection[str] | None = None) -> Path | None:
    """``path`` (given as ``flag``) as a file this process can write, checked before any work:
    not a directory, in an existing writable directory, with one of ``suffixes`` when given."""
    if path is None:
        return None
    out = Path(path)
    what = f"{flag} {path!r}"
    if not path:
        raise CliError(f"{flag}: the path is empty")
    if out.is_dir():
        raise CliError(f"{what}: is a directory; give a file path")
    if suffixes is not None and out.suffix.lower() not in suffixes:
        raise CliError(f"{what}: must end in {', '.join(sorted(suffixes))}, got {out.suffix or 'no suffix'!r}")
    parent = out.parent
    if not parent.exists():
        raise CliError(f"{what}: directory {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise CliError(f"{what}: {str(parent)!r} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise CliError(f"{what}: directory {str(parent)!r} is not writable")
    if out.exists() and not os.access(out, os.W_OK):
        raise CliError(f"{what}: the file exists and is not writable")
    return out


def check_plot_file(flag: str, path: str | None, *, suffixes: Collection[str] | None = None) -> Path | None:
    """``path`` as a figure matplotlib can save (its suffix names the format; only ``suffixes``
    when given), and matplotlib importable: both checked before the work, not after it."""
    if path is None:
        return None
    pyplot()
    from matplotlib.backend_bases import FigureCanvasBase

    formats = {f".{ext}" for ext in FigureCanvasBase.get_supported_filetypes()}
    if suffixes is not None:
        formats &= set(suffixes)
    return check_output_file(flag, path, suffixes=formats)


def image_sequence_clip(suffix: str) -> Any:
    """moviepy's ``ImageSequenceClip`` (1.x or 2.x), and for ``.mp4`` its ffmpeg: a CliError
    naming the extra when either is missing, before any episode runs."""
    try:
        from moviepy import ImageSequenceClip
    except ImportError:
        try:
            from moviepy.editor import ImageSequenceClip
        except ImportError as e:
            raise CliError(f"{suffix} videos need moviepy: pip install 'compush[render]'") from e
    if suffix == ".mp4":
        try:
            # moviepy writes MP4 through imageio-ffmpeg's ffmpeg (a dependency of moviepy).
            importlib.import_module("imageio_ffmpeg").get_ffmpeg_exe()
        except (ImportError, RuntimeError) as e:
            raise CliError(f".mp4 videos need ffmpeg (imageio-ffmpeg): pip install 'compush[render]' ({e})") from e
    return ImageSequenceClip


def check_output_dir(flag: str, path: str, *, force: bool) -> Path:
    """``path`` as the directory a sweep writes: a directory or nothing yet (made, parents
    too), where this process can write; one that already holds a sweep only with ``force``."""
    out = Path(path)
    what = f"{flag} {path!r}"
    if not path:
        raise CliError(f"{flag}: the path is empty")
    if out.exists() and not out.is_dir():
        raise CliError(f"{what}: is a file; give a directory (it is made when missing)")
    if (out / "sweep.json").exists() and not force:
        raise CliError(f"{what}: already holds a sweep (sweep.json); pass --force to overwrite it")
    existing = out
    while not existing.exists() and existing.parent != existing:
        existing = existing.parent
    if not existing.is_dir():
        raise CliError(f"{what}: {str(existing)!r} is a file, so the directory cannot be made")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise CliError(f"{what}: directory {str(existing)!r} is not writable")
    return out


@contextmanager
def writing(flag: str, path: Path) -> Iterator[None]:
    """An OSError while writing ``path`` (the disk filled, the directory went since the check)
    as a CliError naming the flag."""
    try:
        yield
    except OSError as e:
        raise CliError(f"{flag} {str(path)!r}: cannot write it: {e.strerror or e}") from e
